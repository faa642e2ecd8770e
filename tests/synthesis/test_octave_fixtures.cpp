// keel's LTI kernel against independent oracles computed by Octave 7 + octave-control 3.4.0
// (tests/fixtures/generate.m writes the JSON fixtures; Octave is not needed to run these tests).
//
// Tolerances (each is a bound on a normwise relative difference unless said otherwise):
//  * ss2tf: 1e-10 on the coefficient vectors (den monic). Both sides compute the coefficients
//    from eigenvalues / generalized eigenvalues of small (n <= 5) matrices with well separated
//    roots, transformed by similarities with cond(T) = 3: errors are a few hundred eps at most.
//  * c2d: ZOH matrices 1e-12 (expm by scaling and squaring, ||A h|| <= 1); Tustin Ad 1e-12 and
//    the transfer matrix 1e-11 at seven z points (kI - A well conditioned at these h). The
//    Tustin B/C split is convention dependent and is not compared.
//  * Riccati: P against the exact solution when the SLICOT generator gives one, otherwise against
//    Octave's solution refined by Newton steps in Octave; tolerance tol_P = max(1e-10,
//    1e-13 kappa) stored per case (kappa: first-order condition estimate of P, see
//    generate.m), tol_K / tol_closed_loop_eig are first-order propagations of tol_P. The
//    relative residual (keel's definition, also recomputed here) must be <= 1e-12 everywhere.
//  * Hankel singular values: 1e-10 * sigma_1 absolute (HSVs are absolutely, not relatively,
//    well conditioned).
//  * minimal realization: order exact; the transfer matrix 1e-9 relative.
//  * modal form: eigenvalues 1e-9 * max(1, |lambda|) (1e-6 for the defective Jordan case,
//    whose eigenvalue is only determined to ~sqrt(eps)); off-block entries 1e-9 ||A||_F.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <complex>
#include <cstdio>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "synthesis/eigen.hpp"

#include "base/error.hpp"
#include "fixture_io.hpp"
#include "synthesis/controllability.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/polynomial.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/riccati.hpp"
#include "synthesis/state_space.hpp"
#include "synthesis/transfer_function.hpp"

namespace {

using Eigen::MatrixXcd;
using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;
using keel::test::complex_matrix_list;
using keel::test::complex_vector;
using keel::test::Json;
using keel::test::load_fixture;
using keel::test::to_matrix;
using keel::test::to_vector;

constexpr double kMaxRelativeResidual = 1e-12;

// ---------------------------------------------------------------------------------------------
// helpers

const Json& fixture(const std::string& file) {
  static std::map<std::string, Json> cache;
  auto it = cache.find(file);
  if (it == cache.end()) it = cache.emplace(file, load_fixture(file)).first;
  return it->second;
}

const Json& cases(const std::string& file, const std::string& key = "cases") {
  return fixture(file).at(key);
}

int case_count(const std::string& file, const std::string& key = "cases") {
  return static_cast<int>(cases(file, key).size());
}

// gtest parameter names: alphanumerics and underscores only.
std::string sanitize(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return out;
}

std::string case_name(const std::string& file, const std::string& key, int index) {
  return std::to_string(index) + "_" +
         sanitize(cases(file, key)[static_cast<std::size_t>(index)].at("name").get<std::string>());
}

double rel_diff(const MatrixXd& a, const MatrixXd& b) {
  const double nb = b.norm();
  return nb > 0.0 ? (a - b).norm() / nb : (a - b).norm();
}

double rel_diff(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return std::numeric_limits<double>::infinity();
  return rel_diff(
      MatrixXd(Eigen::Map<const VectorXd>(a.data(), static_cast<Eigen::Index>(a.size()))),
      MatrixXd(Eigen::Map<const VectorXd>(b.data(), static_cast<Eigen::Index>(b.size()))));
}

std::string str(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%s%.17g", i ? ", " : "", v[i]);
    s += buf;
  }
  return s + "]";
}

