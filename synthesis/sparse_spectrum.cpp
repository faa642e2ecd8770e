// sparse_boundary_spectrum (synthesis/sparse_loop.hpp): Arnoldi by Spectra on operators applied
// through KLU factorizations (synthesis/sparse_lu.hpp).
//
// GCC 12 reports -Wuse-after-free inside Spectra's UpperHessenbergEigen (an Eigen temporary
// resized in a loop, Spectra/LinAlg/UpperHessenbergEigen.h:194) although no freed pointer is
// used: a known false positive of that warning with inlined Eigen code. It is silenced for this
// file only, which holds no other code.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuse-after-free"
#endif

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <Spectra/GenEigsComplexShiftSolver.h>

#include "base/error.hpp"
#include "synthesis/schur.hpp"
#include "synthesis/sparse_loop.hpp"
#include "synthesis/sparse_lu.hpp"

namespace keel {

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXd;
using SparseMatrixC = Eigen::SparseMatrix<cd, Eigen::ColMajor, int>;

namespace {

// Eigenvector condition number assumed by the clearance test (see SparseSpectrum::clear).
constexpr double kClearanceCondition = 1e4;

// y = Re{(A - sigma I)^-1 x} = -Re{(sigma I - A)^-1 x} for a complex shift sigma (Spectra's
// complex shift-solve interface), one numeric KLU factorization per shift.
class KluComplexShiftSolve {
 public:
  using Scalar = double;
  explicit KluComplexShiftSolve(const SparseMatrixD& A) : lu_(A) {}
  Index rows() const { return lu_.rows(); }
  Index cols() const { return lu_.rows(); }
  void set_shift(double sr, double si) {
    if (!lu_.factor(cd(sr, si))) {
      throw NumericalError("sparse spectrum: A - sigma I is singular (sigma = " +
                           std::to_string(sr) + " + " + std::to_string(si) + "i)");
    }
  }
  /// The factorization (its symbolic analysis is of A), for reuse after the Arnoldi runs.
  ShiftedSparseLu& lu() { return lu_; }
  void perform_op(const double* x, double* y) const {
    const Eigen::MatrixXcd xc = Eigen::Map<const Eigen::VectorXd>(x, rows()).cast<cd>();
    Eigen::Map<Eigen::VectorXd>(y, rows()) = -lu_.solve(xc).col(0).real();
  }

