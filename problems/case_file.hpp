// Case files (docs/case-format.md): a JSON file that defines a plant, a controller, how they are
// connected, the sample time and discretization, the fragility options and what to run, so that
// a new problem needs no compiling. parse_case_file validates every field and converts the models
// into the StateSpace pair that form_closed_loop takes; an invalid file throws CaseFileError with
// a one-line message "<file>: <json path>: <what is wrong>".
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "synthesis/eigen.hpp"

#include "base/error.hpp"
#include "problems/lqr_tuning.hpp"
#include "problems/problem_kind.hpp"
#include "problems/realization_search.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/sparse_state_space.hpp"
#include "synthesis/stability_radius.hpp"
#include "synthesis/state_space.hpp"

namespace keel {

/// An invalid case file. what() is one line: "<source>: <field>: <message>", where field is the
/// JSON path of the bad value ("plant.A[2]", "run[1].solvers[0]", "line 4 column 7" for syntax
/// errors, "(top level)"), or "<source>: <message>" when the file cannot be read. A command
/// catches it (it is an InvalidArgument) and prints what() as it is.
class CaseFileError : public InvalidArgument {
 public:
  CaseFileError(std::string source, std::string field, std::string message);

  const std::string& source() const { return source_; }    ///< file path or source name
  const std::string& field() const { return field_; }      ///< JSON path; may be empty
  const std::string& message() const { return message_; }  ///< what is wrong

 private:
  std::string source_, field_, message_;
};

/// Parsing options.
struct CaseFileOptions {
  /// Solver names accepted in "solvers" lists, normally keel::solver_names() (solvers/ depends on
  /// problems/, so the registry is passed in rather than linked). When empty, names are only
  /// checked for their form ("ipopt" or "family:algorithm") and "all" is kept as the single
  /// entry "all".
  std::vector<std::string> known_solvers;
  /// A sparse_state_space plant of at most this many states is also kept dense in
  /// CaseFile::plant (8 n^2 bytes for A), so that every command can use it.
  Eigen::Index dense_plant_limit = 2000;
};

/// {"task": "analyze"}: the fragility table of the case's controller (no options).
struct AnalyzeTask {};

/// {"task": "realize", ...}: the realization search, once per objective x solver.
struct RealizeTask {
  std::vector<RealizationObjective> objectives;  ///< "objectives", default {Psi}
  std::vector<std::string> solvers;              ///< "solvers", default {"nlopt:lbfgs"}
  /// Search options: fragility and radius from the case file; objective = objectives[0] (set
  /// options.objective per run); random_starts ("starts", default 2), random_seed ("seed",
  /// default 1), mix_weight, l2_scaling, max_condition, variable_bound as named.
  RealizationSearchOptions options;
  double tolerance = 1e-10;  ///< "tolerance": solver tolerance (SolverOptions::tolerance)
};

/// {"task": "lqr_tuning", ...}: LQR weight tuning of the plant (problems/lqr_tuning.hpp) with
/// the case's "lqr" weights.
struct LqrTuningTask {
  /// objective, random_starts ("starts", default 0), random_seed ("seed"), log_range,
  /// sigma_min (absent = NaN, derived), decay_fraction, cost_margin as named; fragility and
  /// (when the case gives "stability_radius") radius from the case file.
  LqrTuningOptions options;
  std::vector<std::string> solvers;  ///< "solvers", default "all"
};

/// A task of a registered kind (problems/problem_kind.hpp): its name and the problems it poses.
struct PosedTask {
  std::string task;                                           ///< the "task" value
  std::vector<std::shared_ptr<const PosedProblem>> problems;  ///< at least one
};

/// One entry of "run", in file order.
using CaseTask = std::variant<AnalyzeTask, RealizeTask, LqrTuningTask, PosedTask>;

/// The "lqr" section: nominal diagonal weights and the initial state of the cost constraint.
struct CaseLqrWeights {
  Eigen::VectorXd q;   ///< diagonal of Q, one per plant state (> 0)
  Eigen::VectorXd r;   ///< diagonal of R, one per actuated input (> 0)
  Eigen::VectorXd x0;  ///< initial state of LqrWeightTuning's cost constraint (nonzero)
};

/// One published figure of the "published" section: a realization of the case's controller as a
/// source names it, and the values the source reports for it (NaN where it gives none).
struct PublishedFigure {
  std::string name;                                               ///< "name", as the source says
  double psi_total = std::numeric_limits<double>::quiet_NaN();    ///< "psi_total" (> 0)
  double real_radius = std::numeric_limits<double>::quiet_NaN();  ///< "real_radius" (> 0)
};

/// "published": figures a source reports for this loop, printed beside keel's own by
/// `keel analyze` (they are the source's, computed with its conventions, and not checked).
struct PublishedFigures {
  std::string source;                    ///< "source": who reports them, and with what caveats
  std::vector<PublishedFigure> figures;  ///< "figures", at least one
};

/// A validated case file, models converted and connected.
struct CaseFile {
  std::string source;       ///< file path (parse_case_file) or source name (parse_case_json)
  std::string name;         ///< "name": letters, digits, '.', '_', '-' (usable in paths)
  std::string description;  ///< "description", may be empty