// Largest distance of a greedy one-to-one matching of two eigenvalue sets, each distance
// divided by max(1, |b_j|). Infinity if the sizes differ.
double eig_match(const VectorXcd& a, const VectorXcd& b) {
  if (a.size() != b.size()) return std::numeric_limits<double>::infinity();
  std::vector<bool> used(static_cast<std::size_t>(b.size()), false);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    Eigen::Index arg = -1;
    for (Eigen::Index j = 0; j < b.size(); ++j) {
      if (used[static_cast<std::size_t>(j)]) continue;
      const double d = std::abs(a(i) - b(j)) / std::max(1.0, std::abs(b(j)));
      if (d < best) {
        best = d;
        arg = j;
      }
    }
    used[static_cast<std::size_t>(arg)] = true;
    worst = std::max(worst, best);
  }
  return worst;
}

// Same, absolute distances.
double eig_match_abs(const VectorXcd& a, const VectorXcd& b) {
  if (a.size() != b.size()) return std::numeric_limits<double>::infinity();
  std::vector<bool> used(static_cast<std::size_t>(b.size()), false);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    Eigen::Index arg = -1;
    for (Eigen::Index j = 0; j < b.size(); ++j) {
      if (used[static_cast<std::size_t>(j)]) continue;
      const double d = std::abs(a(i) - b(j));
      if (d < best) {
        best = d;
        arg = j;
      }
    }
    used[static_cast<std::size_t>(arg)] = true;
    worst = std::max(worst, best);
  }
  return worst;
}

VectorXcd eigenvalues(const MatrixXd& A) {
  if (A.rows() == 0) return VectorXcd(0);
  return Eigen::EigenSolver<MatrixXd>(A, false).eigenvalues();
}

keel::StateSpace system_of(const Json& c, double h = 0.0) {
  return keel::StateSpace(to_matrix(c.at("A")), to_matrix(c.at("B")), to_matrix(c.at("C")),
                          to_matrix(c.at("D")), h);
}

// max_k ||H1(s_k) - H2_k|| / max(1, ||H2_k||) over the stored points.
double response_diff(const keel::StateSpace& sys, const VectorXcd& points,
                     const std::vector<MatrixXcd>& reference) {
  double worst = 0.0;
  for (Eigen::Index k = 0; k < points.size(); ++k) {
    const MatrixXcd h = sys.evaluate(points(k));
    const MatrixXcd& r = reference[static_cast<std::size_t>(k)];
    if (h.rows() != r.rows() || h.cols() != r.cols())
      return std::numeric_limits<double>::infinity();
    worst = std::max(worst, (h - r).norm() / std::max(1.0, r.norm()));
  }
  return worst;
}

// ---------------------------------------------------------------------------------------------
// ss2tf

class OctaveSs2tf : public ::testing::TestWithParam<int> {};