 private:
  ShiftedSparseLu lu_;
};

// The converged Ritz values (all `nev` of them, or whatever converged: a shift far from every
// eigenvalue sees a cluster and may not converge). `first` is the first shift, which gets
// max_iterations restarts and whose failure is recorded in first_shift_converged.
template <class Solver>
Eigen::VectorXcd run_arnoldi(Solver& eigs, const SparseSpectrumOptions& o, bool first,
                             SparseSpectrum& out) {
  eigs.init();
  eigs.compute(Spectra::SortRule::LargestMagn, first ? o.max_iterations : o.secondary_iterations,
               o.tolerance);
  out.arnoldi_operations += static_cast<int>(eigs.num_operations());
  if (eigs.info() != Spectra::CompInfo::Successful) {
    ++out.unconverged_shifts;
    if (first) out.first_shift_converged = false;
  }
  return eigs.eigenvalues();
}

// Appends the eigenvalues in v not yet in `all` (relative distance 1e-8).
void merge(std::vector<cd>& all, const Eigen::VectorXcd& v) {
  for (Index k = 0; k < v.size(); ++k) {
    bool seen = false;
    for (const cd& a : all) {
      if (std::abs(a - v[k]) <= 1e-8 * std::max(1.0, std::abs(a))) seen = true;
    }
    if (!seen) all.push_back(v[k]);
  }
}

std::string pole_text(cd l) {
  char buf[80];
  std::snprintf(buf, sizeof buf, "%.6g%+.6gj", l.real(), l.imag());
  return buf;
}

// Signed distance to the boundary, positive inside the stability region.
double clearance(cd l, double h) {
  return h > 0.0 ? 1.0 - std::abs(l) : -l.real();
}

// The verdict from every eigenvalue of A (dense LAPACK dgeev), with the rounding bound of
// boundary_clearance: min(kappa n eps, sqrt(n eps)) ||A||_F, kappa = ||x|| ||y|| / |y^H x| from
// inverse iteration (right and left vectors) for the eigenvalues within sqrt(n eps) ||A||_F of the
// boundary only (the bound of every other eigenvalue is smaller than its distance).
StabilityAssessment dense_certificate(const SparseMatrixD& A, double h) {
  const Eigen::Index n = static_cast<Eigen::Index>(A.rows());
  const Eigen::VectorXcd ev =
      lapack_eigenvalues(MatrixXd(A), "sparse spectrum: the dense eigenvalue certificate");
  std::vector<double> wr(n), wi(n);
  for (Eigen::Index k = 0; k < n; ++k) wr[k] = ev[k].real(), wi[k] = ev[k].imag();
  // The backward error of dgeev, n eps ||A||_F (as boundary_clearance).
  const double n_eps = static_cast<double>(n) * std::numeric_limits<double>::epsilon();
  const double norm = A.norm();
  const double cap = std::sqrt(n_eps) * norm;
  StabilityAssessment out;
  Index nearest = 0;
  for (Eigen::Index k = 0; k < n; ++k) {
    const cd l(wr[k], wi[k]);
    if (!is_stable_eigenvalue(l, h)) {
      out.verdict = StabilityVerdict::Unstable;
      out.critical_eigenvalue = l;
      out.reason =
          "eigenvalue " + pole_text(l) +
          (h > 0.0 ? " is not inside the unit circle" : " is not in the open left half-plane") +
          " (dense eigenvalues of all " + std::to_string(n) + " states)";
      return out;
    }
    if (clearance(l, h) < clearance(cd(wr[nearest], wi[nearest]), h)) nearest = k;
  }
  std::unique_ptr<ShiftedSparseLu> lu, lut;
  for (Eigen::Index k = 0; k < n; ++k) {
    const cd l(wr[k], wi[k]);
    const double d = clearance(l, h);
    if (d > cap) continue;
    double bound = cap;
    try {
      if (!lu) {
        lu = std::make_unique<ShiftedSparseLu>(A);
        lut = std::make_unique<ShiftedSparseLu>(SparseMatrixD(A.transpose()));
      }
      const cd sigma = l + 1e-9 * std::max(1.0, std::abs(l));
      const Eigen::VectorXcd x = inverse_iteration(*lu, sigma);
      const Eigen::VectorXcd z = inverse_iteration(*lut, sigma);  // conj(left vector)
      const double yx = std::abs(cd(z.transpose() * x));
      const double kappa = yx > 0.0 ? 1.0 / yx : std::numeric_limits<double>::infinity();
      if (std::isfinite(kappa)) bound = std::min(kappa * n_eps, std::sqrt(n_eps)) * norm;
    } catch (const NumericalError&) {
      // sigma I - A singular to KLU: keep the cap
    }
    if (!(d > bound)) {
      out.verdict = StabilityVerdict::NotEstablished;
      out.critical_eigenvalue = l;
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    " is %.3g from the stability boundary, within its rounding bound %.3g", d,
                    bound);
      out.reason = "eigenvalue " + pole_text(l) + buf + " (dense eigenvalues of all " +
                   std::to_string(n) + " states)";
      return out;
    }
  }
  out.verdict = StabilityVerdict::Stable;
  out.critical_eigenvalue = cd(wr[nearest], wi[nearest]);
  out.reason =
      "every eigenvalue is farther from the stability boundary than its rounding bound "
      "(dense eigenvalues of all " +
      std::to_string(n) + " states; nearest " + pole_text(out.critical_eigenvalue) + ")";
  return out;
}

}  // namespace

