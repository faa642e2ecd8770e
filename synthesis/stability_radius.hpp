// Real stability radius of a closed loop under unstructured real perturbations of the controller
// parameters (Qiu, Bernhardsson, Rantzer, Davison, Young, Doyle, Automatica 31(6), 1995;
// docs/references.md section 3):
//   r_R = inf { ||Delta||_2 : Delta real, A_cl + M1 Delta M2 not stable }
//       = [ sup_{s on boundary} mu_R(G(s)) ]^-1,
//   mu_R(M) = inf_{gamma in (0,1]} sigma_2([Re M, -gamma Im M; Im M / gamma, Re M]),
// with G(s) = M2 (sI - A_cl)^-1 M1, boundary = imaginary axis or unit circle.
#pragma once

#include <complex>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>
#include "synthesis/eigen.hpp"

#include "synthesis/closed_loop.hpp"
#include "synthesis/peak_certificate.hpp"
#include "synthesis/state_space.hpp"

namespace keel {

/// mu_R(M) and the minimizing gamma. For a real M (||Im M|| <= 1e-14 ||M||) mu_R = sigma_1(M)
/// and gamma = 1. The inner problem is quasiconvex in gamma; it is solved by Brent's method
/// (Boost.Math) in log(gamma) on [1e-8, 1], with both endpoints compared.
struct RealMu {
  double mu = 0.0;
  double gamma = 1.0;
};
RealMu real_mu(const Eigen::Ref<const Eigen::MatrixXcd>& M);

/// mu_R(M) with its derivative with respect to M: d mu = Re tr(Z^H dM) = sum Re Z .* Re dM +
/// Im Z .* Im dM, from the singular vectors (u, v) of sigma_2 at the minimizing gamma (envelope
/// theorem; for real M, mu = sigma_1 and Z = u_1 v_1^T; at gamma = 1, where sigma_2(P) =
/// sigma_1(M) is a double singular value of P, from the complex SVD of M). Valid where sigma_2 is a
/// simple singular value; at a multiple one this is one element of the generalized gradient.
struct RealMuGradient {
  double mu = 0.0;
  double gamma = 1.0;
  Eigen::MatrixXcd Z;  ///< same size as M
};
RealMuGradient real_mu_gradient(const Eigen::Ref<const Eigen::MatrixXcd>& M);

/// The eigenvalues of A (Eigen::EigenSolver) with the first-order rounding bound of each,
/// min(kappa_k n eps, sqrt(n eps)) ||A||_F (see boundary_clearance). NumericalError if the
/// eigensolver fails.
struct EigenvalueRoundingBounds {
  Eigen::VectorXcd eigenvalues;
  Eigen::VectorXd bounds;  ///< bounds[k]: rounding bound of eigenvalues[k] (same units)
};
EigenvalueRoundingBounds eigenvalue_rounding_bounds(const Eigen::MatrixXd& A);

/// Signed distance of lambda to the stability boundary: -Re(lambda) (continuous, h = 0) or
/// 1 - |lambda| (discrete, h > 0); > 0 on the stable side.
double boundary_distance(std::complex<double> lambda, double sample_time);

/// Whether every eigenvalue of A is certifiably on the stable side: farther from the stability
/// boundary than its rounding error, the first-order bound kappa_k n eps ||A||_F (kappa_k =
/// ||y_k|| ||x_k|| with y_k^H x_k = 1; n eps ||A||_F the eigensolver's backward error for n
/// states), capped at sqrt(n eps) ||A||_F, the size of the rounding split of a double defective
/// eigenvalue. A pole on the boundary may be computed on its stable
/// side (s = 0 came out as -8e-17); r_R, r_C and the realization search treat such a loop as not
/// stable. Distances are signed: -Re(lambda) (continuous) or 1 - |lambda| (discrete, h > 0).
struct BoundaryClearance {
  bool clear = true;      ///< every eigenvalue is farther than its bound on the stable side
  bool unstable = false;  ///< the reported eigenvalue is not stable (is_stable_eigenvalue)
  std::complex<double> eigenvalue{};  ///< the first offending eigenvalue (when !clear)
  double distance = 0.0;              ///< its signed distance to the boundary
  double bound = 0.0;                 ///< its rounding bound (0 when unstable)
};
/// An unstable eigenvalue is reported in preference to one within its bound. NumericalError if
/// the eigensolver fails.
BoundaryClearance boundary_clearance(const Eigen::MatrixXd& A, double sample_time);

/// A stability verdict that errs only on the safe side: Stable is reported only when the method
/// proves it (every eigenvalue farther from the boundary than its rounding bound); Unstable when
/// an eigenvalue is on or outside the boundary (not asymptotically stable); otherwise
/// NotEstablished, with the reason.
enum class StabilityVerdict { Stable, Unstable, NotEstablished };
/// "stable", "unstable" or "not established".
std::string to_string(StabilityVerdict verdict);

struct StabilityAssessment {
  StabilityVerdict verdict = StabilityVerdict::NotEstablished;
  /// The verdict was decided by the exact rational test (stability_verdict, exact_stability.hpp)
  /// rather than by floating point with its rounding bound.
  bool exact = false;
  /// One line: how the verdict was reached, or why stability is not established.
  std::string reason;
  /// The eigenvalue that decided it: an unstable one, the one within its bound, or (Stable) the
  /// one nearest the boundary. NaN when there is none (no states).
  std::complex<double> critical_eigenvalue{std::numeric_limits<double>::quiet_NaN(), 0.0};
};

/// The verdict of boundary_clearance on a dense A (continuous for sample_time 0, else discrete).
StabilityAssessment assess_stability(const Eigen::MatrixXd& A, double sample_time);

struct StabilityRadiusOptions {
  /// Points of the initial frequency grid, log-spaced: over [1e-3, 1e2] x the range of closed-loop
  /// eigenvalue moduli for continuous loops; from 1e-3 x the smallest |log z_k| / h to the
  /// Nyquist frequency pi/h for discrete ones. Added: w = 0, the Nyquist frequency (discrete),
  /// and the imaginary parts (angles / h) of lightly damped closed-loop eigenvalues (damping
  /// ratio < 0.5; every eigenvalue for discrete loops).
  int grid_points = 400;
  /// Skip grid points whose upper bounds on mu_R, ||G||_F >= (sum sigma_i^8)^(1/8) >= sigma_1(G)
  /// and sigma_2(P(gamma_best)), cannot beat the best mu_R found so far. The grid maximum is
  /// exactly that of the full scan (false: mu_R at every grid point); refinement starts from the
  /// evaluated local maxima (a pruned neighbour never disqualifies one), so only a peak between
  /// two pruned grid points could be found by the full scan alone. Tests compare the two on
  /// random loops and on every UH-60 realization, continuous and discrete.
  bool use_bounds = true;
  /// Interior local maxima of mu_R on the grid with mu_R >= refine_fraction * (best grid value)
  /// are refined by Brent's method over the two neighbouring grid intervals.
  double refine_fraction = 0.5;
  /// Precision of that refinement: Brent in w (and in log gamma inside it) to ~2^-(bits-1)
  /// relative, at most ~1.5e-8 (bits >= 27; Brent's limit); in [8, 52]. 20 suffices for r_R to
  /// ~1e-10 relative (the peak is flat); gradients by the envelope theorem need w* itself, and
  /// 52 (about three times the refinement cost) makes d mu_R / dw at w* negligible.
  int refine_bits = 20;
  /// After the scan, certify the peak over the whole boundary by level sets
  /// (certify_boundary_peak, synthesis/peak_certificate.hpp): mu_R(w) <= (1 +
  /// certificate_tolerance) mu_R(w*) at every frequency, raising the peak where the scan missed
  /// a higher one. false: the scan alone (kept to measure what the certificate changes; the
  /// result is then reported as not certified).
  bool certify = true;
  /// Relative tolerance of the certificate: the radius is at most (1 + tolerance) times the true
  /// r_R. > 0.
  double certificate_tolerance = 1e-9;
  /// Largest level-set pencil (4 N + 2 (p + n_c) + 2 (m + n_c) for N closed-loop states) the
  /// certificate is run on; above, the radius is reported as not certified. The default (about
  /// 140 closed-loop states, 1.2 s per pencil; PeakCertificateOptions::max_pencil_dimension)
  /// leaves the sparse path (above 200 states) uncertified unless raised.
  Eigen::Index certificate_max_pencil = 600;
};
struct RealStabilityRadius {
  /// r_R; 0 if the closed loop is not stable or has an eigenvalue within its rounding error
  /// (kappa_k eps ||A_cl||_F, at most sqrt(eps) ||A_cl||_F) of the boundary; +inf if mu_R == 0.
  double radius = 0.0;
  double frequency = 0.0;  ///< critical w in rad/s (boundary point s = jw or z = exp(jwh))
  double gamma = 1.0;      ///< minimizing gamma at the critical frequency
  /// A real (m + n_c) x (p + n_c) perturbation of X with ||Delta||_2 = r_R that puts a closed-loop
  /// eigenvalue on the stability boundary at the critical frequency (empty if radius is 0 or inf).
  Eigen::MatrixXd destabilizing_perturbation;
  /// True when the radius is guaranteed: 0 for a loop that is not stable, or a peak certified
  /// over the whole boundary (radius <= (1 + certificate_tolerance) r_R). False: the value is
  /// that of the frequency scan, which can miss a narrow peak and so overstate r_R.
  bool certified = false;
  /// The relative tolerance certified: certificate_tolerance, or 1e3 / 1e6 times it where the
  /// level sets had to be loosened (PeakCertificateOptions::max_level_sets); 0 for a loop that is
  /// not stable (the radius 0 is exact) or when not certified.
  double certified_tolerance = 0.0;
  /// Why the radius is not certified (empty when it is).
  std::string not_certified_reason;
};

/// r_R of the loop (continuous or discrete by loop.sample_time): scan of the frequency grid with
/// upper-bound pruning (see StabilityRadiusOptions), Brent refinement of the local maxima, and
/// mu_R at the critical frequency to full precision by real_mu.
RealStabilityRadius real_stability_radius(const ClosedLoop& loop,
                                          const StabilityRadiusOptions& options = {});

/// H-infinity norm sup over the boundary of sigma_max(G) of a stable system, by the
/// Boyd-Balakrishnan / Bruinsma-Steinbuch level-set iteration on the Hamiltonian matrix
/// (imaginary-axis eigenvalues of H(gamma) are the frequencies where gamma is a singular value).
/// Discrete systems are mapped by z = (1 + s)/(1 - s), which preserves the norm, and the
/// frequency is mapped back. Converges quadratically. `norm` is sigma_max(G) attained at
/// `frequency`, at most 2 * tolerance (relative) below the supremum.
struct HinfNorm {
  double norm = 0.0;
  double frequency = 0.0;  ///< rad/s where the peak is attained
};
/// Throws InvalidArgument for an unstable system.
HinfNorm hinf_norm(const StateSpace& sys, double tolerance = 1e-10);

/// Complex stability radius r_C = 1 / ||G||_inf (unstructured complex perturbations of X),
/// 0 for an unstable loop (or one within rounding of the boundary, as for r_R), +inf when G = 0.
struct ComplexStabilityRadius {
  double radius = 0.0;
  double frequency = 0.0;
  /// As RealStabilityRadius::certified: the level-set method (or a certified grid peak).
  bool certified = false;
  double certified_tolerance = 0.0;  ///< as RealStabilityRadius::certified_tolerance
  std::string not_certified_reason;  ///< empty when certified
};
ComplexStabilityRadius complex_stability_radius(const ClosedLoop& loop);

/// G(s) = M2 (sI - A_cl)^-1 M1 of the loop at the boundary point for frequency w (rad/s).
Eigen::MatrixXcd loop_frequency_response(const ClosedLoop& loop, double w);

/// G(w) = M2 (s(w) I - A_cl)^-1 M1 of one loop at many frequencies, s(w) = jw (continuous) or
/// exp(jwh) (discrete). With A_cl = V diag(lambda) V^-1 and cond_1(V) <= 1e6 each evaluation is
/// G = (M2 V) diag(1 / (s - lambda)) (V^-1 M1), O(N (p + n_c)(m + n_c)); otherwise (defective or
/// nearly defective A_cl) a complex LU of s I - A_cl per frequency.
class LoopFrequencyResponse {
 public:
  explicit LoopFrequencyResponse(const ClosedLoop& loop);
  Eigen::MatrixXcd operator()(double w) const;
  /// Closed-loop eigenvalues (from the one eigen-decomposition).
  const Eigen::VectorXcd& eigenvalues() const { return lambda_; }
  double sample_time() const { return h_; }
  /// True when the diagonalization is used (see above).
  bool modal() const { return modal_; }

