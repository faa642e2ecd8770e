// Closed loops of a large sparse plant and a small dense controller (docs/large-plants.md).
// Same conventions as synthesis/closed_loop.hpp: u = D_c y + C_c x_c
// is ADDED to the plant input, X = [D_c C_c; B_c A_c], closed-loop state [x_p; x_c],
//   A_cl = [A_p + B_p D_c C_p, B_p C_c; B_c C_p, A_c],
//   G(s) = M2 (sI - A_cl)^-1 M1, M1 = [B_p 0; 0 I], M2 = [C_p 0; 0 I]   ((p + n_c) x (m + n_c)).
// Frequency responses use a complex sparse LU of KLU (SuiteSparse) whose symbolic analysis (BTF
// and AMD ordering) is computed once and reused at every frequency; the controller part is folded
// in by a Schur complement of n_c x n_c, never by factoring the bordered matrix (except as a
// fallback, below). The eigenvalues that decide stability come from Arnoldi (Spectra) on operators
// applied through KLU factorizations; the whole spectrum of a large A_cl is never computed.
#pragma once

#include <complex>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/SparseCore>
#include "synthesis/eigen.hpp"

#include "synthesis/closed_loop.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/realization_bounds.hpp"
#include "synthesis/sparse_state_space.hpp"
#include "synthesis/stability_radius.hpp"
#include "synthesis/state_space.hpp"

namespace keel {

/// A sparse plant (D_p = 0) in feedback with a dense controller.
struct SparseClosedLoop {
  SparseStateSpace plant;
  StateSpace controller;
  Eigen::MatrixXd X;   ///< [D_c C_c; B_c A_c]
  SparseMatrixD A_cl;  ///< (n_p + n_c) square, sparse (the controller blocks are n_c wide)
  Eigen::Index plant_order = 0, controller_order = 0;
  double sample_time = 0.0;  ///< s; 0 = continuous
};

/// Forms the loop. Requirements (InvalidArgument otherwise, as form_closed_loop): plant D = 0,
/// controller inputs == plant outputs, controller outputs == plant inputs, equal sample times.
SparseClosedLoop form_sparse_closed_loop(const SparseStateSpace& plant,
                                         const StateSpace& controller);

/// The dense ClosedLoop of the same plant and controller (for moderate n only).
ClosedLoop to_dense(const SparseClosedLoop& loop);

/// Frequency responses of a sparse loop at boundary points s = jw (continuous) or z = exp(jwh)
/// (discrete), w in rad/s. Per frequency: one numeric KLU factorization of
/// S11 = sI - A_p - B_p D_c C_p (symbolic analysis from the constructor), m solves,
/// W = C_p S11^-1 B_p (p x m), and the n_c x n_c Schur complement Sc = sI - A_c - B_c W C_c:
///   G = [W + W C_c Sc^-1 B_c W, W C_c Sc^-1; Sc^-1 B_c W, Sc^-1],   P = (I + W D_c)^-1 W.
/// Where S11 is singular (a pole of the plant with the static part D_c closed, on the boundary)
/// G comes from an LU of the whole bordered sI - A_cl instead (counted in bordered_solves()).
/// Not thread-safe (the factorization is reused); use one object per thread.
class SparseLoopResponse {
 public:
  explicit SparseLoopResponse(const SparseClosedLoop& loop);
  /// G(w) = M2 (sI - A_cl)^-1 M1. NumericalError if sI - A_cl is singular.
  Eigen::MatrixXcd operator()(double w);
  /// P(w) = C_p (sI - A_p)^-1 B_p of the plant alone (p x m). NumericalError at a plant pole.
  Eigen::MatrixXcd plant(double w);
  /// L(w) = -K(w) P(w) (m x m), the loop transfer of synthesis/nyquist.hpp.
  Eigen::MatrixXcd loop_transfer(double w);
  double sample_time() const { return h_; }
  /// Evaluations that fell back to the bordered LU (S11 singular).
  int bordered_solves() const { return bordered_solves_; }

