// Reports written by the keel command: the UH-60 realization overview (the built-in default).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "models/uh60.hpp"
#include "synthesis/state_space.hpp"

namespace keel::studies {

/// One realization of a controller, named for reports.
struct ControllerForm {
  std::string name;
  StateSpace system;
  double structure_residual = 0.0;  ///< see TransformedRealization::structure_residual
};

/// The UH-60 pitch-hold controller in every realization form keel reports, in a fixed order:
/// TF form (controllable companion), observable companion, modal (unscaled), normalized modal,
/// modal with unit output gains, balanced (stable part) + normalized modal integrator, Schur.
std::vector<ControllerForm> uh60_controller_forms();

/// Everything the UH-60 overview shows: plant poles, the pitch-hold controller in each
/// realization form (matrices, transfer-function agreement with the TF form, closed-loop
/// poles), as JSON with stable keys:
///   {"case", "plant": {"A","B","C","D","poles"}, "controller_tf": {"num","den"},
///    "realizations": [{"name","A","B","C","D","tf_max_rel_error","structure_residual",
///                      "nontrivial_parameters","closed_loop_poles"}], "closed_loop_poles"}
/// Poles are [re, im] pairs in rad/s; matrices are arrays of rows.
nlohmann::json uh60_overview(models::Uh60Variant variant);

/// Human-readable Markdown rendering of uh60_overview.
std::string uh60_overview_markdown(const nlohmann::json& overview);

/// Short plain-text summary for the terminal.
std::string uh60_overview_text(const nlohmann::json& overview);

/// Throws InvalidArgument ("--h: sample time H s, expected a positive number of seconds") unless
/// the sample time h of a study's discrete loop is positive and finite.
void require_sample_time(double h);

/// Throws InvalidArgument (one line, with the path) unless `dir` is absent, an empty folder, or a
/// report folder keel wrote (its `.keel-report` file lists every other entry with the hash and
/// size of the bytes keel wrote there): keel never replaces a file or a folder it did not write,
/// nor a report folder someone added files to, nor one where a listed name is now a folder, a
/// symbolic link or a file with other bytes. Also refused: a path too long for the files in it
/// (longer than PATH_MAX - 256 characters, or a folder name longer than NAME_MAX), a folder on a
/// kernel file system (/proc, /sys, ...), and a folder that cannot be created there (its nearest
/// existing ancestor is not a directory keel may write in). `field` names the input in the
/// messages ("--out" for the command, "out" for Python). Creates nothing. Folder names have at
/// most 200 characters.
void check_report_target(const std::filesystem::path& dir, const std::string& field = "--out");

/// Throws InvalidArgument (one line: "FIELD: PATH is ..., not WHAT keel wrote; move it away or
/// choose another FIELD") unless `path` is absent, empty, or a regular file with one hard link
/// whose first bytes are `signature`: the test before keel appends to or deletes a file of its
/// own in --out (the bench results cache). A symbolic link is refused, never followed.
void check_own_file(const std::filesystem::path& path, const std::string& signature,
                    const std::string& what, const std::string& field = "--out");

/// An exclusive lock on a report target for the lifetime of the object, so that two runs on one
/// machine never write the same report folder (or its bench cache) at once: an abstract Unix
/// socket (Linux) named keel-report-lock-<hash of the path, symbolic links resolved>, released
/// when the object or the process goes. It is no file: nothing is left in --out, TMPDIR or the
/// working directory, also after a kill. Throws InvalidArgument (one line, with the path) when
/// another process holds it.
class ReportLock {
 public:
  explicit ReportLock(const std::filesystem::path& dir);
  ~ReportLock();
  ReportLock(const ReportLock&) = delete;
  ReportLock& operator=(const ReportLock&) = delete;

 private:
  int fd_ = -1;
};

/// Writes each (file name -> contents) into `dir` atomically, after check_report_target(dir),
/// with the `.keel-report` list of the names: everything is first written to a
/// fresh hidden sibling directory, which then replaces `dir` (an atomic exchange by
/// renameat2(RENAME_EXCHANGE) when `dir` exists, else a rename), so an interrupted, killed or
/// failed run never leaves a partial report: `dir` holds the old report or the new one. Throws
/// std::runtime_error with the path on I/O failure. When `files` holds kPlotsMissing
/// (studies/gnuplot.hpp: plots gnuplot could not draw), its text is added to every *.md page.
void write_files_atomically(const std::filesystem::path& dir,
                            const std::map<std::string, std::string>& files);

}  // namespace keel::studies