 private:
  double h_ = 0.0;
  bool modal_ = false;
  Eigen::VectorXcd lambda_;
  Eigen::MatrixXcd left_, right_;  // M2 V and V^-1 M1 (modal), or M2 and M1
  Eigen::MatrixXcd minus_A_;       // -A_cl (LU path)
};

/// G_T = diag(I_p, T^-1) G diag(I_m, T) in place: the loop response for the controller
/// realization T (A_c -> T^-1 A_c T, B_c -> T^-1 B_c, C_c -> C_c T), Tinv = T^-1.
void transform_frequency_response(Eigen::MatrixXcd& G, const Eigen::MatrixXd& T,
                                  const Eigen::MatrixXd& Tinv);

/// The frequency grid real_stability_radius scans (see StabilityRadiusOptions), sorted, no
/// duplicates, for a loop with closed-loop eigenvalues `eigenvalues` and sample time h (0 =
/// continuous).
std::vector<double> boundary_frequency_grid(const Eigen::VectorXcd& eigenvalues, double h,
                                            int grid_points);

/// The scan and refinement behind real_stability_radius for any evaluator of G: G[i] = G(grid[i])
/// on a sorted grid (rad/s), at(w) = G(w) elsewhere (Brent refinement), then the certificate on
/// `system` (the triple (A_cl, M1, M2) whose response `at` evaluates) when options.certify; with
/// no triple the result is not certified. The caller has checked stability; r_R = +inf when
/// mu_R vanishes on the grid (not certified). NumericalError if mu_R is NaN.
RealStabilityRadius real_stability_radius_on_grid(const std::vector<double>& grid,
                                                  const std::vector<Eigen::MatrixXcd>& G,
                                                  const std::function<Eigen::MatrixXcd(double)>& at,
                                                  const StabilityRadiusOptions& options,
                                                  const BoundaryTriple* system = nullptr);

/// r_C = 1 / sup sigma_1(G) from G on the grid with Brent refinement (40 bits in w) of the
/// local maxima within options.refine_fraction of the best, then certified (and raised where the
/// grid missed a peak) by the H-infinity level sets on `system` when options.certify. Without
/// the certificate the grid value is a lower bound on the supremum (an upper bound on r_C),
/// reported as not certified.
ComplexStabilityRadius complex_stability_radius_on_grid(
    const std::vector<double>& grid, const std::vector<Eigen::MatrixXcd>& G,
    const std::function<Eigen::MatrixXcd(double)>& at, const StabilityRadiusOptions& options,
    const BoundaryTriple* system = nullptr);

/// r_R and r_C as functions of a similarity T of the controller (A_c -> T^-1 A_c T,
/// B_c -> T^-1 B_c, C_c -> C_c T; the same convention as PsiOfTransform). The closed-loop poles
/// do not depend on T and G_T(s) = diag(I_p, T^-1) G(s) diag(I_m, T), so G is evaluated once on
/// the grid and each evaluation only rescales it (plus G at the Brent refinement points).
class StabilityRadiiOfTransform {
 public:
  explicit StabilityRadiiOfTransform(const ClosedLoop& loop,
                                     const StabilityRadiusOptions& options = {});
  /// From a response computed elsewhere (e.g. a sparse loop, sparse_radii_of_transform in
  /// synthesis/sparse_loop.hpp): G[i] = G(grid[i]) at T = I on the sorted grid (rad/s) and
  /// response(w) = G(w) for the refinement; `stable` as stable() (false: every radius is 0).
  /// `response` is called from the const members, so it must be safe to call concurrently if
  /// the object is shared between threads. `system`, when given, is the dense triple (A_cl, M1,
  /// M2) of that response, for the certificate; without it the radii are not certified.
  StabilityRadiiOfTransform(Eigen::Index controller_order, bool stable, std::vector<double> grid,
                            std::vector<Eigen::MatrixXcd> G,
                            std::function<Eigen::MatrixXcd(double)> response,
                            const StabilityRadiusOptions& options = {},
                            std::optional<BoundaryTriple> system = std::nullopt);

