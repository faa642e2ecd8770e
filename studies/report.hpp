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
/// report folder keel wrote (its `.keel-report` file lists every other entry): keel never
/// replaces a file or a folder it did not write, nor a report folder someone added files to;
/// also when the folder cannot be created there (its nearest existing ancestor is not a directory
/// keel may write in). Creates nothing. Folder names have at most 200 characters.
void check_report_target(const std::filesystem::path& dir);

/// An exclusive lock on a report target for the lifetime of the object, so that two runs on one
/// machine never write the same report folder (or its bench cache) at once: flock on
/// TMPDIR/keel-<hash of the absolute path>.lock, released when the object or the process goes.
/// Throws InvalidArgument (one line, with the path) when another process holds it.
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
/// std::runtime_error with the path on I/O failure.
void write_files_atomically(const std::filesystem::path& dir,
                            const std::map<std::string, std::string>& files);

}  // namespace keel::studies
