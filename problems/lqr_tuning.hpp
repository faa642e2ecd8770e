// LQR weight tuning as an NLP (docs/lqr-tuning.md): choose the diagonal LQR weights Q, R of a
// continuous plant x' = A x + B u so that the static state feedback u = -K x, K = R^-1 B^T P
// (P the stabilizing CARE solution), is hard to break when K is implemented inexactly, while
// the closed loop keeps its decay rate and stays close to the nominal design's cost.
//
// Variables x = [log q_1 .. log q_n, log r_1 .. log r_m] (natural logs of the diagonal entries).
// Objectives (static controller X = -K, the perturbations are those of the entries of K):
//   Psi:        f = log Psi_total(K)   (closed-loop eigenvalue sensitivity, FragilityOptions)
//   RealRadius: f = -log r_R(K)        (real stability radius for perturbations A - B (K + D))
// Constraints:
//   c_0 = spectral abscissa max_k Re lambda_k(A - B K) <= -sigma_min,
//   c_1 = J(K) / J_0 <= 1 + cost_margin, J(K) = x0^T P_K x0 the cost of u = -K x from x0 under
//         the NOMINAL weights (A_cl^T P_K + P_K A_cl + Q_0 + K^T R_0 K = 0), J_0 = J(K_0) the
//         optimal cost; so c_1 bounds the suboptimality of the tuned gain, c_1 >= 1 always.
// Derivatives (analytic, forward mode in the n + m variables): implicit differentiation of the
// CARE, A_cl^T dP + dP A_cl + dQ + K^T dR K = 0 (one Lyapunov solve per variable) and
// dK = R^-1 (B^T dP - dR K); eigenvalue/eigenvector first-order perturbation theory for Psi and
// the abscissa; the adjoint Lyapunov solution Y (A_cl Y + Y A_cl^T + x0 x0^T = 0) for J,
// dJ = <2 (R_0 K - B^T P_K) Y, dK>; the envelope theorem at the critical frequency for r_R.
// Psi is smooth where the closed-loop eigenvalues are simple; r_R and the abscissa are
// nonsmooth where the critical frequency or the rightmost eigenvalue switches, so
// capabilities().smooth is false for them (the gradients are then one element of the
// generalized gradient).
#pragma once

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "synthesis/eigen.hpp"

#include "solvers/problem.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/stability_radius.hpp"
#include "synthesis/state_space.hpp"