  /// The effective plant: rows measured_outputs of C (and D), columns actuated_inputs of B (and
  /// D), at sample_time (discretized when the file's plant is continuous and sample_time > 0).
  StateSpace plant;
  /// The effective plant when the file gives a "sparse_state_space" plant (same selection). Then
  /// `plant` is its dense copy if it has at most dense_plant_limit states, and otherwise a
  /// placeholder without states (D, inputs, outputs and sample time only): a command that needs
  /// the dense plant takes it through dense_case_plant, which refuses such a case by name.
  std::optional<SparseStateSpace> sparse_plant;
  /// The effective controller: feedback_sign applied to its output (C_c, D_c negated for -1),
  /// at sample_time; form_closed_loop(plant, *controller) is the loop. Absent when the file has
  /// no controller (LQR tuning only).
  std::optional<StateSpace> controller;
  /// The same models before discretization when the file gave them continuous and sample_time
  /// > 0 (as connected: selection and sign applied); absent otherwise.
  std::optional<StateSpace> continuous_plant, continuous_controller;

  /// Sample time of the loop in seconds: the file's "sample_time", or the models' own common
  /// sample time when that is absent or 0. 0 = continuous loop.
  double sample_time = 0.0;
  Discretization plant_discretization = Discretization::ZeroOrderHold;
  Discretization controller_discretization = Discretization::Tustin;

  int feedback_sign = 1;                       ///< +1 or -1 (applied to the controller output)
  std::vector<Eigen::Index> measured_outputs;  ///< plant outputs the controller reads, 0-based
  std::vector<Eigen::Index> actuated_inputs;   ///< plant inputs the controller drives, 0-based

