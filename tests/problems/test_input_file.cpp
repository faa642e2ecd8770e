// Input files and JSON numbers (issue 37): read_input_file refuses by type and size before
// reading, and parse_json_document refuses a number that overflows or underflows to 0 in double
// precision, and NaN / Infinity literals, naming the JSON path of the value.
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "problems/case_file.hpp"
#include "problems/input_file.hpp"

namespace keel {
namespace {

using nlohmann::json;

// The CaseFileError of parsing `text` as a document (source "src"); fails the test if none.
CaseFileError document_error(const std::string& text) {
  try {
    parse_json_document(text, "src");
  } catch (const CaseFileError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for " << text;
  return CaseFileError("", "", "");
}

TEST(JsonNumbers, UnderflowToZeroIsAnErrorNamingThePath) {
  // The smallest positive double is 2^-1074 = 4.94e-324; a decimal below half of it rounds to 0.
  for (const char* token : {"1e-400", "-1e-400", "2e-324", "0.000001e-320", "1E-999"}) {
    const CaseFileError e =
        document_error(std::string(R"({"run": [{"tolerance": )") + token + "}]}");
    EXPECT_EQ(e.field(), "run[0].tolerance") << token;
    EXPECT_EQ(e.message().rfind(std::string(token) + " underflows to 0 in double precision", 0), 0u)
        << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("src: run[0].tolerance: ", 0), 0u) << e.what();
  }
  const CaseFileError in_array = document_error(R"({"plant": {"A": [[0, 1], [1e-400, 0]]}})");
  EXPECT_EQ(in_array.field(), "plant.A[1][0]");
  const CaseFileError top = document_error("1e-400");
  EXPECT_EQ(top.field(), "");
}

TEST(JsonNumbers, ZerosAndSubnormalsThatDoNotRoundToZeroAreRead) {
  // Written zeros are zeros; 3e-324 rounds to 2^-1074 (not 0), and 2.2250738585072014e-308 is the
  // smallest normal double.
  const json j = parse_json_document(
      R"({"a": 0, "b": 0.0, "c": -0.0, "d": 0e-400, "e": 3e-324, "f": 2.2250738585072014e-308,
          "g": 1.7976931348623157e308})",
      "src");
  EXPECT_EQ(j["a"].get<double>(), 0.0);
  EXPECT_EQ(j["d"].get<double>(), 0.0);
  EXPECT_EQ(j["e"].get<double>(), std::ldexp(1.0, -1074));
  EXPECT_EQ(j["f"].get<double>(), std::ldexp(1.0, -1022));
  EXPECT_EQ(j["g"].get<double>(), std::numeric_limits<double>::max());
}

TEST(JsonNumbers, OverflowIsAnErrorNamingThePath) {
  // DBL_MAX is 1.7976931348623157e308; 1.8e308 and an integer of 400 digits are beyond it.
  const CaseFileError e = document_error(R"({"sample_time": 1.8e308})");
  EXPECT_EQ(e.field(), "sample_time");
  EXPECT_EQ(e.message().rfind("1.8e308 overflows double precision", 0), 0u) << e.what();
  const CaseFileError neg = document_error(R"({"x": [1, -1e400]})");
  EXPECT_EQ(neg.field(), "x[1]");
  const CaseFileError digits = document_error(R"({"n": 1)" + std::string(400, '0') + "}");
  EXPECT_EQ(digits.field(), "n");
  EXPECT_NE(digits.message().find("(401 characters) overflows"), std::string::npos)
      << digits.what();
}

TEST(JsonNumbers, NanAndInfinityLiteralsSaySo) {
  for (const char* literal : {"NaN", "nan", "Infinity", "-Infinity", "inf", "-inf"}) {
    const CaseFileError e = document_error(std::string(R"({"k": [1, )") + literal + "]}");
    EXPECT_EQ(e.field(), "k[1]") << literal;
    EXPECT_EQ(e.message().rfind(std::string(literal) + " is not a number in JSON", 0), 0u)
        << e.what();
    EXPECT_NE(e.message().find("line 1 column 11"), std::string::npos) << e.what();
  }
  // Other invalid literals stay syntax errors located by line and column.
  const CaseFileError other = document_error(R"({"k": nope})");
  EXPECT_EQ(other.field(), "line 1 column 8");
}