  Eigen::Index controller_order() const { return nc_; }
  /// False if the loop is not stable or within rounding of the boundary (every radius is then 0).
  bool stable() const { return stable_; }
  /// r_R of the loop with controller realization T (the destabilizing perturbation is that of
  /// X_T = diag(I_m, T^-1) X diag(I_p, T)). Equals real_stability_radius of the transformed loop
  /// to the refinement tolerance. InvalidArgument for a wrong size, NumericalError if T is
  /// singular.
  RealStabilityRadius real(const Eigen::Ref<const Eigen::MatrixXd>& T) const;
  /// The same with the certificate on or off (off: the frequency scan alone, several times
  /// faster at a peak where the minimizing gamma is a crossing; what an optimizer evaluates,
  /// while every reported value is certified).
  RealStabilityRadius real(const Eigen::Ref<const Eigen::MatrixXd>& T, bool certify) const;
  /// r_C = 1 / sup sigma_1(G_T) from the same grid with Brent refinement of the largest local
  /// maxima, certified by the level sets as complex_stability_radius_on_grid.
  ComplexStabilityRadius complex(const Eigen::Ref<const Eigen::MatrixXd>& T) const;
  /// Number of grid frequencies.
  std::size_t grid_size() const { return grid_.size(); }
  /// G(w) at T = I from the loop's response (rad/s).
  Eigen::MatrixXcd response(double w) const { return response_(w); }

 private:
  std::vector<Eigen::MatrixXcd> transformed_grid(const Eigen::MatrixXd& T,
                                                 const Eigen::MatrixXd& Tinv) const;
  /// The triple of G_T: B = M1 diag(I_m, T), C = diag(I_p, T^-1) M2 (A_cl does not change).
  std::optional<BoundaryTriple> transformed_system(const Eigen::MatrixXd& T,
                                                   const Eigen::MatrixXd& Tinv) const;
  Eigen::Index nc_ = 0;
  bool stable_ = false;
  StabilityRadiusOptions options_;
  std::function<Eigen::MatrixXcd(double)> response_;
  std::vector<double> grid_;
  std::vector<Eigen::MatrixXcd> G_;       // G at the grid frequencies, T = I
  std::optional<BoundaryTriple> system_;  // (A_cl, M1, M2) for the certificate, when known
};

}  // namespace keel
