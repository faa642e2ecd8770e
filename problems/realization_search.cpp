#include "problems/realization_search.hpp"
#include "base/numbers.hpp"
#include "synthesis/random_matrix.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <tuple>

#include "base/error.hpp"
#include "synthesis/implicit_form.hpp"
#include "synthesis/lyapunov.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/stability_verdict.hpp"

namespace keel {

namespace {

using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXd;

std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3e", v);
  return buf;
}

// Psi_total of the delta-operator form of the controller k with step delta, in the loop.
double rs_delta_psi(const StateSpace& plant, const StateSpace& k, double delta,
                    const FragilityOptions& options) {
  const ImplicitForm form = delta_form(k, delta);
  return form_psi_total(form_closed_loop(plant, form), form, options);
}

double cond2(const MatrixXd& T) {
  const VectorXd s = Eigen::JacobiSVD<MatrixXd>(T).singularValues();
  return s(s.size() - 1) > 0.0 ? s(0) / s(s.size() - 1) : kInf;
}

}  // namespace

bool needs_discrete_loop(RealizationObjective o) {
  return o == RealizationObjective::L2 || o == RealizationObjective::Noise ||
         o == RealizationObjective::Weighted || o == RealizationObjective::DeltaPsi;
}

std::function<std::string(const Eigen::VectorXd&)> realization_validator(
    const RealizationSearch& search) {
  return [&search](const Eigen::VectorXd& x) {
    const RealizationValidation v = validate_realization(search, x);
    return v.passed ? std::string() : v.reasons.front();
  };
}

RealizationObjective parse_realization_objective(const std::string& name) {
  if (name == "psi") return RealizationObjective::Psi;
  if (name == "rs" || name == "rr") return RealizationObjective::RealRadius;
  if (name == "mix") return RealizationObjective::Mixed;
  if (name == "l2") return RealizationObjective::L2;
  if (name == "noise") return RealizationObjective::Noise;
  if (name == "weighted") return RealizationObjective::Weighted;
  if (name == "delta-psi") return RealizationObjective::DeltaPsi;
  throw InvalidArgument("objective: unknown '" + name +
                        "', expected psi, rs, mix, l2, noise, weighted or delta-psi");
}

std::string to_string(RealizationObjective objective) {
  switch (objective) {
    case RealizationObjective::Psi:
      return "psi";
    case RealizationObjective::RealRadius:
      return "rs";
    case RealizationObjective::Mixed:
      return "mix";
    case RealizationObjective::L2:
      return "l2";
    case RealizationObjective::Noise:
      return "noise";
    case RealizationObjective::Weighted:
      return "weighted";
    case RealizationObjective::DeltaPsi:
      return "delta-psi";
  }
  return "?";
}

VectorXd vec(const MatrixXd& T) {
  return Eigen::Map<const VectorXd>(T.data(), T.size());
}

MatrixXd unvec(const Eigen::Ref<const VectorXd>& x, Index n) {
  if (x.size() != n * n) {
    throw InvalidArgument("x has " + std::to_string(x.size()) + " entries, expected " +
                          std::to_string(n * n) + " (vec of an n_c x n_c T)");
  }
  return Eigen::Map<const MatrixXd>(x.data(), n, n);
}

void RealizationSearch::check_options() const {
  const RealizationSearchOptions& options = options_;
  if (nc_ == 0) {
    throw InvalidArgument("RealizationSearch: static controller (n_c = 0): no T to search");
  }
  if (options.fragility.parameter_weighting == ParameterWeighting::SkipTrivial) {
    throw InvalidArgument(
        "RealizationSearchOptions.fragility.parameter_weighting: SkipTrivial is not invariant "
        "under T (the 0/+-1 mask is the starting realization's), so the searched value would not "
        "be Psi_total of the result; use All");
  }
  if (!(options.mix_weight >= 0.0 && options.mix_weight <= 1.0)) {
    throw InvalidArgument("RealizationSearchOptions.mix_weight must be in [0, 1]");
  }
  if (options.max_condition != 0.0 && !(options.max_condition > 1.0)) {
    throw InvalidArgument("RealizationSearchOptions.max_condition must be > 1 (or 0 = off)");
  }
  if (!(options.variable_bound >= 0.0)) {
    throw InvalidArgument("RealizationSearchOptions.variable_bound must be >= 0 (0 = none)");
  }
  if (options.random_starts < 0 || options.random_starts > kMaxRandomStarts) {
    throw InvalidArgument("starts (--starts): " + std::to_string(options.random_starts) +
                          ", expected 0 to " + std::to_string(kMaxRandomStarts) + " random starts");
  }
  if (options.objective == RealizationObjective::Weighted) {
    const auto& w = options.weights;
    for (const auto& [v, name] : {std::pair{w.psi, "psi"}, {w.l2, "l2"}, {w.noise, "noise"}}) {
      if (!(v >= 0.0) || !std::isfinite(v)) {
        throw InvalidArgument(std::string("RealizationSearchOptions.weights.") + name +
                              " must be finite and >= 0");
      }
    }
    if (w.psi + w.l2 + w.noise == 0.0) {
      throw InvalidArgument("RealizationSearchOptions.weights: all three are 0");
    }
  }
}