TEST_P(OctaveSs2tf, MatchesOctaveTransferFunction) {
  const Json& c = cases("ss2tf.json")[static_cast<std::size_t>(GetParam())];
  const keel::StateSpace sys = system_of(c);
  const keel::TransferFunction tf = keel::to_transfer_function(sys).normalized();
  // keel does not cancel pole/zero pairs: compare with the unreduced (num_full, den_full) that
  // the generator derived from Octave's reduced tf and poly(A); equal to (num, den) when minimal.
  const auto num = keel::test::to_std_vector(c.at("num_full"));
  const auto den = keel::test::to_std_vector(c.at("den_full"));
  EXPECT_LE(rel_diff(tf.den().coefficients(), den), 1e-10)
      << "keel den " << str(tf.den().coefficients()) << "\noctave den " << str(den);
  EXPECT_LE(rel_diff(tf.num().coefficients(), num), 1e-10)
      << "keel num " << str(tf.num().coefficients()) << "\noctave num " << str(num);
  const int n = static_cast<int>(sys.order());
  EXPECT_EQ(tf.den().degree(), n);
  EXPECT_EQ(tf.num().degree(), n - c.at("relative_degree").get<int>());
  if (c.at("minimal").get<bool>()) {
    EXPECT_LE(rel_diff(tf.den().coefficients(), keel::test::to_std_vector(c.at("den"))), 1e-10);
    EXPECT_LE(rel_diff(tf.num().coefficients(), keel::test::to_std_vector(c.at("num"))), 1e-10);
  } else {
    // the reduced Octave tf and keel's unreduced one are the same function
    const keel::TransferFunction red(keel::test::to_std_vector(c.at("num")),
                                     keel::test::to_std_vector(c.at("den")));
    for (std::complex<double> s : {std::complex<double>(0.2, 1.3), {-0.6, 2.5}, {2.0, 0.0}}) {
      const std::complex<double> ref = red.evaluate(s);
      EXPECT_LE(std::abs(tf.evaluate(s) - ref), 1e-10 * std::max(1.0, std::abs(ref))) << s;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Fixtures, OctaveSs2tf, ::testing::Range(0, case_count("ss2tf.json")),
                         [](const auto& info) {
                           return case_name("ss2tf.json", "cases", info.param);
                         });

// ---------------------------------------------------------------------------------------------
// c2d

class OctaveC2d : public ::testing::TestWithParam<int> {};

TEST_P(OctaveC2d, MatchesOctaveDiscretization) {
  const Json& c = cases("c2d.json")[static_cast<std::size_t>(GetParam())];
  const keel::StateSpace sys = system_of(c);
  const double h = c.at("h").get<double>();
  const std::string method = c.at("method").get<std::string>();
  const MatrixXd Ad = to_matrix(c.at("Ad")), Bd = to_matrix(c.at("Bd"));
  const MatrixXd Cd = to_matrix(c.at("Cd")), Dd = to_matrix(c.at("Dd"));

  const keel::StateSpace d =
      method == "zoh"
          ? keel::discretize(sys, h, keel::Discretization::ZeroOrderHold)
          : keel::discretize(sys, h, keel::Discretization::Tustin, c.at("prewarp").get<double>());
  EXPECT_DOUBLE_EQ(d.sample_time(), h);
  ASSERT_EQ(d.A().rows(), Ad.rows());
  ASSERT_EQ(d.B().cols(), Bd.cols());
  ASSERT_EQ(d.C().rows(), Cd.rows());
  EXPECT_LE(rel_diff(d.A(), Ad), 1e-12) << "keel Ad\n" << d.A() << "\noctave Ad\n" << Ad;
  if (method == "zoh") {
    EXPECT_LE(rel_diff(d.B(), Bd), 1e-12) << "keel Bd\n" << d.B() << "\noctave Bd\n" << Bd;
    EXPECT_LE(rel_diff(d.C(), Cd), 1e-15);
    EXPECT_LE(rel_diff(d.D(), Dd), 1e-15);
  }
  // transfer matrix at the stored z points (unit circle and off it)
  const VectorXcd z = complex_vector(c, "z");
  const auto H = complex_matrix_list(c, "H");
  EXPECT_LE(response_diff(d, z, H), 1e-11);
}

INSTANTIATE_TEST_SUITE_P(Fixtures, OctaveC2d, ::testing::Range(0, case_count("c2d.json")),
                         [](const auto& info) {
                           return case_name("c2d.json", "cases", info.param);
                         });

// ---------------------------------------------------------------------------------------------
// care / dare

// Residuals are evaluated in extended precision (long double): in double, cancellation in the
// quadratic term of an ill-conditioned example (CAREX 2.2, cond(R) = 4e8) makes the computed
// residual itself uncertain at the 1e-10 level.
using MatrixXl = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;

struct RiccatiTerms {
  MatrixXd residual;
  double term_norms = 0.0;
};

RiccatiTerms care_terms(const MatrixXd& A0, const MatrixXd& B0, const MatrixXd& Q0,
                        const MatrixXd& R0, const MatrixXd& S0, const MatrixXd& P0) {
  const MatrixXl A = A0.cast<long double>(), B = B0.cast<long double>(), Q = Q0.cast<long double>(),
                 R = R0.cast<long double>(), S = S0.cast<long double>(), P = P0.cast<long double>();
  const MatrixXl PBS = P * B + S;
  const MatrixXl F = PBS * R.ldlt().solve(PBS.transpose());
  RiccatiTerms t;
  t.residual = (A.transpose() * P + P * A - F + Q).cast<double>();
  t.term_norms =
      static_cast<double>((A.transpose() * P).norm() + (P * A).norm() + F.norm() + Q.norm());
  return t;
}

RiccatiTerms dare_terms(const MatrixXd& A0, const MatrixXd& B0, const MatrixXd& Q0,
                        const MatrixXd& R0, const MatrixXd& S0, const MatrixXd& P0) {
  const MatrixXl A = A0.cast<long double>(), B = B0.cast<long double>(), Q = Q0.cast<long double>(),
                 R = R0.cast<long double>(), S = S0.cast<long double>(), P = P0.cast<long double>();
  const MatrixXl G = A.transpose() * P * B + S;
  const MatrixXl W = R + B.transpose() * P * B;
  const MatrixXl F = G * W.ldlt().solve(G.transpose());
  const MatrixXl APA = A.transpose() * P * A;
  RiccatiTerms t;
  t.residual = (APA - P - F + Q).cast<double>();
  t.term_norms = static_cast<double>(APA.norm() + P.norm() + F.norm() + Q.norm());
  return t;
}

void check_riccati(const Json& c, bool discrete) {
  const MatrixXd A = to_matrix(c.at("A")), B = to_matrix(c.at("B"));
  const MatrixXd Q = to_matrix(c.at("Q")), R = to_matrix(c.at("R"));
  const MatrixXd S_in = to_matrix(c.at("S"));
  const MatrixXd S = S_in.size() == 0 ? MatrixXd::Zero(A.rows(), B.cols()) : S_in;
  SCOPED_TRACE(c.at("name").get<std::string>() + " (" + c.at("source").get<std::string>() +
               "), kappa_estimate = " + std::to_string(c.at("kappa_estimate").get<double>()));

  keel::RiccatiSolution sol;
  try {
    sol = discrete ? keel::solve_dare(A, B, Q, R, S_in) : keel::solve_care(A, B, Q, R, S_in);
  } catch (const std::exception& e) {
    FAIL() << "keel threw: " << e.what() << "\n(Octave's raw relative residual "
           << c.at("octave_relative_residual").get<double>() << ")";
  }
  const MatrixXd& P = sol.P;
  ASSERT_EQ(P.rows(), A.rows());
  ASSERT_EQ(P.cols(), A.rows());

  // residual, reported by keel and recomputed independently
  const RiccatiTerms t = discrete ? dare_terms(A, B, Q, R, S, P) : care_terms(A, B, Q, R, S, P);
  const double relres = t.residual.norm() / t.term_norms;
  EXPECT_LE(sol.relative_residual, kMaxRelativeResidual);
  EXPECT_LE(relres, kMaxRelativeResidual)
      << "Octave's raw solution has " << c.at("octave_relative_residual").get<double>();

  // symmetric; positive semidefinite whenever the reference is
  EXPECT_LE((P - P.transpose()).norm(), 1e-13 * P.norm());
  const double tol_P = c.at("tol_P").get<double>();
  const MatrixXd Pref =
      to_matrix(c.at("P_exact")).size() > 0 ? to_matrix(c.at("P_exact")) : to_matrix(c.at("P_ref"));
  const MatrixXd Ps = 0.5 * (P + P.transpose());
  const double ref_min = Eigen::SelfAdjointEigenSolver<MatrixXd>(Pref).eigenvalues().minCoeff();
  if (ref_min >= 0.0) {
    const double keel_min = Eigen::SelfAdjointEigenSolver<MatrixXd>(Ps).eigenvalues().minCoeff();
    EXPECT_GE(keel_min, -std::max(1e-12, tol_P) * P.norm());
  }

  // P against the exact solution (or the refined Octave solution)
  EXPECT_LE(rel_diff(P, Pref), tol_P) << "keel P\n" << P << "\nreference P\n" << Pref;

  // gain
  const MatrixXd Kref = to_matrix(c.at("K_ref"));
  const double k_scale = std::max(Kref.norm(), 1.0);
  EXPECT_LE((sol.K - Kref).norm() / k_scale, c.at("tol_K").get<double>())
      << "keel K\n"
      << sol.K << "\nreference K\n"
      << Kref;

  // closed loop: stable, keel's eigenvalues are those of A - B K, and match Octave's
  const VectorXcd cl = eigenvalues(A - B * sol.K);
  for (Eigen::Index i = 0; i < cl.size(); ++i) {
    EXPECT_TRUE(keel::is_stable_eigenvalue(cl(i), discrete ? 1.0 : 0.0)) << cl(i);
  }
  const double tol_eig = c.at("tol_closed_loop_eig").get<double>();
  if (tol_eig >= 0.0) {
    EXPECT_LE(eig_match_abs(sol.closed_loop_eigenvalues, cl), tol_eig);
    EXPECT_LE(eig_match_abs(sol.closed_loop_eigenvalues, complex_vector(c, "closed_loop_eig")),
              tol_eig);
  } else {
    EXPECT_EQ(sol.closed_loop_eigenvalues.size(), cl.size());
  }
}

class OctaveCare : public ::testing::TestWithParam<int> {};
TEST_P(OctaveCare, MatchesOctaveAndBenchmark) {
  check_riccati(cases("riccati.json", "care")[static_cast<std::size_t>(GetParam())], false);
}
INSTANTIATE_TEST_SUITE_P(Fixtures, OctaveCare,
                         ::testing::Range(0, case_count("riccati.json", "care")),
                         [](const auto& info) {
                           return case_name("riccati.json", "care", info.param);
                         });

class OctaveDare : public ::testing::TestWithParam<int> {};
TEST_P(OctaveDare, MatchesOctaveAndBenchmark) {
  check_riccati(cases("riccati.json", "dare")[static_cast<std::size_t>(GetParam())], true);
}
INSTANTIATE_TEST_SUITE_P(Fixtures, OctaveDare,
                         ::testing::Range(0, case_count("riccati.json", "dare")),
                         [](const auto& info) {
                           return case_name("riccati.json", "dare", info.param);
                         });

// ---------------------------------------------------------------------------------------------
// lqr / dlqr (well-conditioned examples: 1e-10 on K and P, 1e-9 on the closed-loop poles)

class OctaveLqr : public ::testing::TestWithParam<int> {};
TEST_P(OctaveLqr, MatchesOctave) {
  const Json& c = cases("riccati.json", "lqr")[static_cast<std::size_t>(GetParam())];
  const double h = c.at("sample_time").get<double>();
  const MatrixXd A = to_matrix(c.at("A")), B = to_matrix(c.at("B"));
  const keel::StateSpace sys(A, B, MatrixXd::Identity(A.rows(), A.rows()),
                             MatrixXd::Zero(A.rows(), B.cols()), h);
  const MatrixXd Q = to_matrix(c.at("Q")), R = to_matrix(c.at("R")), S = to_matrix(c.at("S"));
  keel::RiccatiSolution sol;
  try {
    sol = h > 0.0 ? keel::dlqr(sys, Q, R, S) : keel::lqr(sys, Q, R, S);
  } catch (const std::exception& e) {
    FAIL() << "keel threw: " << e.what();
  }
  EXPECT_LE(rel_diff(sol.K, to_matrix(c.at("K"))), 1e-10) << sol.K;
  EXPECT_LE(rel_diff(sol.P, to_matrix(c.at("P"))), 1e-10) << sol.P;
  EXPECT_LE(sol.relative_residual, kMaxRelativeResidual);
  EXPECT_LE(eig_match(sol.closed_loop_eigenvalues, complex_vector(c, "closed_loop_eig")), 1e-9);
  EXPECT_TRUE(keel::StateSpace(A - B * sol.K, B, MatrixXd::Identity(A.rows(), A.rows()),
                               MatrixXd::Zero(A.rows(), B.cols()), h)
                  .is_stable());
}
INSTANTIATE_TEST_SUITE_P(Fixtures, OctaveLqr,
                         ::testing::Range(0, case_count("riccati.json", "lqr")),
                         [](const auto& info) {
                           return case_name("riccati.json", "lqr", info.param);
                         });

// ---------------------------------------------------------------------------------------------
// Hankel singular values and balanced realization

class OctaveHsv : public ::testing::TestWithParam<int> {};
TEST_P(OctaveHsv, MatchesOctaveHsvd) {
  const Json& c = cases("hsv.json")[static_cast<std::size_t>(GetParam())];
  const keel::StateSpace sys = system_of(c);
  const VectorXd ref = to_vector(c.at("hsv"));
  const VectorXd hsv = keel::hankel_singular_values(sys);
  ASSERT_EQ(hsv.size(), ref.size());
  EXPECT_LE((hsv - ref).cwiseAbs().maxCoeff(), 1e-10 * ref(0))
      << "keel " << hsv.transpose() << "\noctave " << ref.transpose();

  const keel::TransformedRealization bal = keel::balanced_realization(sys);
  const MatrixXd Wc = keel::controllability_gramian(bal.system);
  const MatrixXd Wo = keel::observability_gramian(bal.system);
  const MatrixXd Sigma = ref.asDiagonal();
  EXPECT_LE((Wc - Sigma).norm(), 1e-9 * ref(0)) << Wc;
  EXPECT_LE((Wo - Sigma).norm(), 1e-9 * ref(0)) << Wo;
  EXPECT_LE(response_diff(bal.system, complex_vector(c, "s"), complex_matrix_list(c, "H")), 1e-10);
}
INSTANTIATE_TEST_SUITE_P(Fixtures, OctaveHsv, ::testing::Range(0, case_count("hsv.json")),
                         [](const auto& info) {
                           return case_name("hsv.json", "cases", info.param);
                         });

// ---------------------------------------------------------------------------------------------
// minimal realization

class OctaveMinreal : public ::testing::TestWithParam<int> {};
TEST_P(OctaveMinreal, OrderMatchesTrueAndOctave) {
  const Json& c = cases("minreal.json")[static_cast<std::size_t>(GetParam())];
  const keel::StateSpace sys = system_of(c);
  const keel::StateSpace m = keel::minimal_realization(sys);
  const int true_order = c.at("true_order").get<int>();
  const int octave_order = c.at("octave_order").get<int>();
  EXPECT_EQ(m.order(), true_order);
  EXPECT_EQ(m.order(), c.at("octave_order_tol_1e10").get<int>());
  if (octave_order == true_order) {
    EXPECT_EQ(m.order(), octave_order);
  } else {
    // Recorded in minreal.json: Octave's default tolerance (~n^2 eps) misjudges this case.
    RecordProperty("octave_default_tolerance_order", octave_order);
  }
  EXPECT_LE(response_diff(m, complex_vector(c, "s"), complex_matrix_list(c, "H")), 1e-9);
}
INSTANTIATE_TEST_SUITE_P(Fixtures, OctaveMinreal, ::testing::Range(0, case_count("minreal.json")),
                         [](const auto& info) {
                           return case_name("minreal.json", "cases", info.param);
                         });

// ---------------------------------------------------------------------------------------------
// modal form

class OctaveModal : public ::testing::TestWithParam<int> {};
TEST_P(OctaveModal, BlockDiagonalWithOctaveEigenvalues) {
  const Json& c = cases("modal.json")[static_cast<std::size_t>(GetParam())];
  const keel::StateSpace sys = system_of(c);
  const bool defective = c.at("defective").get<bool>();
  const keel::TransformedRealization mf = keel::modal_form(sys);
  const MatrixXd& Am = mf.system.A();
  const Eigen::Index n = Am.rows();
  ASSERT_EQ(n, sys.order());
  const double scale = sys.A().norm();
  const double tol = 1e-9 * scale;
  const double eig_tol = defective ? 1e-6 : 1e-9;

  // similarity convention: A_modal = T^-1 A T, B_modal = T^-1 B, C_modal = C T
  const MatrixXd& T = mf.T;
  EXPECT_LE((sys.A() * T - T * Am).norm(), 1e-10 * scale * T.norm());
  EXPECT_LE((T * mf.system.B() - sys.B()).norm(), 1e-10 * std::max(1.0, sys.B().norm()) * T.norm());
  EXPECT_LE((sys.C() * T - mf.system.C()).norm(), 1e-10 * std::max(1.0, sys.C().norm()) * T.norm());

  // walk the diagonal: 1 x 1 real blocks, 2 x 2 [sigma omega; -omega sigma] blocks (omega > 0),
  // and (defective case) real Jordan links with a unit superdiagonal.
  MatrixXd offblock = Am;
  VectorXcd block_eigs(n);
  std::vector<double> block_real_parts;
  int jordan_links = 0;
  for (Eigen::Index i = 0; i < n;) {
    if (i + 1 < n && std::abs(Am(i + 1, i)) > tol) {
      const double sigma = Am(i, i), omega = Am(i, i + 1);
      EXPECT_NEAR(Am(i + 1, i + 1), sigma, tol) << "block at " << i;
      EXPECT_NEAR(Am(i + 1, i), -omega, tol) << "block at " << i;
      EXPECT_GT(omega, 0.0) << "block at " << i;
      block_eigs(i) = {sigma, omega};
      block_eigs(i + 1) = {sigma, -omega};
      offblock.block(i, i, 2, 2).setZero();
      block_real_parts.push_back(sigma);
      i += 2;
      continue;
    }
    block_eigs(i) = Am(i, i);
    offblock(i, i) = 0.0;
    if (i + 1 < n && std::abs(Am(i, i + 1) - 1.0) < 1e-6 &&
        std::abs(Am(i, i) - Am(i + 1, i + 1)) < eig_tol * std::max(1.0, std::abs(Am(i, i)))) {
      offblock(i, i + 1) = 0.0;  // Jordan link
      ++jordan_links;
    } else {
      block_real_parts.push_back(Am(i, i));
    }
    ++i;
  }
  EXPECT_LE(offblock.cwiseAbs().maxCoeff(), tol) << "keel modal A\n" << Am;
  EXPECT_EQ(jordan_links, defective ? 1 : 0) << "keel modal A\n" << Am;
  for (std::size_t k = 1; k < block_real_parts.size(); ++k) {
    EXPECT_GE(block_real_parts[k - 1], block_real_parts[k] - tol) << "block order, A\n" << Am;
  }

  // eigenvalues (from the blocks) against Octave's eig(A)
  EXPECT_LE(eig_match(block_eigs, complex_vector(c, "eig")), eig_tol) << "keel modal A\n" << Am;
  // same transfer function
  EXPECT_LE(response_diff(mf.system, complex_vector(c, "s"), complex_matrix_list(c, "H")), 1e-9);
}
INSTANTIATE_TEST_SUITE_P(Fixtures, OctaveModal, ::testing::Range(0, case_count("modal.json")),
                         [](const auto& info) {
                           return case_name("modal.json", "cases", info.param);
                         });

// ---------------------------------------------------------------------------------------------
// fixture sanity (the JSON writer keeps full precision)

TEST(OctaveFixtures, FullPrecisionNumbers) {
  // CAREX 1.2's exact solution (1 + sqrt(2)) * 9 must round-trip to the last bit.
  const Json& c = cases("riccati.json", "care")[1];
  ASSERT_EQ(c.at("name").get<std::string>(), "CAREX 1.2");
  EXPECT_EQ(to_matrix(c.at("P_exact"))(0, 0), (1.0 + std::sqrt(2.0)) * 9.0);
}

}  // namespace