namespace keel {

/// The most random starts an LQR weight tuning takes (LqrTuningOptions::random_starts, --starts).
inline constexpr int kMaxTuningStarts = 100000;

/// What the tuning optimizes.
enum class LqrTuningObjective {
  Psi,         ///< min log Psi_total of the closed loop with respect to the entries of K
  RealRadius,  ///< max r_R with respect to real perturbations of K (f = -log r_R)
};

/// Parses "psi" and "rs" (or "rr"); InvalidArgument otherwise.
LqrTuningObjective parse_lqr_tuning_objective(const std::string& name);
std::string to_string(LqrTuningObjective objective);

struct LqrTuningOptions {
  LqrTuningObjective objective = LqrTuningObjective::Psi;
  /// Options of Psi_total. Supported: additive or multiplicative perturbation, eigenvalue or
  /// stability-distance (Re lambda) sensitivity, unit or stability-margin eigenvalue weights,
  /// all or skip-trivial parameter weighting (the mask is taken at the current K and held fixed
  /// in the derivative). User eigenvalue weights are refused (their number is tied to one loop).
  FragilityOptions fragility;
  /// r_R options; the critical frequency is refined to full precision so that the
  /// envelope-theorem gradient is exact where r_R is differentiable. The objective uses the
  /// frequency scan (certify off); design() reports the certified r_R when radius.certify.
  StabilityRadiusOptions radius{.refine_bits = 52};
  /// Bounds: each log weight within log_range of its nominal value (default: factor 100 either
  /// way).
  double log_range = 4.605170185988092;  // log(100)
  /// Required decay rate sigma_min (1/s) of c_0; NaN (default) = decay_fraction times the
  /// nominal design's decay rate -max Re lambda(A - B K_0).
  double sigma_min = std::numeric_limits<double>::quiet_NaN();
  double decay_fraction = 0.8;  ///< used when sigma_min is NaN; in (0, 1]
  /// eps of c_1: the tuned cost from x0 may exceed the optimal nominal cost by this fraction.
  double cost_margin = 0.1;
  /// Seeded random starts "random-0", ... uniform in the bounds (besides "nominal"); 0 to
  /// kMaxTuningStarts.
  int random_starts = 0;
  unsigned random_seed = 1;
};

/// One LQR design and its measures (everything at one point x).
struct LqrTunedDesign {
  Eigen::VectorXd q, r;            ///< diagonals of Q and R
  Eigen::MatrixXd K, P;            ///< gain (u = -K x) and CARE solution for (Q, R)
  Eigen::VectorXcd eigenvalues;    ///< of A - B K
  double psi_total = 0.0;          ///< Psi_total with respect to K (LqrTuningOptions::fragility)
  double real_radius = 0.0;        ///< r_R with respect to K (certified: radius.certify)
  double spectral_abscissa = 0.0;  ///< max Re lambda (1/s)
  double cost = 0.0;               ///< J(K) = x0^T P_K x0 under the nominal weights
  double cost_ratio = 0.0;         ///< J(K) / J_0
};

/// The NLP for a continuous plant (A, B) with nominal diagonal weights Q_0, R_0 (positive
/// diagonals) and the initial state x0 of the cost constraint. Throws InvalidArgument for a
/// discrete plant, wrong sizes, non-positive or non-finite weights, x0 = 0, invalid options
/// (log_range <= 0, decay_fraction outside (0, 1], cost_margin < 0, user eigenvalue weights) or
/// when the nominal design does not exist (NumericalError from the CARE).
class LqrWeightTuning : public Problem {
 public:
  LqrWeightTuning(const StateSpace& plant, const Eigen::VectorXd& q0, const Eigen::VectorXd& r0,
                  const Eigen::VectorXd& x0, const LqrTuningOptions& options = {});

  std::string name() const override;
  Eigen::Index dimension() const override { return n_ + m_; }
  Eigen::VectorXd lower_bounds() const override;
  Eigen::VectorXd upper_bounds() const override;
  /// "nominal" (x = logs of q0, r0) and the random starts.
  std::vector<StartingPoint> starting_points() const override;

  double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  Eigen::VectorXd gradient(const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  Eigen::Index constraint_count() const override { return 2; }
  /// c_0 in (-inf, -sigma_min], c_1 in (-inf, 1 + cost_margin].
  Eigen::VectorXd constraint_lower_bounds() const override;
  Eigen::VectorXd constraint_upper_bounds() const override;
  Eigen::VectorXd constraints(const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  Eigen::MatrixXd constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x) const override;
  ProblemCapabilities capabilities() const override;
  /// 0.5: the variables are log weights, and a first step of half a unit changes a weight 1.6x.
  double initial_step() const override { return 0.5; }

  /// The design at x with every measure (Psi and r_R both computed).
  LqrTunedDesign design(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// The nominal design (x = nominal start).
  const LqrTunedDesign& nominal() const { return nominal_; }
  Eigen::VectorXd nominal_point() const;
  double sigma_min() const { return sigma_min_; }
  const LqrTuningOptions& options() const { return options_; }
  /// The static-feedback closed loop of gain K in the keel convention (plant outputs = states,
  /// controller X = D_c = -K).
  ClosedLoop closed_loop(const Eigen::MatrixXd& K) const;

 private:
  struct Evaluation;
  /// Values and derivatives at x (the derivative part costs n + m small Lyapunov solves, little
  /// next to the CARE and r_R), cached for the last x: solvers ask for f, c and their
  /// derivatives at the same point in separate calls.
  const Evaluation& evaluate(const Eigen::Ref<const Eigen::VectorXd>& x) const;

  Eigen::MatrixXd A_, B_;
  Eigen::VectorXd q0_, r0_, x0_;
  LqrTuningOptions options_;
  Eigen::Index n_ = 0, m_ = 0;
  double sigma_min_ = 0.0;
  double cost0_ = 0.0;
  LqrTunedDesign nominal_;
  mutable std::shared_ptr<Evaluation> cache_;
};

}  // namespace keel
