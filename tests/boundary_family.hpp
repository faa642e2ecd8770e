// The boundary family of issue-37 tests: loops whose plant has a mode exactly on the stability
// boundary (z = 1, z = -1, z = +-j; s = 0, s = +-j, s = +-2j), or 2^-40 (about 9.1e-13) inside or
// outside it, that no controller can move (uncontrollable or unobservable), mixed into the rest
// of the plant by an integer unimodular similarity S so that the entries are not block-diagonal.
// Every entry is a dyadic rational and A_p = S A S^-1, B_p = S B, C_p = C S^-1 are checked
// EXACT in rational arithmetic (boost::multiprecision), so the exact closed-loop spectrum is
// known: the boundary block's eigenvalues, plus those of the stable part's loop (checked with a
// wide floating-point margin). Truth: stable iff the boundary block is strictly inside.
#pragma once

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <boost/multiprecision/cpp_int.hpp>

#include "synthesis/closed_loop.hpp"
#include "synthesis/eigen.hpp"
#include "synthesis/state_space.hpp"

namespace keel::test {

struct BoundaryLoop {
  std::string name;
  std::string json;  ///< the case file's text
  bool discrete = false;
  double sample_time = 0.0;  ///< s; 0 for continuous loops
  bool stable = false;       ///< the exact truth
  bool mimo = false;
  StateSpace plant{Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 0), Eigen::MatrixXd(0, 0),
                   Eigen::MatrixXd(0, 0)};  ///< as in the case file
  StateSpace controller = plant;            ///< u = +K y
};

namespace boundary_detail {

using Q = boost::multiprecision::cpp_rational;

inline std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

inline std::string matrix_json(const Eigen::MatrixXd& M) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    s += i ? ", [" : "[";
    for (Eigen::Index j = 0; j < M.cols(); ++j) s += (j ? ", " : "") + num(M(i, j));
    s += "]";
  }
  return s + "]";
}

inline Q exact(double v) {
  int e = 0;
  const double m = std::frexp(v, &e);  // v = m 2^e, m 53-bit
  const long long mi = static_cast<long long>(std::ldexp(m, 53));
  Q q(mi);
  const int p = e - 53;
  const boost::multiprecision::cpp_int one = 1;
  return p >= 0 ? q * Q(one << p) : q / Q(one << (-p));
}

// P = L R M exactly, in rationals, equal to the double product entry by entry.
inline bool exact_product(const Eigen::MatrixXd& L, const Eigen::MatrixXd& R,
                          const Eigen::MatrixXd& M, const Eigen::MatrixXd& P) {
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    for (Eigen::Index j = 0; j < P.cols(); ++j) {
      Q s = 0;
      for (Eigen::Index k = 0; k < L.cols(); ++k)
        for (Eigen::Index l = 0; l < R.cols(); ++l)
          s += exact(L(i, k)) * exact(R(k, l)) * exact(M(l, j));
      if (s != exact(P(i, j))) return false;
    }
  return true;
}

}  // namespace boundary_detail

