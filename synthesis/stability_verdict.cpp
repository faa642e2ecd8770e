// The verdict ladder: floating point with rounding bounds, then the exact rational test, then
// "not established" (synthesis/stability_verdict.hpp).
#include "synthesis/stability_verdict.hpp"

#include <cmath>
#include <cstdio>
#include <functional>
#include <string>

#include "base/error.hpp"
#include "synthesis/exact_stability.hpp"

namespace keel {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;

std::string verdict_eigenvalue_text(std::complex<double> l) {
  char buf[80];
  std::snprintf(buf, sizeof buf, "%.6g%+.6gj", l.real(), l.imag());
  return buf;
}

std::string verdict_sci(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// The floating-point rung. decided = false: the reason says why it could not decide.
struct FloatingRung {
  bool decided = false;
  StabilityAssessment result;
};

FloatingRung floating_rung(const MatrixXd& A, double h, double factor) {
  FloatingRung out;
  StabilityAssessment& r = out.result;
  EigenvalueRoundingBounds eb;
  try {
    eb = eigenvalue_rounding_bounds(A);
  } catch (const NumericalError&) {
    r.reason = "the eigensolver failed";
    return out;
  }
  const Eigen::VectorXcd& ev = eb.eigenvalues;
  if (!ev.allFinite()) {
    r.reason = "the eigensolver returned non-finite eigenvalues";
    return out;
  }
  const char* side = h > 0.0 ? " inside the unit circle" : " in the open left half-plane";
  // An eigenvalue clearly unstable decides; else the one nearest the boundary relative to its
  // bound is the critical one.
  Index critical = 0;
  double worst = std::numeric_limits<double>::infinity();
  for (Index k = 0; k < ev.size(); ++k) {
    const double d = boundary_distance(ev[k], h), b = eb.bounds[k];
    if (d < -factor * b) {
      out.decided = true;
      r.verdict = StabilityVerdict::Unstable;
      r.critical_eigenvalue = ev[k];
      r.reason = "eigenvalue " + verdict_eigenvalue_text(ev[k]) + " is not" + side + " (by " +
                 verdict_sci(-d) + ", beyond " + verdict_sci(factor) +
                 " times its rounding bound " + verdict_sci(b) + ")";
      return out;
    }
    const double ratio = b > 0.0 ? d / b : (d > 0.0 ? std::numeric_limits<double>::max() : d);
    if (ratio < worst) {
      worst = ratio;
      critical = k;
    }
  }
  r.critical_eigenvalue = ev[critical];
  const double d = boundary_distance(ev[critical], h), b = eb.bounds[critical];
  if (d > factor * b) {
    out.decided = true;
    r.verdict = StabilityVerdict::Stable;
    r.reason = "every eigenvalue is farther from the stability boundary than " +
               verdict_sci(factor) + " times its rounding bound (dense eigenvalues; nearest " +
               verdict_eigenvalue_text(ev[critical]) + ")";
    return out;
  }
  r.reason = "eigenvalue " + verdict_eigenvalue_text(ev[critical]) + " is " + verdict_sci(d) +
             " from the stability boundary, within " + verdict_sci(factor) +
             " times its rounding bound " + verdict_sci(b);
  return out;
}

StabilityAssessment ladder(const MatrixXd& A, double h, const StabilityVerdictOptions& o,
                           const std::function<bool()>& exact_test) {
  if (!(o.clearance_factor >= 1.0))
    throw InvalidArgument("stability verdict: clearance_factor must be >= 1");
  StabilityAssessment out;
  if (A.rows() == 0) {
    out.verdict = StabilityVerdict::Stable;
    out.exact = true;
    out.reason = "no states";
    return out;
  }
  FloatingRung fp = floating_rung(A, h, o.clearance_factor);
  if (fp.decided) return fp.result;
  out = fp.result;
  if (A.rows() > o.exact_limit) {
    out.verdict = StabilityVerdict::NotEstablished;
    out.reason += "; the exact test is not run above " + std::to_string(o.exact_limit) +
                  " states (this loop has " + std::to_string(A.rows()) + ")";
    return out;
  }
  bool stable = false;
  try {
    stable = exact_test();
  } catch (const NumericalError& e) {
    out.verdict = StabilityVerdict::NotEstablished;
    out.reason += "; the exact test failed: " + std::string(e.what());
    return out;
  }
  out.exact = true;
  out.verdict = stable ? StabilityVerdict::Stable : StabilityVerdict::Unstable;
  out.reason = std::string("exact ") + (h > 0.0 ? "Schur-Cohn/Jury" : "Routh-Hurwitz") +
               " test of the characteristic polynomial (degree " + std::to_string(A.rows()) +
               "): " + (stable ? "stable" : "not stable") +
               " (floating point alone could not decide: " + fp.result.reason + ")";
  return out;
}

}  // namespace

StabilityAssessment stability_verdict(const MatrixXd& A, double h,
                                      const StabilityVerdictOptions& options) {
  if (A.rows() != A.cols()) throw InvalidArgument("stability verdict: the matrix is not square");
  if (!std::isfinite(h) || h < 0.0)
    throw InvalidArgument("stability verdict: sample_time must be finite and >= 0");
  if (!A.allFinite()) {
    StabilityAssessment out;
    out.reason = "the matrix has a non-finite entry";
    return out;
  }
  return ladder(A, h, options, [&] { return exactly_stable(A, h); });
}

StabilityAssessment stability_verdict(const ClosedLoop& loop,
                                      const StabilityVerdictOptions& options) {
  const MatrixXd A = loop.A_cl();
  if (!std::isfinite(loop.sample_time) || loop.sample_time < 0.0)
    throw InvalidArgument("stability verdict: sample_time must be finite and >= 0");
  if (!A.allFinite() || !loop.X.allFinite()) {
    StabilityAssessment out;
    out.reason = "the closed loop has a non-finite entry";
    return out;
  }
  return ladder(A, loop.sample_time, options, [&] { return exactly_stable(loop); });
}

}  // namespace keel
