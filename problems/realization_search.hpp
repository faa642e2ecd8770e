// The realization search as an NLP (docs/realization-search.md): find a similarity T of the
// controller (A_c -> T^-1 A_c T, B_c -> T^-1 B_c, C_c -> C_c T, D_c unchanged) that minimizes
// the closed-loop eigenvalue sensitivity Psi_total, maximizes the real stability radius r_R, or
// trades the two off. The transfer function of the controller, and hence the closed loop, does
// not change; only the coordinates (and so the effect of coefficient rounding) do.
#pragma once

#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "synthesis/eigen.hpp"

#include "solvers/problem.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/fwl_measures.hpp"
#include "synthesis/realization_bounds.hpp"
#include "synthesis/sensitivity_balancing.hpp"
#include "synthesis/sparse_loop.hpp"
#include "synthesis/sparse_state_space.hpp"
#include "synthesis/stability_radius.hpp"
#include "synthesis/state_space.hpp"

namespace keel {

/// The most random starts a realization search takes (RealizationSearchOptions::random_starts;
/// each start is a local solve, and the starting points are built up front).
inline constexpr int kMaxRandomStarts = 100000;

/// What the search optimizes over x = vec(U), T = T_ref U (see RealizationSearch).
enum class RealizationObjective {
  /// f = log Psi_total(T) (smooth, analytic gradient). The log makes the scale of f independent
  /// of the many decades Psi spans and leaves the minimizer unchanged.
  Psi,
  /// f = -log r_R(T) (nonsmooth: r_R is a sup over frequency): for derivative-free solvers
  /// (BOBYQA, COBYLA, Nelder-Mead, Sbplx). For gradient solvers see RealRadiusEpigraph.
  RealRadius,
  /// f = mix_weight * log Psi_total(T) - (1 - mix_weight) * log r_R(T) (derivative-free).
  Mixed,
  /// f = log M_L2(T), the closed-loop L2 transfer-function sensitivity (synthesis/fwl_measures.hpp,
  /// options.l2; analytic gradient). Dense discrete loops only.
  L2,
  /// f = log G(T), the roundoff noise gain of the implemented controller in the loop
  /// (options.noise, l2 or no scaling; analytic gradient). Dense discrete loops only.
  Noise,
  /// f = w_psi log Psi_total + w_l2 log M_L2 + w_noise log G (options.weights, each >= 0, not all
  /// 0): the scalarization of the multi-objective search (studies/fwl_pareto.hpp), the log of a
  /// weighted geometric mean, so the weights do not depend on the measures' units. Analytic
  /// gradient; dense discrete loops only.
  Weighted,
  /// f = log Psi_total of the delta-operator form of the realization T
  /// (synthesis/implicit_form.hpp:
  /// delta_form with options.delta_step; Psi over the form's coefficients Z, form_psi_total): the
  /// delta structure's own similarity search. Derivative-free solvers (no analytic gradient);
  /// dense discrete loops only.
  DeltaPsi,
};

/// True for the objectives defined on discrete loops only (L2, Noise, Weighted, DeltaPsi).
bool needs_discrete_loop(RealizationObjective objective);

/// Parses "psi", "rs" (or "rr"), "mix", "l2", "noise", "weighted", "delta-psi"; InvalidArgument
/// otherwise.
RealizationObjective parse_realization_objective(const std::string& name);
std::string to_string(RealizationObjective objective);

struct RealizationSearchOptions {
  RealizationObjective objective = RealizationObjective::Psi;
  /// Options of Psi_total (perturbation model, parameter and eigenvalue weights).
  FragilityOptions fragility;
  /// Options of r_R (frequency grid).
  StabilityRadiusOptions radius;
  double mix_weight = 0.5;  ///< in [0, 1], RealizationObjective::Mixed only
  /// Options of the L2 sensitivity and the roundoff noise gain (objectives L2, Noise, Weighted).
  L2SensitivityOptions l2;
  RoundoffNoiseOptions noise;
  /// Weights of log Psi_total, log M_L2 and log G (RealizationObjective::Weighted only).
  struct Weights {
    double psi = 1.0, l2 = 1.0, noise = 1.0;
  } weights;
  /// Step Delta (s) of the delta-operator form (RealizationObjective::DeltaPsi); 0 = the power of
  /// two nearest the sample time, so that the multiplications by it are shifts.
  double delta_step = 0.0;
  /// Equality constraints diag(T^-1 W T^-T) = 1 (l2 scaling of the controller states; W is the
  /// controllability Gramian of the controller states in the closed loop driven by white noise
  /// added to the controller input y, so it exists for controllers with integrators).
  bool l2_scaling = false;
  /// Inequality log ||T||_F + log ||T^-1||_F <= log(max_condition) when > 0 (the Frobenius
  /// condition number bounds cond_2(T) from above).
  double max_condition = 0.0;
  /// Box |U_ij - I_ij| <= variable_bound on the variables when > 0, i.e. around the Schur/QR
  /// transform (global solvers need finite bounds, and DIRECT starts at the centre; starts
  /// outside the box are projected onto it by the solvers). 0 = unbounded.
  double variable_bound = 0.0;
  /// Seeded random starts (named "random-0", "random-1", ...): I + 0.3 N(0,1)/sqrt(n_c), with
  /// columns scaled by factors in [0.5, 2], relative to the Schur/QR start. 0 to
  /// kMaxRandomStarts (the range of --starts and of a case file's "starts").
  int random_starts = 0;
  unsigned random_seed = 1;
  SensitivityBalancingOptions schur_qr;  ///< options of the Schur/QR start
};

/// vec(T) <-> T (column-major).
Eigen::VectorXd vec(const Eigen::MatrixXd& T);
Eigen::MatrixXd unvec(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Index n);

/// Psi_total and r_R of one controller realization (RealizationSearch::measures). r_R is
/// certified by level sets where the loop allows it; otherwise real_radius_certified is false
/// and real_radius_note says why (a report must say "r_R not certified" beside the value).
struct RealizationMeasures {
  double psi = 0.0;          ///< Psi_total (a partial sum for a sparse search)
  double real_radius = 0.0;  ///< r_R, in the units of the weighted perturbation of X
  bool real_radius_certified = false;
  std::string real_radius_note;  ///< why r_R is not certified; empty when it is
  /// M_L2 and the roundoff noise gain with the search's options; NaN unless the objective uses
  /// them (L2, Noise, Weighted).
  double l2 = std::numeric_limits<double>::quiet_NaN();
  double noise = std::numeric_limits<double>::quiet_NaN();
  /// Psi_total of the delta-operator form (NaN unless the objective is DeltaPsi).
  double delta_psi = std::numeric_limits<double>::quiet_NaN();
  /// Why one of l2, noise, delta_psi is NaN although the objective uses it (the first failure,
  /// e.g. a nearly singular Stein equation of a badly scaled realization); empty otherwise.
  std::string fwl_note;
};

/// The NLP for a plant and a dynamic controller (both continuous, or both discrete with the same
/// sample time). Variables: x = vec(U) (column-major, n_c^2 entries) with T = T_ref U, T_ref the
/// Schur/QR transform (the identity if it cannot be built). vec(T) itself is a poor scale: the
/// entries of a good T for a companion-form controller can be 1e-4 while others are 1e2, so
/// absolute solver tolerances and finite-difference steps would mean different things per
/// entry; relative to T_ref the optimum has entries of order one. T stays nonsingular in
/// practice because Psi and 1/r_R grow without bound as T approaches a singular matrix (the
/// controller's B_c = T^-1 B_c blows up); max_condition adds an explicit bound. Starting points:
/// "identity" (the controller as given), "modal" (normalized modal form), "balanced"
/// (balanced_realization), "schur-qr" (sensitivity_balancing_transform) and the random ones; a
/// start whose construction fails for this controller (e.g. balancing a non-minimal stable part) is
/// left out and listed in skipped_starts(). Throws InvalidArgument for a static controller or an
/// unstable closed loop.
class RealizationSearch : public Problem {
 public:
  RealizationSearch(const StateSpace& plant, const StateSpace& controller,
                    const RealizationSearchOptions& options = {});
  /// The search on a large sparse plant (synthesis/sparse_loop.hpp, docs/large-plants.md). The
  /// closed-loop eigenvalues do not depend on T, so the spectrum nearest the stability boundary
  /// (sparse_boundary_spectrum with `spectrum`) is computed once: Psi_total is the PARTIAL sum
  /// over those eigenvalues (partial_eigen_sensitivities into PsiOfTransform, the same set in
  /// every realization, so the search still minimizes one function of T), r_R is that of
  /// sparse_radii_of_transform, and the Schur/QR start balances the same partial
  /// sensitivities. Per evaluation the cost is that of a dense search with as many eigenvalues
  /// as were found, independent of the plant order. InvalidArgument as the dense constructor,
  /// and for l2_scaling (its Gramian is a Lyapunov solve of the whole loop) and user eigenvalue
  /// weights (the set is not known in advance).
  RealizationSearch(const SparseStateSpace& plant, const StateSpace& controller,
                    const RealizationSearchOptions& options = {},
                    const SparseSpectrumOptions& spectrum = {});
  /// The same with the loop's spectrum computed elsewhere (sparse_boundary_spectrum of this
  /// plant and controller's A_cl, e.g. shared by the searches of several objectives: the
  /// eigenvalues do not depend on the options). Not checked against the loop.
  RealizationSearch(const SparseStateSpace& plant, const StateSpace& controller,
                    const RealizationSearchOptions& options,
                    std::shared_ptr<const SparseSpectrum> spectrum);

