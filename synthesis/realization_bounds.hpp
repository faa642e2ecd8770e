// Bounds over all realizations of a controller (docs/references.md section 3b): a lower bound on
// min over T of Psi_total(T) and an upper bound on max over T of the real stability radius r_R(T),
// where T ranges over every nonsingular similarity of the controller (A_c -> T^-1 A_c T,
// B_c -> T^-1 B_c, C_c -> C_c T). Both come from quantities that do not depend on T, so a search
// result can be certified: "Psi within x% of what any realization can reach".
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>
#include "synthesis/eigen.hpp"

#include "synthesis/closed_loop.hpp"
#include "synthesis/fragility.hpp"

namespace keel {

/// Lower bound on Psi_total over every realization of the loop's controller. With y_k^H x_k = 1,
/// a_k = M1^T conj(y_k) = [B_p^T conj(y_kp); conj(y_kc)], b_k = M2 x_k = [C_p x_kp; x_kc]:
///   Psi_k(T) = (alpha_k^2 + ||T^T conj(y_kc)||^2) (beta_k^2 + ||T^-1 x_kc||^2)
///            >= (alpha_k beta_k + |y_kc^H x_kc|)^2          (Cauchy-Schwarz twice),
/// alpha_k = ||B_p^T conj(y_kp)||, beta_k = ||C_p x_kp||, since the product of the two controller
/// norms is >= |y_kc^H T T^-1 x_kc|. The bound is sum_k w_k (...)^2 with the option's eigenvalue
/// weights (which depend on the eigenvalues only, so they carry through).
/// Valid only for additive perturbations of every entry of X (ParameterWeighting::All) of the
/// eigenvalues themselves (SensitivityOf::Eigenvalue); for other options `valid` is false and
/// `reason` says why (the 0/+-1 mask and the multiplicative weights X_T depend on T; the
/// stability-distance sensitivity Re(u_k a_k b_k^T) is not rank one).
struct PsiLowerBound {
  bool valid = false;
  double value = 0.0;              ///< the bound (0 when not valid)
  std::string reason;              ///< why there is no bound (empty when valid)
  Eigen::VectorXd per_eigenvalue;  ///< (alpha_k beta_k + |y_kc^H x_kc|)^2, unweighted
  Eigen::VectorXd weights;         ///< w_k
};
PsiLowerBound psi_lower_bound(const ClosedLoop& loop, const FragilityOptions& options = {});
/// The same from sensitivities computed elsewhere (n_c the controller order, h the sample time,
/// 0 = continuous). With a subset of the eigenvalues (partial_eigen_sensitivities of a sparse
/// loop) it bounds the partial sum over that subset, which is also invariant under T.
PsiLowerBound psi_lower_bound(const EigenSensitivities& s, Eigen::Index controller_order,
                              double sample_time, const FragilityOptions& options = {});

/// Upper bound on r_R(T) (unstructured real perturbation of the whole X, 2-norm) over every
/// realization. At a real boundary point s0 (s0 = 0 for continuous loops; z0 = 1 and z0 = -1 for
/// discrete ones) G(s0) = M2 (s0 I - A_cl)^-1 M1 is real, and its controller block
/// G_cc(s0) = [(s0 I - A_cl)^-1]_cc changes under T only by similarity (T^-1 G_cc T). For a real
/// eigenvalue lambda of G_cc(s0) with eigenvector v, Delta_c = v v^T / (lambda ||v||^2) on the A_c
/// block alone has norm 1/|lambda| in every realization and makes det(I - Delta_c G_cc(s0)) = 0,
/// i.e. puts a closed-loop eigenvalue at s0. So r_R(T) <= 1 / max |lambda| over the real
/// eigenvalues of G_cc(s0) and the boundary points, for every T.
/// For a loop that is not stable every r_R(T) is 0 and so is the bound. `valid` is false when
/// the controller is static (nothing to transform), when no G_cc(s0) has a real eigenvalue, or
/// when s0 I - A_cl is singular to working precision.
struct RadiusUpperBound {
  bool valid = false;
  double value = std::numeric_limits<double>::infinity();  ///< the bound (+inf when not valid)
  std::string reason;           ///< why there is no bound (empty when valid)
  double boundary_point = 0.0;  ///< s0 (continuous, 0) or z0 (discrete, +1 or -1) attaining it
  double eigenvalue = 0.0;      ///< the real eigenvalue lambda of G_cc(s0) attaining it
  /// The (m + n_c) x (p + n_c) perturbation of X (nonzero only in the A_c block) with norm
  /// `value` that puts a closed-loop eigenvalue at the boundary point, in the loop's realization.
  Eigen::MatrixXd destabilizing_perturbation;
};
RadiusUpperBound real_radius_upper_bound(const ClosedLoop& loop);

/// G_cc(s0) = [(s0 I - A_cl)^-1]_cc at one real boundary point s0 (n_c x n_c, real), or nullopt
/// where s0 I - A_cl is singular.
struct ControllerBlockAt {
  double point = 0.0;
  std::optional<Eigen::MatrixXd> Gcc;
};
/// The bound from G_cc computed by the caller (e.g. with a sparse LU): `blocks` at every real
/// boundary point, m and p the plant inputs and outputs, n_c the controller order, `clear` false
/// when the loop is not stable and clear of the boundary (the bound is then 0).
RadiusUpperBound real_radius_upper_bound_from(const std::vector<ControllerBlockAt>& blocks,
                                              Eigen::Index m, Eigen::Index p,
                                              Eigen::Index controller_order, bool clear);

/// Certified gaps of a realization's figures against the bounds: Psi_found / bound - 1 (>= 0; 0 =
/// no realization can do better) and r_R_found / bound (<= 1; 1 = optimal). NaN when the bound
/// is not valid or the figure is not finite.
double psi_gap(double psi_found, const PsiLowerBound& bound);
double radius_ratio(double radius_found, const RadiusUpperBound& bound);

}  // namespace keel