RealizationSearch::RealizationSearch(const StateSpace& plant, const StateSpace& controller,
                                     const RealizationSearchOptions& options)
    : plant_(plant),
      controller_(controller),
      options_(options),
      nc_(controller.order()),
      loop_(form_closed_loop(plant, controller)) {
  check_options();
  // Stable, and provably so (keel's verdict, stability_verdict: rounding bounds, then the exact
  // test).
  stability_ = stability_verdict(*loop_);
  if (stability_.verdict != StabilityVerdict::Stable) {
    throw InvalidArgument(std::string("the closed loop is ") +
                          (stability_.verdict == StabilityVerdict::Unstable
                               ? "not stable: "
                               : "not proved stable: ") +
                          stability_.reason + " (a realization search needs a stable loop)");
  }

  psi_ = std::make_unique<PsiOfTransform>(*loop_, options.fragility);
  radii_ = std::make_unique<StabilityRadiiOfTransform>(*loop_, options.radius);
  if (needs_discrete_loop(options.objective)) {
    if (!(loop_->sample_time > 0.0)) {
      throw InvalidArgument("RealizationSearch: objective " + to_string(options.objective) +
                            " needs a discrete loop (the L2 sensitivity, the roundoff noise and "
                            "the delta-operator form are defined for discrete loops)");
    }
    const bool weighted = options.objective == RealizationObjective::Weighted;
    if (options.objective == RealizationObjective::L2 || (weighted && options.weights.l2 > 0.0)) {
      l2_ = std::make_unique<L2SensitivityOfTransform>(*loop_, options.l2);
    }
    if (options.objective == RealizationObjective::Noise ||
        (weighted && options.weights.noise > 0.0)) {
      noise_ = std::make_unique<RoundoffNoiseOfTransform>(*loop_, options.noise);
    }
    if (options.objective == RealizationObjective::DeltaPsi) {
      if (!(options.delta_step >= 0.0) || !std::isfinite(options.delta_step)) {
        throw InvalidArgument(
            "RealizationSearchOptions.delta_step must be >= 0 (0 = the power of two nearest h)");
      }
      delta_step_ = options.delta_step > 0.0 ? options.delta_step
                                             : std::exp2(std::round(std::log2(loop_->sample_time)));
    }
  }
  eigenvalues_ = psi_->eigenvalues();
  if (options.l2_scaling) {
    // Noise d added to the controller input: x_p' gets B_p D_c d, x_c' gets B_c d.
    const Index np = loop_->plant_order;
    MatrixXd Bw(np + nc_, controller.inputs());
    Bw.topRows(np) = plant.B() * controller.D();
    Bw.bottomRows(nc_) = controller.B();
    const MatrixXd Q = Bw * Bw.transpose();
    const MatrixXd Wcl = loop_->sample_time > 0.0 ? solve_discrete_lyapunov(loop_->A_cl(), Q)
                                                  : solve_lyapunov(loop_->A_cl(), Q);
    W_ = Wcl.bottomRightCorner(nc_, nc_);
  }
  build_starts([&] {
    SensitivityBalancingOptions sb = options.schur_qr;
    sb.fragility = options.fragility;
    return sensitivity_balancing_transform(*loop_, sb).T;
  });
}

RealizationSearch::RealizationSearch(const SparseStateSpace& plant, const StateSpace& controller,
                                     const RealizationSearchOptions& options,
                                     const SparseSpectrumOptions& spectrum)
    : RealizationSearch(plant, controller, options, spectrum, nullptr) {}

RealizationSearch::RealizationSearch(const SparseStateSpace& plant, const StateSpace& controller,
                                     const RealizationSearchOptions& options,
                                     std::shared_ptr<const SparseSpectrum> spectrum)
    : RealizationSearch(plant, controller, options, SparseSpectrumOptions{}, std::move(spectrum)) {}