  std::string name() const override;
  Eigen::Index dimension() const override { return nc_ * nc_; }
  std::vector<StartingPoint> starting_points() const override { return starts_; }
  Eigen::VectorXd lower_bounds() const override;
  Eigen::VectorXd upper_bounds() const override;
  double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  Eigen::VectorXd gradient(const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  Eigen::Index constraint_count() const override;
  Eigen::VectorXd constraint_lower_bounds() const override;
  Eigen::VectorXd constraint_upper_bounds() const override;
  Eigen::VectorXd constraints(const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  Eigen::MatrixXd constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  ProblemCapabilities capabilities() const override;
  /// 0.1: the variables are relative to the Schur/QR reference transform (entries of order one
  /// near the optimum), and NLopt's own first step can jump to a singular T from the start.
  double initial_step() const override { return 0.1; }

  Eigen::Index controller_order() const { return nc_; }
  const RealizationSearchOptions& options() const { return options_; }
  /// True for a search built on a SparseStateSpace plant.
  bool sparse() const { return sparse_loop_ != nullptr; }
  /// The dense plant and loop; InvalidArgument for a sparse search (use sparse_loop()).
  const StateSpace& plant() const;
  const ClosedLoop& loop() const;
  /// The sparse loop; InvalidArgument for a dense search.
  const SparseClosedLoop& sparse_loop() const;
  const StateSpace& controller() const { return controller_; }
  Eigen::Index plant_order() const;
  double sample_time() const { return controller_.sample_time(); }  ///< s; 0 = continuous
  /// The proved stability verdict of the loop: Stable for every dense search (the constructor
  /// refuses anything else); for a sparse search the spectrum's verdict, Stable or, above its
  /// dense certificate limit, NotEstablished (an Unstable one is refused).
  const StabilityAssessment& stability() const { return stability_; }
  /// The closed-loop eigenvalues the measures use: all of them (dense), or those found by the
  /// sparse spectrum (sparse).
  const Eigen::VectorXcd& closed_loop_eigenvalues() const { return eigenvalues_; }
  /// G(w) = M2 (s I - A_cl)^-1 M1 at T = I, s = jw or exp(jwh).
  Eigen::MatrixXcd frequency_response(double w) const { return radii_->response(w); }
  /// Psi_total (partial for a sparse search) and r_R of the loop with the controller K, computed
  /// from K alone (no T): psi_total / real_stability_radius; for a sparse search, K's own loop
  /// (eigenvectors by inverse iteration, a new sampling of its response) at the eigenvalues found
  /// at T = I, which are those of every realization (validate_realization checks that they are
  /// eigenvalues of K's loop), so that the partial sum runs over the same terms.
  /// With with_radius false r_R is not computed (NaN, note "not computed"): for callers that do
  /// not report it (a loop whose stability is not established has no margin to report).
  RealizationMeasures measures(const StateSpace& K, bool with_radius = true) const;
  /// The bounds over all realizations (synthesis/realization_bounds.hpp); for a sparse search
  /// the Psi bound is that of the partial sum.
  PsiLowerBound psi_bound() const;
  RadiusUpperBound radius_bound() const;
  /// Starts that could not be built, "name: reason".
  const std::vector<std::string>& skipped_starts() const { return skipped_; }

  /// T = T_ref unvec(x), and back.
  Eigen::MatrixXd transform(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  Eigen::VectorXd variables(const Eigen::MatrixXd& T) const;
  const Eigen::MatrixXd& reference_transform() const { return T_ref_; }

  /// Psi_total(T) and r_R(T) of the controller realization T (measures, not the objective).
  double psi(const Eigen::MatrixXd& T) const;
  double real_radius(const Eigen::MatrixXd& T) const;
  /// M_L2(T) and the roundoff noise gain G(T) (objectives L2, Noise, Weighted; InvalidArgument
  /// for a search whose objective does not use the measure).
  double l2_sensitivity(const Eigen::MatrixXd& T) const;
  double noise_gain(const Eigen::MatrixXd& T) const;
  /// Whether the objective uses M_L2 / the noise gain (L2, Noise, or Weighted with its weight > 0).
  bool uses_l2_sensitivity() const { return l2_ != nullptr; }
  bool uses_noise_gain() const { return noise_ != nullptr; }
  /// Whether the objective is the delta-operator form's Psi_total (DeltaPsi; delta_step() > 0).
  bool uses_delta_form() const { return delta_step_ > 0.0; }
  /// Psi_total of the delta-operator form of the realization T, and the step Delta it uses (s).
  double delta_psi(const Eigen::MatrixXd& T) const;
  double delta_step() const { return delta_step_; }
  /// r_R(T) with its critical frequency, gamma and destabilizing perturbation (of X_T).
  RealStabilityRadius real_radius_detail(const Eigen::MatrixXd& T) const;
  /// The transformed controller (T^-1 A_c T, T^-1 B_c, C_c T, D_c).
  StateSpace realization(const Eigen::MatrixXd& T) const;

 private:
  void check_options() const;
  // Starting points and T_ref; `schur_qr` builds the Schur/QR transform.
  void build_starts(const std::function<Eigen::MatrixXd()>& schur_qr);

  std::optional<StateSpace> plant_;
  StateSpace controller_;
  RealizationSearchOptions options_;
  Eigen::Index nc_ = 0;
  std::optional<ClosedLoop> loop_;
  std::shared_ptr<const SparseClosedLoop> sparse_loop_;
  SparseSpectrumOptions spectrum_options_;
  RealizationSearch(const SparseStateSpace& plant, const StateSpace& controller,
                    const RealizationSearchOptions& options, const SparseSpectrumOptions& spectrum,
                    std::shared_ptr<const SparseSpectrum> given);
  std::shared_ptr<const SparseSpectrum> spectrum_;  // sparse only
  StabilityAssessment stability_;
  std::shared_ptr<const PartialEigenSensitivities> sensitivities_;  // sparse only
  Eigen::VectorXcd eigenvalues_;
  std::unique_ptr<PsiOfTransform> psi_;
  std::unique_ptr<StabilityRadiiOfTransform> radii_;
  std::unique_ptr<L2SensitivityOfTransform> l2_;     // objectives L2, Weighted
  std::unique_ptr<RoundoffNoiseOfTransform> noise_;  // objectives Noise, Weighted
  double delta_step_ = 0.0;                          // objective DeltaPsi
  Eigen::MatrixXd T_ref_, T_ref_inv_;
  Eigen::MatrixXd W_;  // closed-loop Gramian of the controller states (l2 scaling)
  std::vector<StartingPoint> starts_;
  std::vector<std::string> skipped_;
};

/// Epigraph form of max r_R for gradient solvers (Ipopt, SLSQP, MMA/CCSAQ): variables [x; s]
/// (x as in RealizationSearch), minimize s subject to
///   log mu_R(G_T(w_j)) - s <= 0   for every w_j in `frequencies`,
/// so that at a solution exp(-s) = 1 / max_j mu_R(G_T(w_j)) >= r_R(T); the exchange loop
/// (maximize_real_radius in studies/realize) adds the true critical frequency of r_R(T) and solves
/// again until the two agree. Constraint gradients by the envelope theorem (real_mu_gradient)
/// and G_T = diag(I_p, T^-1) G diag(I_m, T). Uses the search's constraints too (appended after
/// the frequency rows); no variable bounds.
class RealRadiusEpigraph : public Problem {
 public:
  RealRadiusEpigraph(const RealizationSearch& search, std::vector<double> frequencies);

  std::string name() const override { return "real-radius-epigraph"; }
  Eigen::Index dimension() const override { return n_ + 1; }
  /// The search's starts, each with s = max_j log mu_R(G_T(w_j)) (feasible).
  std::vector<StartingPoint> starting_points() const override;
  double objective(const Eigen::Ref<const Eigen::VectorXd>& z) const override { return z[n_]; }
  Eigen::VectorXd gradient(const Eigen::Ref<const Eigen::VectorXd>& z) const override;
  Eigen::Index constraint_count() const override;
  Eigen::VectorXd constraint_lower_bounds() const override;
  Eigen::VectorXd constraint_upper_bounds() const override;
  Eigen::VectorXd constraints(const Eigen::Ref<const Eigen::VectorXd>& z) const override;
  Eigen::MatrixXd constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>& z) const override;
  ProblemCapabilities capabilities() const override { return {true, true, false}; }
  /// 0.1, as for the search (the same variables and s = log of a radius).
  double initial_step() const override { return 0.1; }
  /// Frequency rows depend on every variable; the search's own constraint rows not on s.
  std::vector<std::pair<Eigen::Index, Eigen::Index>> constraint_jacobian_structure() const override;

  /// max_j log mu_R(G_T(w_j)) at x (the smallest feasible s).
  double max_log_mu(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  const std::vector<double>& frequencies() const { return w_; }

 private:
  const RealizationSearch& search_;
  Eigen::Index nc_ = 0, n_ = 0;
  std::vector<double> w_;
  std::vector<Eigen::MatrixXcd> G_;  // G(w_j) at T = I
};

/// Solver-independent check of a returned T: cond_2(T) <= max_condition; the closed-loop
/// eigenvalues of the new realization match the original's (each within 1e-8 relative to
/// max(1, |lambda|), matched by sorting); the controller's frequency response matches the
/// original's to 1e-9 relative (to max_w ||K(jw)||) on 200 frequencies (log-spaced over the
/// controller's and plant's pole range, or linear to Nyquist); and the objective recomputed from
/// the realization alone (psi_total / real_stability_radius of its closed loop, no T) is finite
/// and equals the search's objective at x to 1e-6 (f is logarithmic, so 1e-6 relative in the
/// measure). `passed` only if all hold; `reasons` says which failed.
struct RealizationValidation {
  bool passed = false;
  double condition = 0.0;                 ///< cond_2(T)
  double eigenvalue_error = 0.0;          ///< max relative eigenvalue mismatch
  double frequency_response_error = 0.0;  ///< max |K_T - K| / max |K| over the grid
  double objective = 0.0;                 ///< recomputed objective (problem's f)
  double psi = 0.0, real_radius = 0.0;    ///< the measures at T
  /// M_L2, the roundoff noise gain and the delta form's Psi_total at T (NaN unless the
  /// objective uses them)
  double l2 = std::numeric_limits<double>::quiet_NaN();
  double noise = std::numeric_limits<double>::quiet_NaN();
  double delta_psi = std::numeric_limits<double>::quiet_NaN();
  bool real_radius_certified = false;  ///< r_R certified (RealizationMeasures)
  std::string real_radius_note;        ///< why not, when it is not
  std::vector<std::string> reasons;
};
RealizationValidation validate_realization(const RealizationSearch& search,
                                           const Eigen::Ref<const Eigen::VectorXd>& x,
                                           double max_condition = 1e8);
/// validate_realization as multi_start's validator: "" when it passes, else its first reason.
/// `search` must outlive the returned function.
std::function<std::string(const Eigen::VectorXd&)> realization_validator(
    const RealizationSearch& search);
/// The same checks for a realization as it will be reported or implemented (e.g. read back from
/// a file), against the transform x it claims to come from.
RealizationValidation validate_realization(const RealizationSearch& search,
                                           const Eigen::Ref<const Eigen::VectorXd>& x,
                                           const StateSpace& realization,
                                           double max_condition = 1e8);

}  // namespace keel