TEST(JsonNumbers, ParserKeepsTheDocumentAndItsOtherChecks) {
  const json j =
      parse_json_document(R"({"a": [1, [2, {"b": "x"}], true, null], "c": {"d": -3}})", "src");
  EXPECT_EQ(j["a"][1][1]["b"], "x");
  EXPECT_EQ(j["a"].size(), 4u);
  EXPECT_EQ(j["c"]["d"].get<int>(), -3);
  EXPECT_EQ(document_error(R"({"a": {"b": 1, "b": 2}})").field(), "a.b");  // duplicate key
  EXPECT_EQ(document_error(std::string(40, '[') + std::string(40, ']')).message(),
            "nested deeper than 32 levels of arrays and objects");
}

class InputFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        std::filesystem::temp_directory_path() / ("keel-input-file-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string reason(const std::string& p, std::uintmax_t cap = 1000) {
    try {
      read_input_file(p, cap, "--x", "a test file");
    } catch (const InputFileError& e) {
      EXPECT_EQ(std::string(e.what()), "--x: " + p + ": " + e.reason());
      return e.reason();
    }
    return "read";
  }
  std::filesystem::path dir_;
};

TEST_F(InputFile, RefusesWhatIsNotARegularFileWithoutBlocking) {
  ASSERT_EQ(::mkfifo(path("fifo").c_str(), 0600), 0);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(reason(path("fifo")), "a FIFO (named pipe), not a regular file");  // no writer: no wait
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
  EXPECT_EQ(reason("/dev/zero"), "a character device, not a regular file");
  EXPECT_EQ(reason("/dev/null"), "a character device, not a regular file");
  EXPECT_EQ(reason(dir_.string()), "a directory, not a regular file");
  std::filesystem::create_symlink("/dev/zero", path("zero.json"));
  EXPECT_EQ(reason(path("zero.json")), "a character device, not a regular file");
  EXPECT_EQ(reason(path("missing")), "no such file");
  EXPECT_EQ(reason(""), "empty path");
}

TEST_F(InputFile, SizeCapIsExact) {
  std::ofstream(path("at-cap")) << std::string(1000, 'x');
  EXPECT_EQ(read_input_file(path("at-cap"), 1000, "", "a test file"), std::string(1000, 'x'));
  std::ofstream(path("over")) << std::string(1001, 'x');
  EXPECT_EQ(reason(path("over")),
            "a file of 1001 bytes, more than the 1000 (1000 bytes) a test file may have");
  std::ofstream(path("empty")).flush();
  EXPECT_EQ(read_input_file(path("empty"), 1000, "", "a test file"), "");
  // A file whose size is not known in advance (st_size 0): read up to the cap, refused past it.
  EXPECT_FALSE(read_input_file("/proc/self/status", 1 << 20, "", "a test file").empty());
  EXPECT_EQ(reason("/proc/self/status", 16).rfind("more than the 16 (16 bytes) a test file", 0),
            0u);
}

TEST_F(InputFile, CaseFilesUseIt) {
  ASSERT_EQ(::mkfifo(path("case.json").c_str(), 0600), 0);
  try {
    parse_case_file(path("case.json"));
    ADD_FAILURE() << "parsed a FIFO";
  } catch (const CaseFileError& e) {
    EXPECT_EQ(e.source(), path("case.json"));
    EXPECT_EQ(e.field(), "");
    EXPECT_EQ(e.message(), "a FIFO (named pipe), not a regular file");
  }
}

TEST(InputFileText, ByteCounts) {
  EXPECT_EQ(byte_count_text(256u << 20), "256 MiB");
  EXPECT_EQ(byte_count_text(64u << 10), "64 KiB");
  EXPECT_EQ(byte_count_text(1000), "1000 bytes");
  EXPECT_EQ(byte_count_text(1), "1 byte");
  EXPECT_EQ(byte_count_text((1u << 20) + 1), "1048577 bytes");
}

}  // namespace
}  // namespace keel