RealizationSearch::RealizationSearch(const SparseStateSpace& plant, const StateSpace& controller,
                                     const RealizationSearchOptions& options,
                                     const SparseSpectrumOptions& spectrum,
                                     std::shared_ptr<const SparseSpectrum> given)
    : controller_(controller),
      options_(options),
      nc_(controller.order()),
      sparse_loop_(
          std::make_shared<const SparseClosedLoop>(form_sparse_closed_loop(plant, controller))),
      spectrum_options_(spectrum) {
  check_options();
  if (needs_discrete_loop(options.objective)) {
    throw InvalidArgument("RealizationSearchOptions.objective: " + to_string(options.objective) +
                          " is not available for a sparse plant (its Stein equations are those "
                          "of the whole closed loop)");
  }
  if (options.l2_scaling) {
    throw InvalidArgument(
        "RealizationSearchOptions.l2_scaling: not available for a sparse plant (the Gramian is a "
        "Lyapunov solve of the whole closed loop)");
  }
  if (options.fragility.eigenvalue_weighting == EigenvalueWeighting::User) {
    throw InvalidArgument(
        "RealizationSearchOptions.fragility.eigenvalue_weighting: user weights are not available "
        "for a sparse plant (the set of eigenvalues is not known in advance)");
  }
  const SparseClosedLoop& loop = *sparse_loop_;
  spectrum_ = given ? std::move(given)
                    : std::make_shared<const SparseSpectrum>(
                          sparse_boundary_spectrum(loop.A_cl, loop.sample_time, spectrum));
  if (spectrum_->verdict == StabilityVerdict::Unstable) {
    throw InvalidArgument("RealizationSearch: the closed loop is not stable (" +
                          spectrum_->verdict_reason + ")");
  }
  if (!spectrum_->clear) {
    throw InvalidArgument(
        "RealizationSearch: the closed loop is not stable and clear of the boundary (largest "
        "distance to the boundary among the " +
        std::to_string(spectrum_->eigenvalues.size()) +
        " eigenvalues found: " + sci(spectrum_->boundary_distance) + ")");
  }
  if (spectrum_->verdict == StabilityVerdict::NotEstablished &&
      (spectrum_->method == "dense" || loop.A_cl.rows() <= spectrum.certificate_limit)) {
    // Within rounding of the boundary by the dense test: refused as by the dense constructor.
    // Above the certificate limit the search runs, and the loop's stability is reported as not
    // established.
    throw InvalidArgument("RealizationSearch: the closed loop is not stable (" +
                          spectrum_->verdict_reason + ")");
  }
  stability_.verdict = spectrum_->verdict;
  stability_.reason = spectrum_->verdict_reason;
  sensitivities_ = std::make_shared<const PartialEigenSensitivities>(
      partial_eigen_sensitivities(loop, *spectrum_, options.fragility));
  const EigenSensitivities& es = sensitivities_->sensitivities;
  psi_ = std::make_unique<PsiOfTransform>(es, loop.X, nc_, loop.sample_time, options.fragility);
  eigenvalues_ = psi_->eigenvalues();
  radii_ = std::make_unique<StabilityRadiiOfTransform>(
      sparse_radii_of_transform(loop, options.radius, spectrum, spectrum_.get()));
  build_starts([&] {
    SensitivityBalancingOptions sb = options.schur_qr;
    sb.fragility = options.fragility;
    return sensitivity_balancing_transform(es, nc_, loop.sample_time, sb).T;
  });
}

void RealizationSearch::build_starts(const std::function<MatrixXd()>& schur_qr) {
  const RealizationSearchOptions& options = options_;
  const StateSpace& controller = controller_;
  // Starting points, as transforms first; T_ref is the Schur/QR one.
  std::vector<std::pair<std::string, MatrixXd>> starts;
  auto add = [&](const std::string& name, auto&& make) {
    try {
      const MatrixXd T = make();
      if (!T.allFinite() || !(cond2(T) < 1e12)) {
        skipped_.push_back(name + ": transform is singular or not finite");
        return false;
      }
      starts.emplace_back(name, T);
      return true;
    } catch (const std::exception& e) {
      skipped_.push_back(name + ": " + e.what());
      return false;
    }
  };
  add("identity", [&] { return MatrixXd::Identity(nc_, nc_); });
  add("modal", [&] { return normalized_modal_form(controller).T; });
  add("balanced", [&] { return balanced_realization(controller).T; });
  T_ref_ = MatrixXd::Identity(nc_, nc_);
  if (add("schur-qr", schur_qr)) T_ref_ = starts.back().second;
  T_ref_inv_ = T_ref_.inverse();
  std::mt19937 rng(options.random_seed);
  std::uniform_real_distribution<double> ud(0.5, 2.0);
  for (int i = 0; i < options.random_starts; ++i) {
    MatrixXd R = MatrixXd::Identity(nc_, nc_) +
                 0.3 / std::sqrt(static_cast<double>(nc_)) * standard_normal_matrix(rng, nc_, nc_);
    for (Index j = 0; j < nc_; ++j) R.col(j) *= ud(rng);
    add("random-" + std::to_string(i), [&] { return MatrixXd(T_ref_ * R); });
  }
  for (const auto& [name, T] : starts) starts_.push_back({name, variables(T)});
}

const StateSpace& RealizationSearch::plant() const {
  if (!plant_) {
    throw InvalidArgument("RealizationSearch::plant: the plant is sparse (use sparse_loop())");
  }
  return *plant_;
}