/// The family: 12 boundary modes (6 discrete at h = 2^-6 s, 6 continuous) x {uncontrollable,
/// unobservable} x {SISO, 2 x 2} x `seeds` similarities: 240 loops for seeds = 5.
inline std::vector<BoundaryLoop> boundary_family(int seeds = 5) {
  using boundary_detail::matrix_json;
  using Eigen::MatrixXd;
  const double t = std::ldexp(1.0, -40), h = std::ldexp(1.0, -6);
  struct Mode {
    const char* name;
    bool discrete;
    MatrixXd J;
    bool stable;
  };
  auto m1 = [](double v) { return MatrixXd::Constant(1, 1, v); };
  auto m2 = [](double a, double b, double c, double d) {
    MatrixXd M(2, 2);
    M << a, b, c, d;
    return M;
  };
  const std::vector<Mode> modes = {
      {"z=1", true, m1(1.0), false},
      {"z=-1", true, m1(-1.0), false},
      {"z=+-j", true, m2(0, -1, 1, 0), false},
      {"z=1-2^-40", true, m1(1.0 - t), true},
      {"z=1+2^-40", true, m1(1.0 + t), false},
      {"z=-1+2^-40", true, m1(-1.0 + t), true},
      {"s=0", false, m1(0.0), false},
      {"s=+-j", false, m2(0, 1, -1, 0), false},
      {"s=+-2j", false, m2(0, 2, -2, 0), false},
      {"s=-2^-40", false, m1(-t), true},
      {"s=+2^-40", false, m1(t), false},
      {"s=-2^-40+-j", false, m2(-t, 1, -1, -t), true},
  };
  std::vector<BoundaryLoop> out;
  for (const Mode& mode : modes)
    for (int hide = 0; hide < 2; ++hide)  // 0: uncontrollable, 1: unobservable
      for (int mimo = 0; mimo < 2; ++mimo)
        for (int seed = 0; seed < seeds; ++seed) {
          const Eigen::Index nb = mode.J.rows(), ns = 2, n = nb + ns, io = mimo ? 2 : 1;
          // The stable part and its small-gain controller (dyadic entries).
          MatrixXd As = mode.discrete ? m2(0.5, 0.25, 0, -0.25) : m2(-1, 0.5, 0, -2);
          MatrixXd Bs(2, io), Cs(io, 2);
          if (mimo) {
            Bs << 0.25, 0, 0.125, 0.5;
            Cs << 0.5, 0, 0.25, 0.5;
          } else {
            Bs << 0.25, 0.5;
            Cs << 0.5, 0.25;
          }
          MatrixXd A = MatrixXd::Zero(n, n), B = MatrixXd::Zero(n, io), C = MatrixXd::Zero(io, n);
          A.topLeftCorner(nb, nb) = mode.J;
          A.bottomRightCorner(ns, ns) = As;
          B.bottomRows(ns) = Bs;
          C.rightCols(ns) = Cs;
          const MatrixXd coupling = MatrixXd::Constant(nb, ns, 0.125);
          if (hide == 0) {  // x_b autonomous, seen at the output, drives x_s
            A.bottomLeftCorner(ns, nb) = coupling.transpose();
            C.leftCols(nb) = MatrixXd::Constant(io, nb, 0.5);
          } else {  // x_b never seen, driven by u and x_s
            A.topRightCorner(nb, ns) = coupling;
            B.topRows(nb) = MatrixXd::Constant(nb, io, 0.25);
          }
          // Integer unimodular S = L U (unit triangular, entries in {-1, 0, 1}) and its inverse.
          std::mt19937 rng(static_cast<unsigned>(1000 * seed + 97 * out.size() + 7));
          std::uniform_int_distribution<int> pick(-1, 1);
          MatrixXd L = MatrixXd::Identity(n, n), U = MatrixXd::Identity(n, n);
          for (Eigen::Index i = 0; i < n; ++i)
            for (Eigen::Index j = 0; j < i; ++j) {
              L(i, j) = pick(rng);
              U(j, i) = pick(rng);
            }
          const MatrixXd S = L * U;
          const MatrixXd Si = U.inverse() * L.inverse();  // integers, exact
          if ((S * Si - MatrixXd::Identity(n, n)).cwiseAbs().maxCoeff() != 0.0)
            throw std::logic_error("boundary_family: S^-1 is not exact");
          const MatrixXd Ap = S * A * Si, Bp = S * B, Cp = C * Si;
          const MatrixXd I1 = MatrixXd::Identity(io, io);
          if (!boundary_detail::exact_product(S, A, Si, Ap) ||
              !boundary_detail::exact_product(S, B, I1, Bp) ||
              !boundary_detail::exact_product(I1, C, Si, Cp))
            throw std::logic_error("boundary_family: the similarity is not exact");
          MatrixXd Ac = mode.discrete ? m2(0.25, 0.125, 0, -0.125) : m2(-3, 0.5, 0, -4);
          MatrixXd Bc(2, io), Cc(io, 2), Dc(io, io);
          if (mimo) {
            Bc << 0.25, 0, 0, 0.125;
            Cc << 0.125, 0, 0.0625, 0.25;
            Dc << 0.0625, 0, 0, 0.0625;
          } else {
            Bc << 0.25, 0.125;
            Cc << 0.125, 0.25;
            Dc << 0.0625;
          }
          const double ts = mode.discrete ? h : 0.0;
          BoundaryLoop b;
          b.discrete = mode.discrete;
          b.sample_time = ts;
          b.stable = mode.stable;
          b.mimo = mimo != 0;
          b.plant = StateSpace(Ap, Bp, Cp, MatrixXd::Zero(io, io), ts);
          b.controller = StateSpace(Ac, Bc, Cc, Dc, ts);
          // The stable part's loop must be stable with a wide margin, so that the truth is the
          // boundary block's.
          const StateSpace part(As, Bs, Cs, MatrixXd::Zero(io, io), ts);
          const Eigen::VectorXcd ev = form_closed_loop(part, b.controller).A_cl().eigenvalues();
          for (Eigen::Index k = 0; k < ev.size(); ++k) {
            const double margin = mode.discrete ? 1.0 - std::abs(ev[k]) : -ev[k].real();
            if (!(margin > 0.1)) throw std::logic_error("boundary_family: stable part too close");
          }
          b.name = std::string(mode.name) + (hide ? "-unobservable" : "-uncontrollable") +
                   (mimo ? "-mimo" : "-siso") + "-" + std::to_string(seed);
          const std::string st =
              mode.discrete ? ",\n    \"sample_time\": " + boundary_detail::num(h) : "";
          std::string file_name = "boundary-";  // letters, digits, '.', '_', '-' only
          for (char ch : b.name)
            file_name += ch == '='   ? std::string("_")
                         : ch == '+' ? std::string("p")
                         : ch == '^' ? std::string("e")
                                     : std::string(1, ch);
          b.json = "{\n  \"name\": \"" + file_name + "\",\n" +
                   (mode.discrete ? "  \"sample_time\": " + boundary_detail::num(h) + ",\n" : "") +
                   "  \"plant\": {\n    \"type\": \"state_space\"" + st +
                   ",\n    \"A\": " + matrix_json(Ap) + ",\n    \"B\": " + matrix_json(Bp) +
                   ",\n    \"C\": " + matrix_json(Cp) +
                   "\n  },\n  \"controller\": {\n    \"type\": \"state_space\"" + st +
                   ",\n    \"A\": " + matrix_json(Ac) + ",\n    \"B\": " + matrix_json(Bc) +
                   ",\n    \"C\": " + matrix_json(Cc) + ",\n    \"D\": " + matrix_json(Dc) +
                   "\n  },\n  \"interconnection\": {\"feedback_sign\": 1}" +
                   (mode.discrete ? std::string("\n}\n")
                                  : std::string(",\n  \"discretization\": {\"plant\": "
                                                "\"zoh\", \"controller\": \"tustin\"}\n}\n"));
          out.push_back(std::move(b));
        }
  return out;
}

}  // namespace keel::test