  FragilityOptions fragility;  ///< "fragility" (defaults of FragilityOptions)
  /// "stability_radius" when given (then used by every task); absent = each task's default.
  std::optional<StabilityRadiusOptions> stability_radius;
  std::optional<CaseLqrWeights> lqr;          ///< "lqr" when given
  std::optional<PublishedFigures> published;  ///< "published" when given
  std::vector<CaseTask> tasks;                ///< "run", in file order (empty when absent)
  Eigen::Index dense_plant_limit = 2000;      ///< CaseFileOptions::dense_plant_limit of the parse
};

/// c.plant, or CaseFileError "<source>: plant: N states in sparse_state_space form; <who> needs
/// the dense plant, which is kept only up to L states" when the case's sparse plant is larger
/// than its dense_plant_limit.
const StateSpace& dense_case_plant(const CaseFile& c, const std::string& who);

/// Throws CaseFileError "<source>: run[k].task: <why>" for the first realize task that cannot run
/// on the case's loop: a static-gain controller, or a dense loop that is not stable (a sparse
/// loop is checked by the search itself). The parser accepts such a file, since every other
/// command studies the loop as it is (analyze and certify report it UNSTABLE); the commands that
/// run the tasks (realize_case, keel bench) call this first.
void require_runnable_tasks(const CaseFile& c);

/// The largest case file parse_case_file reads, in bytes (256 MiB: room for 10^7 sparse entries).
inline constexpr std::uintmax_t kMaxCaseFileBytes = 256u << 20;

/// The largest sparse_state_space plant (states) keel takes, unless the environment variable
/// KEEL_MAX_SPARSE_STATES gives another cap (a whole number >= 1): the largest size whose cost was
/// measured (docs/large-plants.md, "Cost"). The parser refuses a larger plant as soon as it reads
/// plant.states, before the rest of the file is built in memory (a 2 * 10^6-state file took 10.8
/// s and 1.8 GB to be refused after the whole parse).
inline constexpr long kDefaultMaxSparseStates = 1000000;

/// The cap in force: KEEL_MAX_SPARSE_STATES when set (InvalidArgument naming it when it is not a
/// whole number >= 1), else kDefaultMaxSparseStates.
long max_sparse_states();

/// Reads and validates the case file at `path`. Throws CaseFileError (source = path) for an
/// unreadable, invalid or too large file (over kMaxCaseFileBytes) and for anything but a regular
/// file (a directory, FIFO or device: read_input_file), refused before reading; never returns a
/// partly valid case.
CaseFile parse_case_file(const std::string& path, const CaseFileOptions& options = {});

/// The same for JSON text; `source_name` starts every error message.
CaseFile parse_case_json(const std::string& text, const std::string& source_name,
                         const CaseFileOptions& options = {});

/// JSON text to a document, as every keel reader of JSON input takes it (case files,
/// `keel certify --realization`): CaseFileError "<source>: <where>: <what>" for a syntax error
/// (where = "line L column C"), a NaN or Infinity literal, a duplicate key, nesting deeper than
/// 32 levels, and a number that overflows (1e400) or underflows to 0 (1e-400) in double
/// precision (where = the JSON path of the value, e.g. "sample_time"), instead of a silent 0.
nlohmann::json parse_json_document(const std::string& text, const std::string& source);

/// The case's plant and controller as the file gives them (connected and signed): the continuous
/// models before any discretization (continuous_plant, continuous_controller) when the file
/// discretizes them at its sample_time, otherwise plant and controller (both continuous, or both
/// discrete at sample_time). InvalidArgument without a controller; CaseFileError through
/// dense_case_plant(c, who) for a sparse plant kept without its dense copy.
std::pair<StateSpace, StateSpace> case_models_as_given(const CaseFile& c, const std::string& who);

/// The case's plant and controller at sample time h seconds: the case's own models when h equals
/// its sample_time; otherwise the continuous models (the file's, or continuous_plant/controller)
/// discretized with the case's methods (h > 0) or returned as they are (h = 0). Throws
/// InvalidArgument when the case has no controller, or when its models are discrete and h differs
/// from their sample time.
std::pair<StateSpace, StateSpace> case_models_at(const CaseFile& c, double h);

/// The sample time of a study of the case's discrete loop (certify, finite precision, simulate,
/// Nyquist, delay, the sampled loop of analyze): the case's own sample_time when it has one (then
/// `h`, when given, must equal it), otherwise `h` when given, else `fallback`. InvalidArgument
/// "<option>: does not apply to a discrete case file (its sample_time, ... s, is the loop's)" for
/// a given h that differs; `option` is the caller's name for h ("--h" on the command line).
double study_sample_time(const CaseFile& c, std::optional<double> h, double fallback,
                         const std::string& option);

/// The input that set the sample time of a study of case c, for messages: "<source>:
/// sample_time" for a discrete case (its own), else `option` (the caller's name for h, "--h").
std::string study_sample_time_field(const CaseFile& c, const std::string& option);

/// Names used in case files: "zoh"/"tustin", "additive"/"multiplicative", "eigenvalue"/
/// "stability_distance", "all"/"skip_trivial", "unit"/"stability_margin"/"user".
std::string case_name_of(Discretization method);
std::string case_name_of(Perturbation perturbation);
std::string case_name_of(SensitivityOf sensitivity_of);
std::string case_name_of(ParameterWeighting weighting);
std::string case_name_of(EigenvalueWeighting weighting);

}  // namespace keel
