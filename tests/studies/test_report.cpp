// The UH-60 overview report and the atomic report writer.
#include <gtest/gtest.h>

#include <complex>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "base/error.hpp"
#include "studies/report.hpp"

namespace keel::studies {
namespace {

namespace fs = std::filesystem;

TEST(Uh60Overview, AllRealizationsAgreeAndCarryTheReferencePoles) {
  const nlohmann::json o = uh60_overview(models::Uh60Variant::RadianConsistent);
  ASSERT_EQ(o["realizations"].size(), 7u);
  const auto& ref = o["closed_loop_poles"];
  ASSERT_EQ(ref.size(), 6u);
  // docs/references.md section 1: slowest closed-loop pole -0.0352, fastest -70.3596.
  EXPECT_NEAR(ref[0][0].get<double>(), -0.0352, 5e-5);
  EXPECT_NEAR(ref[5][0].get<double>(), -70.3596, 5e-2);
  for (const auto& r : o["realizations"]) {
    EXPECT_LT(r["tf_max_rel_error"].get<double>(), 1e-10) << r["name"];
    ASSERT_EQ(r["closed_loop_poles"].size(), 6u);
    for (std::size_t k = 0; k < 6; ++k) {
      const std::complex<double> a(r["closed_loop_poles"][k][0], r["closed_loop_poles"][k][1]);
      const std::complex<double> b(ref[k][0], ref[k][1]);
      EXPECT_LT(std::abs(a - b), 1e-6 * 70.0) << r["name"];
    }
  }
  const std::string md = uh60_overview_markdown(o);
  EXPECT_NE(md.find("## Closed-loop poles"), std::string::npos);
  EXPECT_NE(md.find("normalized modal"), std::string::npos);
}

TEST(WriteFilesAtomically, ReplacesTheFolderAndLeavesNoTemporaries) {
  const fs::path base = fs::temp_directory_path() / "keel_atomic_test";
  fs::remove_all(base);
  const fs::path dir = base / "report";
  write_files_atomically(dir, {{"a.txt", "one"}, {"b.txt", "two"}});
  write_files_atomically(dir, {{"a.txt", "three"}});
  std::ifstream f(dir / "a.txt");
  std::stringstream ss;
  ss << f.rdbuf();
  EXPECT_EQ(ss.str(), "three");
  EXPECT_FALSE(fs::exists(dir / "b.txt"));  // the folder is replaced, not merged
  // A failing write (a file name that is a directory path) keeps the previous report intact.
  EXPECT_THROW(write_files_atomically(dir, {{"sub/x.txt", "bad"}}), std::exception);
  EXPECT_TRUE(fs::exists(dir / "a.txt"));
  int entries = 0;
  for (const auto& e : fs::directory_iterator(base)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);  // no .tmp or .old siblings left behind
  fs::remove_all(base);
}

// keel replaces only what it wrote: a user's file or folder in the report's place, or a file a
// user added to a report folder, is refused (and kept), an empty folder is used.
TEST(WriteFilesAtomically, NeverReplacesWhatKeelDidNotWrite) {
  const fs::path base = fs::temp_directory_path() / "keel_owned_test";
  fs::remove_all(base);
  fs::create_directories(base);
  auto read = [](const fs::path& p) {
    std::ifstream f(p);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  };
  auto write = [](const fs::path& p, const std::string& text) {
    std::ofstream f(p);
    f << text;
  };
  // A regular file where the report folder would go.
  write(base / "file", "precious");
  EXPECT_THROW(write_files_atomically(base / "file", {{"a.txt", "x"}}), InvalidArgument);
  EXPECT_EQ(read(base / "file"), "precious");
  // A user's folder with a file of its own.
  fs::create_directories(base / "folder");
  write(base / "folder" / "notes.txt", "mine");
  try {
    write_files_atomically(base / "folder", {{"a.txt", "x"}});
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("holds notes.txt"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read(base / "folder" / "notes.txt"), "mine");
  EXPECT_FALSE(fs::exists(base / "folder" / "a.txt"));
  // A symbolic link is not followed.
  fs::create_directory_symlink(base / "folder", base / "link");
  EXPECT_THROW(write_files_atomically(base / "link", {{"a.txt", "x"}}), InvalidArgument);
  // An empty folder is used; keel's own report is replaced; a file added to it is refused.
  fs::create_directories(base / "empty");
  write_files_atomically(base / "empty", {{"a.txt", "one"}});
  EXPECT_EQ(read(base / "empty" / "a.txt"), "one");
  write_files_atomically(base / "empty", {{"b.txt", "two"}});
  EXPECT_EQ(read(base / "empty" / "b.txt"), "two");
  write(base / "empty" / "added.txt", "mine");
  EXPECT_THROW(write_files_atomically(base / "empty", {{"b.txt", "three"}}), InvalidArgument);
  EXPECT_EQ(read(base / "empty" / "added.txt"), "mine");
  EXPECT_EQ(read(base / "empty" / "b.txt"), "two");
  // A name whose temporaries would not fit in a file name is refused before any work.
  EXPECT_NO_THROW(check_report_target(base / std::string(200, 'n')));
  EXPECT_THROW(check_report_target(base / std::string(201, 'n')), InvalidArgument);
  fs::remove_all(base);
}

}  // namespace
}  // namespace keel::studies