const ClosedLoop& RealizationSearch::loop() const {
  if (!loop_) {
    throw InvalidArgument("RealizationSearch::loop: the plant is sparse (use sparse_loop())");
  }
  return *loop_;
}

const SparseClosedLoop& RealizationSearch::sparse_loop() const {
  if (!sparse_loop_) {
    throw InvalidArgument("RealizationSearch::sparse_loop: the plant is dense (use loop())");
  }
  return *sparse_loop_;
}

Index RealizationSearch::plant_order() const {
  return sparse_loop_ ? sparse_loop_->plant_order : loop_->plant_order;
}

RealizationMeasures RealizationSearch::measures(const StateSpace& K, bool with_radius) const {
  auto out = [](double psi, const RealStabilityRadius& r) {
    RealizationMeasures m;
    m.psi = psi;
    m.real_radius = r.radius;
    m.real_radius_certified = r.certified;
    m.real_radius_note = r.not_certified_reason;
    return m;
  };
  RealStabilityRadius none;
  none.radius = std::numeric_limits<double>::quiet_NaN();
  none.not_certified_reason = "not computed";
  if (sparse_loop_) {
    // The same eigenvalues (they do not depend on the realization; a new Arnoldi run could
    // converge to a slightly different set at a secondary shift, and the partial sum would be
    // over other terms), with K's own loop for the eigenvectors and the response.
    const SparseClosedLoop cl = form_sparse_closed_loop(sparse_loop_->plant, K);
    const PartialEigenSensitivities ps =
        partial_eigen_sensitivities(cl, *spectrum_, options_.fragility);
    const double psi =
        ps.sensitivities.well_defined
            ? psi_terms(ps.sensitivities, cl.X, cl.sample_time, options_.fragility).sum()
            : kInf;
    if (!with_radius) return out(psi, none);
    const StabilityRadiiOfTransform radii =
        sparse_radii_of_transform(cl, options_.radius, spectrum_options_, spectrum_.get());
    const MatrixXd I = MatrixXd::Identity(cl.controller_order, cl.controller_order);
    return out(psi, radii.real(I));
  }
  const ClosedLoop cl = form_closed_loop(*plant_, K);
  RealizationMeasures m = out(psi_total(cl, options_.fragility),
                              with_radius ? real_stability_radius(cl, options_.radius) : none);
  // A measure that cannot be computed for this realization is NaN with the reason (the loop as
  // a whole is fine: the search's own objective says so where it is evaluated).
  auto guarded = [&m](const auto& measure) {
    try {
      return measure();
    } catch (const std::exception& e) {
      if (m.fwl_note.empty()) m.fwl_note = e.what();
      return std::numeric_limits<double>::quiet_NaN();
    }
  };
  if (l2_) m.l2 = guarded([&] { return keel::l2_sensitivity(cl, options_.l2); });
  if (noise_) m.noise = guarded([&] { return roundoff_noise(cl, options_.noise).gain; });
  if (uses_delta_form()) {
    m.delta_psi =
        guarded([&] { return rs_delta_psi(*plant_, K, delta_step_, options_.fragility); });
  }
  return m;
}

PsiLowerBound RealizationSearch::psi_bound() const {
  if (sparse_loop_) {
    return psi_lower_bound(sensitivities_->sensitivities, nc_, sample_time(), options_.fragility);
  }
  return psi_lower_bound(*loop_, options_.fragility);
}

RadiusUpperBound RealizationSearch::radius_bound() const {
  if (sparse_loop_) return real_radius_upper_bound(*sparse_loop_, *spectrum_);
  return real_radius_upper_bound(*loop_);
}

MatrixXd RealizationSearch::transform(const Eigen::Ref<const VectorXd>& x) const {
  return T_ref_ * unvec(x, nc_);
}

VectorXd RealizationSearch::variables(const MatrixXd& T) const {
  return vec(T_ref_inv_ * T);
}

VectorXd RealizationSearch::lower_bounds() const {
  if (!(options_.variable_bound > 0.0)) return Problem::lower_bounds();
  return vec(MatrixXd::Identity(nc_, nc_)).array() - options_.variable_bound;
}

VectorXd RealizationSearch::upper_bounds() const {
  if (!(options_.variable_bound > 0.0)) return Problem::upper_bounds();
  return vec(MatrixXd::Identity(nc_, nc_)).array() + options_.variable_bound;
}

std::string RealizationSearch::name() const {
  return "realization-search(" + to_string(options_.objective) + ")";
}

double RealizationSearch::psi(const MatrixXd& T) const {
  return psi_->value(T);
}

RealStabilityRadius RealizationSearch::real_radius_detail(const MatrixXd& T) const {
  return radii_->real(T);
}

double RealizationSearch::real_radius(const MatrixXd& T) const {
  return radii_->real(T).radius;
}