SparseSpectrum sparse_boundary_spectrum(const SparseMatrixD& A, double h,
                                        const SparseSpectrumOptions& o) {
  if (A.rows() != A.cols()) throw InvalidArgument("sparse_boundary_spectrum: A is not square");
  if (o.count < 1 || o.shifts < 1 || o.max_iterations < 1 || o.secondary_iterations < 1 ||
      !(o.tolerance > 0.0)) {
    throw InvalidArgument(
        "SparseSpectrumOptions: count, shifts, iterations and tolerance must be positive");
  }
  SparseSpectrum out;
  const Index n = A.rows();
  out.modulus_bound = one_norm(A);

  const double eps = std::numeric_limits<double>::epsilon();
  const double margin = kClearanceCondition * eps * A.norm();
  const Index nev = std::min<Index>(o.count, n - 2);
  if (n <= o.dense_limit || nev < 1) {
    out.method = "dense";
    if (n > 0) {
      const Eigen::EigenSolver<MatrixXd> es(MatrixXd(A), false);
      if (es.info() != Eigen::Success) {
        throw NumericalError("sparse_boundary_spectrum: eigensolver failed");
      }
      out.eigenvalues = es.eigenvalues();
    }
  } else {
    out.method = "shift-invert-arnoldi";
    const Index ncv = std::min<Index>(n, std::max<Index>(2 * nev + 1, 20));
    std::vector<cd> found;
    std::vector<cd> exact;  // shifts at which A - sigma I is singular: eigenvalues as they are
    KluComplexShiftSolve op(A);
    const double nudge = 1e-6 * std::max(1.0, out.modulus_bound);
    auto at_shift = [&](cd sigma, bool required) {
      try {
        Spectra::GenEigsComplexShiftSolver<KluComplexShiftSolve> eigs(op, nev, ncv, sigma.real(),
                                                                      sigma.imag());
        merge(found, run_arnoldi(eigs, o, required, out));
      } catch (const NumericalError& e) {
        // A - sigma I singular: sigma itself is an eigenvalue, on the boundary. Kept as it is (not
        // refined), and Arnoldi runs at a shift nudged off it for the eigenvalues around it.
        if (std::string(e.what()).find("singular") == std::string::npos) throw;
        exact.push_back(sigma);
        const cd nudged = sigma + (h > 0.0 ? nudge * sigma : cd(nudge, 0.0));
        try {
          Spectra::GenEigsComplexShiftSolver<KluComplexShiftSolve> eigs(op, nev, ncv, nudged.real(),
                                                                        nudged.imag());
          merge(found, run_arnoldi(eigs, o, required, out));
        } catch (const NumericalError& e2) {
          if (std::string(e2.what()).find("singular") == std::string::npos) throw;
        }
      }
      out.shifts.push_back(sigma);
    };
    if (h > 0.0) {
      const double pi = std::acos(-1.0);
      for (int k = 0; k <= o.shifts; ++k) at_shift(std::polar(1.0, pi * k / o.shifts), k == 0);
    } else {
      at_shift(0.0, true);
      double lo = std::numeric_limits<double>::infinity();
      for (const cd& l : found) {
        if (std::abs(l) > 0.0) lo = std::min(lo, std::abs(l));
      }
      const double hi = std::max(out.modulus_bound, lo);
      if (lo > 0.0 && hi > lo) {
        for (int k = 1; k <= o.shifts; ++k) {
          at_shift(cd(0.0, lo * std::pow(hi / lo, static_cast<double>(k) / o.shifts)), false);
        }
      }
    }
    // Spectra's convergence test is on the Ritz values of the shift-inverted operator; mapped
    // back, a value far from its shift can be off by far more than the tolerance (seen: a
    // relative eigenpair residual of 3e-5 on a 10^4-state chain with an order-100 controller).
    // Each value is refined by Rayleigh quotient iteration (inverse iteration at the current
    // Rayleigh quotient, continued from the last vector) until its relative residual is at
    // rounding level (1e-13) or 8 steps, then duplicates are merged again.
    ShiftedSparseLu& lu = op.lu();  // the symbolic analysis of A, done once
    const SparseMatrixC Ac = A.cast<cd>();
    std::vector<cd> refined = exact;  // first, so that a refined copy of one merges into it
    for (const cd& ritz : found) {
      cd l = ritz;
      Eigen::VectorXcd x;
      try {
        x = inverse_iteration(lu, l + 1e-9 * std::max(1.0, std::abs(l)), 1);
        for (int step = 0; step < 8; ++step) {
          const Eigen::VectorXcd Ax = Ac * x;
          l = x.dot(Ax);  // x^H A x, ||x|| = 1
          if ((Ax - l * x).norm() <= 1e-13 * std::max(out.modulus_bound, 1e-300)) break;
          if (!lu.factor(l + 1e-12 * std::max(1.0, std::abs(l)))) break;  // l is an eigenvalue
          x = lu.solve(x).col(0);
          x /= x.norm();
        }
      } catch (const NumericalError&) {
        // ritz is an eigenvalue to working precision (singular shift): keep it
      }
      out.refinement_change =
          std::max(out.refinement_change, std::abs(l - ritz) / std::max(1.0, std::abs(ritz)));
      // A real Ritz value stays real; otherwise an imaginary part at the rounding level of the
      // Rayleigh quotient (eps ||A||, here 1e3 eps ||A||_1) is dropped, so that a real eigenvalue
      // does not become a pair 1e-11 apart (whose sensitivities would be undefined).
      if (ritz.imag() == 0.0 ||
          std::abs(l.imag()) <= 1e3 * std::numeric_limits<double>::epsilon() * out.modulus_bound) {
        l = cd(l.real(), 0.0);
      }
      merge(refined, Eigen::VectorXcd::Constant(1, l));
    }
    out.eigenvalues =
        Eigen::Map<const Eigen::VectorXcd>(refined.data(), static_cast<Index>(refined.size()));
  }
  out.boundary_distance = -std::numeric_limits<double>::infinity();
  out.stable = true;
  out.clear = true;
  out.smallest_modulus = std::numeric_limits<double>::infinity();
  for (Index k = 0; k < out.eigenvalues.size(); ++k) {
    const cd l = out.eigenvalues[k];
    const double d = h > 0.0 ? std::abs(l) - 1.0 : l.real();
    out.boundary_distance = std::max(out.boundary_distance, d);
    if (!is_stable_eigenvalue(l, h)) out.stable = false;
    if (!(-d > margin)) out.clear = false;
    out.smallest_modulus = std::min(out.smallest_modulus, std::abs(l));
  }
  if (!std::isfinite(out.smallest_modulus)) out.smallest_modulus = 0.0;
  if (!out.stable || !out.first_shift_converged) out.clear = false;

  // The verdict: dense where the size allows, else only what the eigenvalues found prove.
  StabilityAssessment a;
  if (n <= o.dense_limit || nev < 1) {
    a = assess_stability(MatrixXd(A), h);
  } else if (n <= o.certificate_limit) {
    a = dense_certificate(A, h);
  } else {
    a.verdict = StabilityVerdict::NotEstablished;
    for (Index k = 0; k < out.eigenvalues.size(); ++k) {
      if (is_stable_eigenvalue(out.eigenvalues[k], h)) continue;
      // An eigenvalue found outside the stability region, with a small eigenpair residual: the
      // loop is not stable (or within that residual of a loop that is not).
      const double r = max_eigenvalue_residual(A, out.eigenvalues.segment(k, 1));
      if (r <= 1e-10) {
        a.verdict = StabilityVerdict::Unstable;
        a.critical_eigenvalue = out.eigenvalues[k];
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.2g", r);
        a.reason =
            "eigenvalue " + pole_text(out.eigenvalues[k]) +
            (h > 0.0 ? " is not inside the unit circle" : " is not in the open left half-plane") +
            " (shift-invert Arnoldi, relative eigenpair residual " + buf + ")";
        break;
      }
    }
    if (a.verdict == StabilityVerdict::NotEstablished && !out.first_shift_converged) {
      a.reason = "shift-invert Arnoldi did not converge at the first shift (" +
                 std::string(h > 0.0 ? "z = 1" : "s = 0") + ") in " +
                 std::to_string(o.max_iterations) + " restarts, and " + std::to_string(n) +
                 " states is above the dense certificate limit (" +
                 std::to_string(o.certificate_limit) + ")";
    } else if (a.verdict == StabilityVerdict::NotEstablished) {
      a.reason = std::to_string(n) + " states is above the dense certificate limit (" +
                 std::to_string(o.certificate_limit) + "): the " +
                 std::to_string(out.eigenvalues.size()) +
                 " eigenvalues found nearest the boundary by shift-invert Arnoldi" +
                 (out.stable ? " are all stable, but they" : "") +
                 " cannot exclude an unstable eigenvalue elsewhere";
    }
  }
  out.verdict = a.verdict;
  out.verdict_reason = a.reason;
  return out;
}

}  // namespace keel