 private:
  bool factor_s11(std::complex<double> s);  // false if singular
  Eigen::MatrixXcd bordered(std::complex<double> s);
  std::complex<double> point(double w) const;

  struct Impl;
  std::shared_ptr<Impl> impl_;
  double h_ = 0.0;
  int bordered_solves_ = 0;
};

/// Options of the partial eigenvalue computations.
struct SparseSpectrumOptions {
  /// Eigenvalues wanted nearest each shift (at most N - 2).
  int count = 12;
  /// Shifts on the boundary besides s = 0: continuous, j w_k for w_k log-spaced over
  /// [smallest |lambda| found at s = 0, ||A||_1]; discrete, exp(j pi k / shifts), k = 0..shifts.
  int shifts = 8;
  /// At most this order, the dense eigensolver (Eigen) is used instead of Arnoldi.
  Eigen::Index dense_limit = 200;
  int max_iterations = 300;  ///< Arnoldi restarts at the first shift (s = 0 or z = 1)
  /// Arnoldi restarts at each other shift: one that sees a cluster stops here and keeps what
  /// converged (most of the cost of a large spectrum otherwise).
  int secondary_iterations = 40;
  double tolerance = 1e-10;  ///< Spectra's relative tolerance on the Ritz values
  /// Above dense_limit and up to this order, the stability verdict is proved by the dense
  /// eigenvalues of the whole A (LAPACK dgeev; about 2 s at 1000 states, 15 s at 2000, on the
  /// 2-core machines keel is tested on) with the rounding bound of boundary_clearance. Above it
  /// no "stable" verdict is given: the partial spectrum cannot exclude an unstable eigenvalue
  /// far from every shift. 0 = never.
  Eigen::Index certificate_limit = 1500;
};

/// The eigenvalues of a (large, sparse) A nearest the stability boundary, by shift-invert
/// Arnoldi (Spectra GenEigsComplexShiftSolver, operator Re{(A - sigma I)^-1} applied through a
/// complex KLU factorization per shift): the `count` eigenvalues nearest each shift sigma on
/// the boundary (continuous: 0 and j w_k; discrete: points of the unit circle), merged. Up to
/// dense_limit, every eigenvalue (Eigen's EigenSolver).
///
/// A PARTIAL spectrum above dense_limit: `stable` says only that no eigenvalue FOUND is
/// unstable; an unstable eigenvalue far from every shift relative to its neighbours can be
/// missed. `verdict` is the proved statement: up to dense_limit and certificate_limit it comes
/// from the dense eigenvalues of the whole A (assess_stability; the dense path's own test), above
/// it is Unstable when an eigenvalue found (with a small residual) is not stable and otherwise
/// NotEstablished, never Stable. At every shift the Ritz values that converged are kept and a
/// shift where not all did is counted in unconverged_shifts; where the first one (s = 0 or z = 1,
/// max_iterations restarts) does not converge, first_shift_converged and `clear` are false (no
/// radius is computed from such a spectrum). A shift that is itself an eigenvalue (A - sigma I
/// singular) is reported as one.
struct SparseSpectrum {
  Eigen::VectorXcd eigenvalues;   ///< those found (every eigenvalue at most dense_limit)
  double smallest_modulus = 0.0;  ///< min |lambda| over those found
  double modulus_bound = 0.0;     ///< ||A||_1 >= spectral radius
  bool stable = false;            ///< no eigenvalue found outside the stability region
  /// Stable and each found eigenvalue farther than 1e4 eps ||A||_F from the boundary: the
  /// rounding bound of boundary_clearance with the eigenvector condition kappa taken as 1e4
  /// and without its factor n (not computed here; a worse-conditioned eigenvalue within its own
  /// bound is not rejected). The dense path (dense_limit) uses the computed kappa.
  bool clear = false;
  /// Largest signed distance to the boundary: max Re lambda (continuous) or max |lambda| - 1
  /// (discrete); negative = stable.
  double boundary_distance = 0.0;
  std::string method;                        ///< "dense" or "shift-invert-arnoldi"
  std::vector<std::complex<double>> shifts;  ///< the shifts used (Arnoldi only)
  int arnoldi_operations = 0;                ///< operator applications (0 for dense)
  int unconverged_shifts = 0;                ///< shifts where not all `count` Ritz values converged
  bool first_shift_converged = true;         ///< Arnoldi at s = 0 (or z = 1) converged
  /// Arnoldi only: the largest relative change max |lambda - ritz| / max(1, |ritz|) made by the
  /// refinement of each Ritz value (Rayleigh quotient iteration, until the relative eigenpair
  /// residual is below 1e-13 or 8 steps).
  double refinement_change = 0.0;
  /// The stability verdict (see above) and its one-line reason.
  StabilityVerdict verdict = StabilityVerdict::NotEstablished;
  std::string verdict_reason;
};
SparseSpectrum sparse_boundary_spectrum(const SparseMatrixD& A, double sample_time,
                                        const SparseSpectrumOptions& options = {});

/// r_R of a sparse loop: the scan and refinement of real_stability_radius on the grid of
/// boundary_frequency_grid built from the eigenvalues of sparse_boundary_spectrum (their range
/// extended to [smallest_modulus, modulus_bound]), with G from SparseLoopResponse. 0 when the
/// spectrum is not clear of the boundary.
RealStabilityRadius real_stability_radius(const SparseClosedLoop& loop,
                                          const StabilityRadiusOptions& options = {},
                                          const SparseSpectrumOptions& spectrum = {});

/// r_C = 1 / sup_w sigma_max(G(w)) of a sparse loop on the same grid with Brent refinement of
/// the local maxima (complex_radius_on_grid); 0 when not clear of the boundary.
ComplexStabilityRadius complex_stability_radius(const SparseClosedLoop& loop,
                                                const StabilityRadiusOptions& options = {},
                                                const SparseSpectrumOptions& spectrum = {});

/// Psi_total of a sparse loop as a PARTIAL sum: the terms w_k ||(d q_k / dX) .* W||_F^2 of
/// psi_total (synthesis/fragility.hpp, same options) over the eigenvalues of
/// sparse_boundary_spectrum only (those nearest the stability boundary; every eigenvalue up to
/// dense_limit, where it equals psi_total), completed by conjugation. Right and left eigenvectors
/// of each eigenvalue lambda come from two steps of inverse iteration with KLU factorizations of
/// A_cl - sigma I and A_cl^T - sigma I, sigma = lambda + 1e-9 max(1, |lambda|) (the left ones from
/// the transposed problem). InvalidArgument for EigenvalueWeighting::User (the set is not known
/// in advance).
struct SparsePsi {
  double psi = 0.0;              ///< the partial sum (+inf when not well defined)
  Eigen::VectorXcd eigenvalues;  ///< the eigenvalues included
  Eigen::VectorXd terms;         ///< their terms (weights included), same order
  /// Largest relative eigenpair residual ||A x - lambda x|| / (||A||_1 ||x||) over the right and
  /// left vectors; above 1e-8 (or a near-zero y^H x) the sum is not well defined.
  double max_residual = 0.0;
  bool well_defined = true;
  std::string method;  ///< of the spectrum: "dense" or "shift-invert-arnoldi"
};
SparsePsi partial_psi_total(const SparseClosedLoop& loop, const FragilityOptions& options = {},
                            const SparseSpectrumOptions& spectrum = {});

/// The eigenvalue sensitivities behind partial_psi_total: d lambda_k / dX = a_k b_k^T for the
/// eigenvalues of the spectrum only (completed by conjugation, each pair adjacent), from the
/// same inverse iterations, in the convention of closed_loop_eigen_sensitivity (y_k^H x_k = 1,
/// x_k of unit norm). Because A_cl(T) = diag(I, T)^-1 A_cl diag(I, T), the same eigenvalues are
/// found in every controller realization, so these feed PsiOfTransform, psi_lower_bound and
/// sensitivity_balancing_transform for a sparse loop. Conditioning is judged over the found
/// eigenvalues: eigenvector_condition is max_k ||y_k|| ||x_k|| / |y_k^H x_k|, eigenvector_error
/// the bound of closed_loop_eigen_sensitivity summed over the found eigenvalues; well_defined
/// also needs every eigenpair residual <= 1e-8.
struct PartialEigenSensitivities {
  EigenSensitivities sensitivities;
  double max_residual = 0.0;  ///< as SparsePsi::max_residual
  std::string method;         ///< of the spectrum: "dense" or "shift-invert-arnoldi"
};
PartialEigenSensitivities partial_eigen_sensitivities(const SparseClosedLoop& loop,
                                                      const SparseSpectrum& spectrum,
                                                      const FragilityOptions& options = {});
/// The same with the spectrum computed here (sparse_boundary_spectrum of A_cl).
PartialEigenSensitivities partial_eigen_sensitivities(const SparseClosedLoop& loop,
                                                      const FragilityOptions& options = {},
                                                      const SparseSpectrumOptions& spectrum = {});

/// For each lambda of `eigenvalues`, the relative residual ||A x - lambda x|| / (||A||_1 ||x||)
/// of the eigenvector x from two steps of inverse iteration at lambda (as partial_psi_total):
/// the largest over the list. About eps when every lambda is an eigenvalue of A; a lambda that is
/// not gives about its distance to the spectrum over ||A||_1 (scaled by eigenvector conditioning).
double max_eigenvalue_residual(const SparseMatrixD& A, const Eigen::VectorXcd& eigenvalues);

/// r_R(T) and r_C(T) of a sparse loop for every controller realization T: G sampled once on the
/// grid of real_stability_radius(SparseClosedLoop) through SparseLoopResponse, which the returned
/// object keeps (behind a mutex) for the refinement points. Equals real_stability_radius of the
/// transformed sparse loop. `spectrum_result`, when given, is used instead of computing the
/// spectrum again.
StabilityRadiiOfTransform sparse_radii_of_transform(
    const SparseClosedLoop& loop, const StabilityRadiusOptions& options = {},
    const SparseSpectrumOptions& spectrum = {}, const SparseSpectrum* spectrum_result = nullptr);

/// real_radius_upper_bound (synthesis/realization_bounds.hpp) of a sparse loop: G_cc(s0) from
/// SparseLoopResponse at w = 0 (s0 = 0; discrete: z0 = 1) and w = pi / h (z0 = -1); `clear` from
/// the spectrum (a partial one above its dense_limit).
RadiusUpperBound real_radius_upper_bound(const SparseClosedLoop& loop,
                                         const SparseSpectrum& spectrum);

/// det(I + L) and L = -K P at given frequencies (rad/s, finite, >= 0): the Nyquist sweep.
struct NyquistSweep {
  std::vector<double> frequencies;
  std::vector<std::complex<double>> det;  ///< det(I + L(w))
  std::vector<Eigen::MatrixXcd> loop;     ///< L(w), m x m
  double min_abs_det = 0.0;               ///< min |det(I + L)| over the sweep
  double min_abs_det_frequency = 0.0;     ///< rad/s
};
/// Sparse path: P from SparseLoopResponse::plant. InvalidArgument for a bad frequency.
NyquistSweep nyquist_sweep(const SparseClosedLoop& loop, const std::vector<double>& frequencies);
/// Dense path: loop_transfer (synthesis/nyquist.hpp), a dense LU of sI - A_p per frequency.
NyquistSweep nyquist_sweep(const StateSpace& plant, const StateSpace& controller,
                           const std::vector<double>& frequencies);

}  // namespace keel