StateSpace RealizationSearch::realization(const MatrixXd& T) const {
  return similarity_transform(controller_, T);
}

double RealizationSearch::objective(const Eigen::Ref<const VectorXd>& x) const {
  const MatrixXd T = transform(x);
  switch (options_.objective) {
    case RealizationObjective::Psi:
      return std::log(psi_->value(T));
    // The optimizer sees the frequency scan (real(T, false)); the values reported for a result
    // (real_radius, real_radius_detail, validate_realization) are certified.
    case RealizationObjective::RealRadius:
      return -std::log(radii_->real(T, false).radius);
    case RealizationObjective::Mixed:
      return options_.mix_weight * std::log(psi_->value(T)) -
             (1.0 - options_.mix_weight) * std::log(radii_->real(T, false).radius);
    case RealizationObjective::L2:
      return std::log(l2_->value(T));
    case RealizationObjective::Noise:
      return std::log(noise_->value(T));
    case RealizationObjective::Weighted: {
      const auto& w = options_.weights;
      double f = 0.0;
      if (w.psi > 0.0) f += w.psi * std::log(psi_->value(T));
      if (w.l2 > 0.0) f += w.l2 * std::log(l2_->value(T));
      if (w.noise > 0.0) f += w.noise * std::log(noise_->value(T));
      return f;
    }
    case RealizationObjective::DeltaPsi:
      return std::log(delta_psi(T));
  }
  return kInf;
}

VectorXd RealizationSearch::gradient(const Eigen::Ref<const VectorXd>& x) const {
  const MatrixXd T = transform(x);
  MatrixXd G, Gi;
  // d log f = df / f; dT = T_ref dU.
  auto add = [&](double weight, auto& measure) {
    const double v = measure.value_and_gradient(T, Gi);
    G = G.size() == 0 ? MatrixXd(weight / v * Gi) : MatrixXd(G + weight / v * Gi);
  };
  switch (options_.objective) {
    case RealizationObjective::Psi:
      add(1.0, *psi_);
      break;
    case RealizationObjective::L2:
      add(1.0, *l2_);
      break;
    case RealizationObjective::Noise:
      add(1.0, *noise_);
      break;
    case RealizationObjective::Weighted:
      if (options_.weights.psi > 0.0) add(options_.weights.psi, *psi_);
      if (options_.weights.l2 > 0.0) add(options_.weights.l2, *l2_);
      if (options_.weights.noise > 0.0) add(options_.weights.noise, *noise_);
      break;
    case RealizationObjective::RealRadius:
    case RealizationObjective::Mixed:
    case RealizationObjective::DeltaPsi:
      return Problem::gradient(x);
  }
  return vec(T_ref_.transpose() * G);
}

double RealizationSearch::l2_sensitivity(const MatrixXd& T) const {
  if (!l2_) {
    throw InvalidArgument("RealizationSearch::l2_sensitivity: the " +
                          to_string(options_.objective) + " search does not use M_L2");
  }
  return l2_->value(T);
}

double RealizationSearch::delta_psi(const MatrixXd& T) const {
  if (!uses_delta_form()) {
    throw InvalidArgument("RealizationSearch::delta_psi: the " + to_string(options_.objective) +
                          " search does not use the delta form");
  }
  return rs_delta_psi(*plant_, realization(T), delta_step_, options_.fragility);
}

double RealizationSearch::noise_gain(const MatrixXd& T) const {
  if (!noise_) {
    throw InvalidArgument("RealizationSearch::noise_gain: the " + to_string(options_.objective) +
                          " search does not use the roundoff noise gain");
  }
  return noise_->value(T);
}

Index RealizationSearch::constraint_count() const {
  return (options_.l2_scaling ? nc_ : 0) + (options_.max_condition > 0.0 ? 1 : 0);
}

VectorXd RealizationSearch::constraint_lower_bounds() const {
  VectorXd lo(constraint_count());
  if (options_.l2_scaling) lo.head(nc_).setOnes();
  if (options_.max_condition > 0.0) lo(lo.size() - 1) = -kInf;
  return lo;
}

VectorXd RealizationSearch::constraint_upper_bounds() const {
  VectorXd hi(constraint_count());
  if (options_.l2_scaling) hi.head(nc_).setOnes();
  if (options_.max_condition > 0.0) hi(hi.size() - 1) = std::log(options_.max_condition);
  return hi;
}

VectorXd RealizationSearch::constraints(const Eigen::Ref<const VectorXd>& x) const {
  const MatrixXd T = transform(x);
  VectorXd c(constraint_count());
  if (c.size() == 0) return c;
  const MatrixXd S = T.inverse();
  if (options_.l2_scaling) c.head(nc_) = (S * W_ * S.transpose()).diagonal();
  if (options_.max_condition > 0.0) c(c.size() - 1) = std::log(T.norm()) + std::log(S.norm());
  return c;
}

