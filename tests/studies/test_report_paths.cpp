// Paths keel writes (issue 37, "writes outside --out"): a folder, a symbolic link or a changed
// file under a report file's name is refused and kept; --out on a kernel file system or too long
// for the files in it is refused before any work; check_own_file (the bench results cache) never
// follows a link or accepts a user's file; the report lock is no file anywhere; gnuplot runs
// without a shell (any character in TMPDIR) and its failure leaves the plots out with the reason
// instead of throwing the work away.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include "base/error.hpp"
#include "studies/gnuplot.hpp"
#include "studies/report.hpp"
#include "test_util.hpp"

namespace keel::studies {
namespace {

namespace fs = std::filesystem;

using test::read_text_file;

struct Scratch : test::ScratchDir {
  Scratch() : ScratchDir("keel-paths") {}
};

void write(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}

// A fresh scratch folder per test, removed afterwards.
// The message of the InvalidArgument `f` throws ("" when it throws none).
template <class F>
std::string refusal(F f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

// Sets an environment variable for the scope, then restores it.
struct ScopedEnv {
  std::string name;
  std::optional<std::string> old;
  ScopedEnv(std::string n, const char* value) : name(std::move(n)) {
    if (const char* v = std::getenv(name.c_str())) old = v;
    if (value) {
      ::setenv(name.c_str(), value, 1);
    } else {
      ::unsetenv(name.c_str());
    }
  }
  ~ScopedEnv() {
    if (old) {
      ::setenv(name.c_str(), old->c_str(), 1);
    } else {
      ::unsetenv(name.c_str());
    }
  }
};

TEST(ReportPaths, FolderLinkOrChangedFileUnderAReportNameIsRefusedAndKept) {
  const Scratch s;
  const fs::path dir = s.path / "fwl-uh60";
  const std::map<std::string, std::string> report{{"fwl.md", "table"}, {"fwl.json", "{}"}};
  write_files_atomically(dir, report);
  // keel's own report, unchanged, is replaced as before.
  EXPECT_NO_THROW(write_files_atomically(dir, report));
  // fwl.md a folder holding a user's file.
  fs::remove(dir / "fwl.md");
  fs::create_directory(dir / "fwl.md");
  write(dir / "fwl.md" / "mine.txt", "precious");
  std::string why = refusal([&] { write_files_atomically(dir, report); });
  EXPECT_NE(why.find("holds fwl.md, which is a folder where keel wrote a file"), std::string::npos)
      << why;
  EXPECT_NE(why.find("choose another --out"), std::string::npos) << why;
  EXPECT_EQ(read_text_file(dir / "fwl.md" / "mine.txt"), "precious");
  fs::remove_all(dir / "fwl.md");
  // fwl.md a symbolic link to a user's file outside the report.
  write(s.path / "victim.txt", "victim");
  fs::create_symlink(s.path / "victim.txt", dir / "fwl.md");
  why = refusal([&] { write_files_atomically(dir, report); });
  EXPECT_NE(why.find("holds fwl.md, which is a symbolic link"), std::string::npos) << why;
  EXPECT_EQ(read_text_file(s.path / "victim.txt"), "victim");
  EXPECT_TRUE(fs::is_symlink(dir / "fwl.md"));
  fs::remove(dir / "fwl.md");
  // fwl.md a file with other bytes than keel wrote (the user's edits).
  write(dir / "fwl.md", "my notes");
  why = refusal([&] { write_files_atomically(dir, report); });
  EXPECT_NE(why.find("holds fwl.md, which changed since keel wrote it"), std::string::npos) << why;
  EXPECT_EQ(read_text_file(dir / "fwl.md"), "my notes");
  // The same size, one byte changed.
  write(dir / "fwl.md", "tablE");
  EXPECT_NE(refusal([&] { check_report_target(dir); }).find("which changed since keel wrote it"),
            std::string::npos);
  // Grown to 4 GiB (sparse): refused by its size at once, not read.
  ASSERT_EQ(::truncate((dir / "fwl.md").c_str(), 4LL << 30), 0);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_NE(refusal([&] { check_report_target(dir); }).find("which changed since keel wrote it"),
            std::string::npos);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  // The same bytes as keel wrote: keel's again.
  write(dir / "fwl.md", "table");
  EXPECT_NO_THROW(write_files_atomically(dir, report));
  // The marker itself a symbolic link: not keel's folder.
  fs::remove(dir / ".keel-report");
  write(s.path / "marker", "fwl.md\nfwl.json\n");
  fs::create_symlink(s.path / "marker", dir / ".keel-report");
  why = refusal([&] { check_report_target(dir); });
  EXPECT_NE(why.find("and is not a report folder keel wrote"), std::string::npos) << why;
  EXPECT_EQ(read_text_file(s.path / "marker"), "fwl.md\nfwl.json\n");
}

TEST(ReportPaths, MarkerOfBareNamesStillChecksTheKindOfEachEntry) {
  const Scratch s;
  const fs::path dir = s.path / "old";
  fs::create_directory(dir);
  write(dir / ".keel-report", "a.txt\nb.txt\n");  // as keel wrote it before the hashes
  write(dir / "a.txt", "anything");
  EXPECT_NO_THROW(check_report_target(dir));
  fs::create_directory(dir / "b.txt");
  write(dir / "b.txt" / "mine", "x");
  EXPECT_NE(refusal([&] { check_report_target(dir); }).find("holds b.txt, which is a folder"),
            std::string::npos);
  EXPECT_EQ(read_text_file(dir / "b.txt" / "mine"), "x");
}

TEST(ReportPaths, OutOnAKernelFileSystemOrTooLongIsRefusedNamingTheField) {
  // /proc and /sys: refused by the file system's type (root may "write" there).
  std::string why = refusal([] { check_report_target("/proc/keel-no-such/analyze-uh60"); });
  EXPECT_EQ(why.rfind("--out: /proc/keel-no-such is on the kernel's proc file system", 0), 0u)
      << why;
  why = refusal([] { check_report_target("/sys/kernel/analyze-uh60", "out"); });
  EXPECT_EQ(why.rfind("out: /sys/kernel is on the kernel's sysfs file system", 0), 0u) << why;
  EXPECT_NE(why.find("choose another out"), std::string::npos) << why;
  // Longer than PATH_MAX - 256 = 3840 characters: 20 folders of 200 characters.
  const Scratch s;
  fs::path deep = s.path;
  for (int k = 0; k < 20; ++k) deep /= std::string(200, 'd');
  why = refusal([&] { check_report_target(deep / "fwl-uh60"); });
  EXPECT_EQ(why.rfind("--out: the report folder's path has ", 0), 0u) << why;
  EXPECT_NE(why.find("more than 3840 (PATH_MAX 4096"), std::string::npos) << why;
  // A folder name over NAME_MAX (255).
  why = refusal([&] { check_report_target(s.path / std::string(256, 'n') / "fwl-uh60"); });
  EXPECT_NE(why.find("has 256 characters, more than NAME_MAX 255"), std::string::npos) << why;
  // --out a file: refused, the file kept; nothing created for any of these.
  write(s.path / "file", "user");
  why = refusal([&] { check_report_target(s.path / "file" / "fwl-uh60"); });
  EXPECT_NE(why.find("cannot write a report there (Not a directory)"), std::string::npos) << why;
  EXPECT_EQ(read_text_file(s.path / "file"), "user");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(s.path)) entries += e.path().filename() != "file";
  EXPECT_EQ(entries, 0);
}

TEST(ReportPaths, OwnFileCheckNeverFollowsALinkNorTakesAUsersFile) {
  const Scratch s;
  const std::string sig = "{\"key\":{\"case\":";
  const fs::path cache = s.path / "bench.cache.jsonl";
  EXPECT_EQ(refusal([&] { check_own_file(cache, sig, "a results cache"); }), "");  // absent
  write(cache, "");
  EXPECT_EQ(refusal([&] { check_own_file(cache, sig, "a results cache"); }), "");  // empty
  write(cache, sig + "\"uh60\"}}\n");
  EXPECT_EQ(refusal([&] { check_own_file(cache, sig, "a results cache"); }), "");  // keel's
  // A user's file.
  write(cache, "my data\n");
  std::string why = refusal([&] { check_own_file(cache, sig, "a results cache"); });
  EXPECT_EQ(why, "--out: " + cache.string() +
                     " is not a results cache keel wrote (it does not start as one); move it "
                     "away or choose another --out");
  // A shorter file than the signature is not keel's either.
  write(cache, "{");
  EXPECT_NE(refusal([&] { check_own_file(cache, sig, "a results cache"); }), "");
  fs::remove(cache);
  // A symbolic link, also to a file that looks like keel's, also dangling.
  write(s.path / "outside", sig + "\"uh60\"}}\n");
  fs::create_symlink(s.path / "outside", cache);
  why = refusal([&] { check_own_file(cache, sig, "a results cache"); });
  EXPECT_NE(why.find("is a symbolic link, not a results cache keel wrote"), std::string::npos)
      << why;
  fs::remove(cache);
  fs::create_symlink(s.path / "nowhere", cache);
  EXPECT_NE(refusal([&] { check_own_file(cache, sig, "a results cache"); }), "");
  EXPECT_FALSE(fs::exists(s.path / "nowhere"));
  fs::remove(cache);
  // A hard link to a file elsewhere.
  fs::create_hard_link(s.path / "outside", cache);
  EXPECT_NE(refusal([&] { check_own_file(cache, sig, "a results cache"); }).find("2 hard links"),
            std::string::npos);
  fs::remove(cache);
  // A folder and a FIFO (refused by type, no read that could block).
  fs::create_directory(cache);
  EXPECT_NE(refusal([&] { check_own_file(cache, sig, "a results cache"); }).find("is a folder"),
            std::string::npos);
  fs::remove(cache);
  ASSERT_EQ(::mkfifo(cache.c_str(), 0600), 0);
  EXPECT_NE(refusal([&] {
              check_own_file(cache, sig, "x", "out");
            }).find("is a special file, not x keel wrote; move it away or choose another out"),
            std::string::npos);
}

TEST(ReportPaths, LockIsExclusiveSharedBySpellingsAndNoFile) {
  const Scratch s;
  fs::create_directory(s.path / "tmp");
  const ScopedEnv env("TMPDIR", (s.path / "tmp").c_str());  // a private TMPDIR, checked below
  const fs::path dir = s.path / "analyze-uh60";
  fs::create_directory_symlink(s.path, s.path / "alias");
  {
    const ReportLock first(dir);
    std::string why = refusal([&] { ReportLock second(dir); });
    EXPECT_NE(why.find("another keel run is writing this report now"), std::string::npos) << why;
    // The same folder through a symbolic link to its parent.
    why = refusal([&] { ReportLock second(s.path / "alias" / "analyze-uh60"); });
    EXPECT_NE(why.find("another keel run is writing this report now"), std::string::npos) << why;
    // Another report in the same --out is not held.
    EXPECT_EQ(refusal([&] { ReportLock other(s.path / "fwl-uh60"); }), "");
  }
  EXPECT_EQ(refusal([&] { ReportLock again(dir); }), "");  // released with the object
  // No file: the scratch folder holds only the alias and the empty TMPDIR.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(s.path)) {
    const std::string name = e.path().filename().string();
    entries += name != "alias" && name != "tmp";
  }
  EXPECT_EQ(entries, 0);
  EXPECT_TRUE(fs::is_empty(s.path / "tmp"));
}

bool have_gnuplot() {
  return std::system("gnuplot --version > /dev/null 2>&1") == 0;
}

const char* kScript =
    "set terminal pngcairo size 200,150\nset output 'p.png'\nplot 'data.csv' using 1:2 with "
    "lines\n";

TEST(ReportPaths, GnuplotRunsWithoutAShellInAnyTemporaryFolder) {
  if (!have_gnuplot()) GTEST_SKIP() << "no gnuplot";
  const Scratch s;
  const fs::path odd = s.path / "it's a $HOME `x` folder";
  fs::create_directories(odd);
  const ScopedEnv env("TMPDIR", odd.c_str());
  std::map<std::string, std::string> files{{"plots.gp", kScript}, {"data.csv", "0 0\n1 1\n"}};
  render_gnuplot(files, "plots.gp", {"p.png"});
  ASSERT_EQ(files.count("p.png"), 1u);
  EXPECT_EQ(files["p.png"].substr(1, 3), "PNG");
  EXPECT_EQ(files.count(kPlotsMissing), 0u);
  EXPECT_TRUE(fs::is_empty(odd));  // its private folder removed
  // TMPDIR unusable (a file, a missing folder, unset): /tmp instead, the plots still drawn.
  write(s.path / "a-file", "x");
  for (const char* t : {"a-file", "missing"}) {
    const std::string p = (s.path / t).string();
    const ScopedEnv bad("TMPDIR", p.c_str());
    std::map<std::string, std::string> again{{"plots.gp", kScript}, {"data.csv", "0 0\n1 1\n"}};
    render_gnuplot(again, "plots.gp", {"p.png"});
    EXPECT_EQ(again.count("p.png"), 1u) << t;
  }
  EXPECT_EQ(read_text_file(s.path / "a-file"), "x");
}

TEST(ReportPaths, GnuplotFailureKeepsTheWorkAndSaysWhy) {
  if (!have_gnuplot()) GTEST_SKIP() << "no gnuplot";
  const Scratch s;
  std::map<std::string, std::string> files{{"plots.gp", "plot 'no-such-file.csv'\n"},
                                           {"report.md", "# r\n"}};
  EXPECT_NO_THROW(render_gnuplot(files, "plots.gp", {"p.png"}));
  EXPECT_EQ(files.count("p.png"), 0u);
  ASSERT_EQ(files.count(kPlotsMissing), 1u);
  const std::string note = files[kPlotsMissing];
  EXPECT_EQ(note.rfind("p.png: gnuplot exited with status 1: ", 0), 0u) << note;
  EXPECT_NE(note.find("Run `gnuplot plots.gp` in this folder"), std::string::npos) << note;
  // The report is written with the note on its page; the script stays for a later run.
  write_files_atomically(s.path / "r", files);
  EXPECT_NE(
      read_text_file(s.path / "r" / "report.md").find("**Plots not drawn.** p.png: gnuplot exited"),
      std::string::npos);
  EXPECT_EQ(read_text_file(s.path / "r" / "plots.gp"), "plot 'no-such-file.csv'\n");
  // No gnuplot on PATH.
  const ScopedEnv path("PATH", (s.path / "empty-bin").c_str());
  std::map<std::string, std::string> none{{"plots.gp", kScript}};
  render_gnuplot(none, "plots.gp", {"p.png"});
  EXPECT_NE(none[kPlotsMissing].find("p.png: cannot run gnuplot (No such file or directory)"),
            std::string::npos)
      << none[kPlotsMissing];
}

}  // namespace
}  // namespace keel::studies