MatrixXd RealizationSearch::constraint_jacobian(const Eigen::Ref<const VectorXd>& x) const {
  const MatrixXd T = transform(x);
  MatrixXd J = MatrixXd::Zero(constraint_count(), dimension());
  if (J.rows() == 0) return J;
  const MatrixXd S = T.inverse();
  if (options_.l2_scaling) {
    // c_i = (S W S^T)_ii, dS = -S dT S: d c_i / d T_kl = -2 S_ik (S W S^T)_li.
    const MatrixXd Y = S * W_ * S.transpose();
    for (Index i = 0; i < nc_; ++i)
      for (Index l = 0; l < nc_; ++l)
        for (Index k = 0; k < nc_; ++k) J(i, k + l * nc_) = -2.0 * S(i, k) * Y(l, i);
  }
  if (options_.max_condition > 0.0) {
    // d log||T||_F = <T, dT>/||T||^2; d log||S||_F = -<S^T S S^T, dT>/||S||^2.
    const MatrixXd g = T / T.squaredNorm() - S.transpose() * S * S.transpose() / S.squaredNorm();
    J.row(J.rows() - 1) = vec(g).transpose();
  }
  // Chain rule to U (T = T_ref U): each row, as an n_c x n_c matrix G, becomes T_ref^T G.
  for (Index r = 0; r < J.rows(); ++r) {
    const MatrixXd G = unvec(J.row(r).transpose(), nc_);
    J.row(r) = vec(T_ref_.transpose() * G).transpose();
  }
  return J;
}

ProblemCapabilities RealizationSearch::capabilities() const {
  ProblemCapabilities c;
  const bool smooth =
      options_.objective == RealizationObjective::Psi || needs_discrete_loop(options_.objective);
  c.gradient = smooth && !uses_delta_form();
  c.constraint_jacobian = true;
  c.smooth = smooth;
  return c;
}

RealRadiusEpigraph::RealRadiusEpigraph(const RealizationSearch& search,
                                       std::vector<double> frequencies)
    : search_(search),
      nc_(search.controller_order()),
      n_(search.dimension()),
      w_(std::move(frequencies)) {
  if (w_.empty()) throw InvalidArgument("RealRadiusEpigraph: no frequencies");
  for (double w : w_) {
    if (!(w >= 0.0) || !std::isfinite(w)) {
      throw InvalidArgument("RealRadiusEpigraph: frequency " + std::to_string(w) +
                            " rad/s, expected a finite w >= 0");
    }
    G_.push_back(search.frequency_response(w));
  }
}

namespace {

MatrixXcd transformed(const MatrixXcd& G, const MatrixXd& T, const MatrixXd& S) {
  MatrixXcd g = G;
  transform_frequency_response(g, T, S);
  return g;
}

}  // namespace

double RealRadiusEpigraph::max_log_mu(const Eigen::Ref<const VectorXd>& x) const {
  const MatrixXd T = search_.transform(x), S = T.inverse();
  double best = -kInf;
  for (const MatrixXcd& G : G_) best = std::max(best, std::log(real_mu(transformed(G, T, S)).mu));
  return best;
}

std::vector<StartingPoint> RealRadiusEpigraph::starting_points() const {
  std::vector<StartingPoint> out;
  for (const StartingPoint& s : search_.starting_points()) {
    VectorXd z(n_ + 1);
    z.head(n_) = s.x;
    z[n_] = max_log_mu(s.x);
    out.push_back({s.name, z});
  }
  return out;
}

VectorXd RealRadiusEpigraph::gradient(const Eigen::Ref<const VectorXd>&) const {
  VectorXd g = VectorXd::Zero(n_ + 1);
  g[n_] = 1.0;
  return g;
}

Index RealRadiusEpigraph::constraint_count() const {
  return static_cast<Index>(w_.size()) + search_.constraint_count();
}

VectorXd RealRadiusEpigraph::constraint_lower_bounds() const {
  VectorXd lo(constraint_count());
  lo.head(w_.size()).setConstant(-kInf);
  lo.tail(search_.constraint_count()) = search_.constraint_lower_bounds();
  return lo;
}

VectorXd RealRadiusEpigraph::constraint_upper_bounds() const {
  VectorXd hi(constraint_count());
  hi.head(w_.size()).setZero();
  hi.tail(search_.constraint_count()) = search_.constraint_upper_bounds();
  return hi;
}

VectorXd RealRadiusEpigraph::constraints(const Eigen::Ref<const VectorXd>& z) const {
  const MatrixXd T = search_.transform(z.head(n_)), S = T.inverse();
  VectorXd c(constraint_count());
  for (std::size_t j = 0; j < w_.size(); ++j) {
    c[j] = std::log(real_mu(transformed(G_[j], T, S)).mu) - z[n_];
  }
  c.tail(search_.constraint_count()) = search_.constraints(z.head(n_));
  return c;
}

std::vector<std::pair<Index, Index>> RealRadiusEpigraph::constraint_jacobian_structure() const {
  std::vector<std::pair<Index, Index>> pattern;
  const Index rows = static_cast<Index>(w_.size());
  for (Index r = 0; r < rows; ++r)
    for (Index c = 0; c <= n_; ++c) pattern.emplace_back(r, c);
  for (Index r = rows; r < constraint_count(); ++r)
    for (Index c = 0; c < n_; ++c) pattern.emplace_back(r, c);
  return pattern;
}

MatrixXd RealRadiusEpigraph::constraint_jacobian(const Eigen::Ref<const VectorXd>& z) const {
  const MatrixXd T = search_.transform(z.head(n_)), S = T.inverse();
  const MatrixXd& Tref = search_.reference_transform();
  MatrixXd J = MatrixXd::Zero(constraint_count(), n_ + 1);
  for (std::size_t j = 0; j < w_.size(); ++j) {
    // dG_T = [0; -S dT (G_T)_bottom] + [0, (diag(I, S) G)_right dT], d mu = Re tr(Z^H dG_T):
    // grad_T mu = Re((Z_r^H H_r)^T) - Re((G_b Z_b^H S)^T).
    MatrixXcd H = G_[j];
    H.bottomRows(nc_) = S * H.bottomRows(nc_);
    const MatrixXcd GT = transformed(G_[j], T, S);
    const RealMuGradient d = real_mu_gradient(GT);
    const MatrixXcd Zr = d.Z.rightCols(nc_), Zb = d.Z.bottomRows(nc_);
    const MatrixXd grad_T = (Zr.adjoint() * H.rightCols(nc_)).real().transpose() -
                            (GT.bottomRows(nc_) * Zb.adjoint() * S).real().transpose();
    J.row(j).head(n_) = vec(Tref.transpose() * grad_T).transpose() / d.mu;
    J(j, n_) = -1.0;
  }
  if (search_.constraint_count() > 0) {
    J.bottomLeftCorner(search_.constraint_count(), n_) = search_.constraint_jacobian(z.head(n_));
  }
  return J;
}

RealizationValidation validate_realization(const RealizationSearch& search,
                                           const Eigen::Ref<const VectorXd>& x,
                                           double max_condition) {
  const Index nc = search.controller_order();
  if (x.size() != nc * nc || !x.allFinite()) {
    RealizationValidation v;
    v.reasons.push_back("x is not a finite vec of an n_c x n_c matrix");
    return v;
  }
  const MatrixXd T = search.transform(x);
  if (!(cond2(T) <= max_condition)) {  // too close to singular to build the realization
    RealizationValidation v;
    v.condition = cond2(T);
    v.reasons.push_back("cond(T) = " + sci(v.condition) + " exceeds " + sci(max_condition));
    return v;
  }
  return validate_realization(search, x, search.realization(T), max_condition);
}

RealizationValidation validate_realization(const RealizationSearch& search,
                                           const Eigen::Ref<const VectorXd>& x,
                                           const StateSpace& KT, double max_condition) {
  RealizationValidation v;
  const Index nc = search.controller_order();
  if (x.size() != nc * nc || !x.allFinite()) {
    v.reasons.push_back("x is not a finite vec of an n_c x n_c matrix");
    return v;
  }
  const MatrixXd T = search.transform(x);
  v.condition = cond2(T);
  if (!(v.condition <= max_condition)) {
    v.reasons.push_back("cond(T) = " + sci(v.condition) + " exceeds " + sci(max_condition));
  }
  const StateSpace& K = search.controller();
  if (KT.order() != nc || KT.inputs() != K.inputs() || KT.outputs() != K.outputs() ||
      KT.sample_time() != K.sample_time()) {
    v.reasons.push_back("realization has the wrong dimensions or sample time");
    return v;
  }
  if (search.sparse()) {
    // Each eigenvalue found at T = I is an eigenvalue of the new loop: the relative residual of
    // its inverse-iteration eigenvector there (a backward error).
    const SparseClosedLoop cl = form_sparse_closed_loop(search.sparse_loop().plant, KT);
    v.eigenvalue_error = max_eigenvalue_residual(cl.A_cl, search.closed_loop_eigenvalues());
  } else {
    // Closed-loop eigenvalues: greedy nearest matching.
    const Eigen::VectorXcd e0 =
        Eigen::EigenSolver<MatrixXd>(search.loop().A_cl(), false).eigenvalues();
    const Eigen::VectorXcd e1 =
        Eigen::EigenSolver<MatrixXd>(form_closed_loop(search.plant(), KT).A_cl(), false)
            .eigenvalues();
    std::vector<bool> used(e1.size(), false);
    for (Index i = 0; i < e0.size(); ++i) {
      Index best = -1;
      double d = kInf;
      for (Index j = 0; j < e1.size(); ++j) {
        if (!used[j] && std::abs(e1[j] - e0[i]) < d) d = std::abs(e1[j] - e0[i]), best = j;
      }
      if (best >= 0) used[best] = true;
      v.eigenvalue_error = std::max(v.eigenvalue_error, d / std::max(1.0, std::abs(e0[i])));
    }
  }
  if (!(v.eigenvalue_error <= 1e-8)) {
    v.reasons.push_back("closed-loop eigenvalues moved by " + sci(v.eigenvalue_error));
  }
  // Controller frequency response on 200 frequencies away from its poles.
  const double h = K.sample_time();
  double lo = kInf, hi = 0.0;
  // The plant's poles (dense) or the closed-loop eigenvalues found (sparse) give the range.
  const Eigen::VectorXcd others =
      search.sparse() ? search.closed_loop_eigenvalues() : search.plant().poles();
  for (const Eigen::VectorXcd& poles : {K.poles(), others}) {
    for (Index k = 0; k < poles.size(); ++k) {
      const double r = h > 0 ? std::abs(std::log(poles[k])) / h : std::abs(poles[k]);
      if (std::isfinite(r)) hi = std::max(hi, r);
    }
  }
  for (const Eigen::VectorXcd& poles : {K.poles(), others}) {
    for (Index k = 0; k < poles.size(); ++k) {
      const double r = h > 0 ? std::abs(std::log(poles[k])) / h : std::abs(poles[k]);
      if (r > 1e-8 * hi && std::isfinite(r)) lo = std::min(lo, r);  // skip integrators
    }
  }
  if (!std::isfinite(lo)) lo = hi = 1.0;
  double max_ref = 0.0, max_err = 0.0;
  const int n = 200;
  for (int i = 0; i < n; ++i) {
    const double w = h > 0 ? std::acos(-1.0) / h * (i + 0.5) / n
                           : 1e-3 * lo * std::pow(1e5 * hi / lo, static_cast<double>(i) / (n - 1));
    const Eigen::MatrixXcd k0 = K.frequency_response(w), k1 = KT.frequency_response(w);
    max_ref = std::max(max_ref, k0.norm());
    max_err = std::max(max_err, (k1 - k0).norm());
  }
  v.frequency_response_error = max_ref > 0.0 ? max_err / max_ref : max_err;
  if (!(v.frequency_response_error <= 1e-9)) {
    v.reasons.push_back("controller frequency response changed by " +
                        sci(v.frequency_response_error) + " (relative)");
  }
  // Recompute the measures from the realization itself (no T, no solver) and compare with the
  // objective the search reports at x.
  try {
    const RealizationSearchOptions& o = search.options();
    // r_R is needed to check an r_R objective, and is reported only for a loop known to be stable.
    const RealizationMeasures m =
        search.measures(KT, o.objective != RealizationObjective::Psi ||
                                search.stability().verdict != StabilityVerdict::NotEstablished);
    v.psi = m.psi;
    v.real_radius = m.real_radius;
    v.real_radius_certified = m.real_radius_certified;
    v.real_radius_note = m.real_radius_note;
    v.l2 = m.l2;
    v.noise = m.noise;
    v.delta_psi = m.delta_psi;
    double f = 0.0;
    switch (o.objective) {
      case RealizationObjective::Psi:
        f = std::log(v.psi);
        break;
      case RealizationObjective::RealRadius:
        f = -std::log(v.real_radius);
        break;
      case RealizationObjective::Mixed:
        f = o.mix_weight * std::log(v.psi) - (1.0 - o.mix_weight) * std::log(v.real_radius);
        break;
      case RealizationObjective::L2:
        f = std::log(m.l2);
        break;
      case RealizationObjective::Noise:
        f = std::log(m.noise);
        break;
      case RealizationObjective::DeltaPsi:
        f = std::log(m.delta_psi);
        break;
      case RealizationObjective::Weighted:
        f = (o.weights.psi > 0.0 ? o.weights.psi * std::log(v.psi) : 0.0) +
            (o.weights.l2 > 0.0 ? o.weights.l2 * std::log(m.l2) : 0.0) +
            (o.weights.noise > 0.0 ? o.weights.noise * std::log(m.noise) : 0.0);
        break;
    }
    v.objective = f;
    const double reported = search.objective(x);
    if (!std::isfinite(f)) {
      v.reasons.push_back("objective is not finite");
    } else if (!(std::abs(reported - f) <= 1e-6 * std::max(1.0, std::abs(f)))) {
      v.reasons.push_back("objective at T (" + std::to_string(reported) +
                          ") differs from the realization's (" + std::to_string(f) + ")");
    }
  } catch (const std::exception& e) {
    v.reasons.push_back(std::string("objective: ") + e.what());
  }
  v.passed = v.reasons.empty();
  return v;
}

}  // namespace keel
