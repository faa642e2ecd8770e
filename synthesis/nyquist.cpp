#include "synthesis/nyquist.hpp"
#include "base/numbers.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include <boost/math/tools/roots.hpp>

#include "base/error.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/stability_radius.hpp"
#include "synthesis/stability_verdict.hpp"

namespace keel {

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;

namespace {

// Smallest indentation radius, in s, around a discrete open-loop pole on the unit circle (see
// make_contour).
constexpr double kMinDiscreteIndent = 1e-9;

// The Nyquist contour in the variable s of the continuous-time picture: the imaginary axis
// (discrete loops: the image of the unit circle under s = (z - 1)/(z + 1)), with the open-loop
// poles on it and the frequency scale w_s.
struct Contour {
  double h = 0.0;
  double ws = 1.0;
  int unstable = 0;
  int boundary = 0;
  struct Indent {
    double nu;      // s = j nu
    double radius;  // in s
  };
  std::vector<Indent> indents;   // sorted by nu
  std::vector<double> features;  // nu >= 0 of interest (|Im p|, |p|)

  // Point at which the systems are evaluated for the contour point s.
  cd x_of(cd s) const { return h > 0.0 ? (1.0 + s) / (1.0 - s) : s; }
  // Frequency (rad/s) of the boundary point s = j nu.
  double w_of(double nu) const { return h > 0.0 ? 2.0 * std::atan(nu) / h : nu; }
  double nu_of(double w) const { return h > 0.0 ? std::tan(0.5 * w * h) : w; }
};

Contour make_contour(const StateSpace& plant, const StateSpace& controller,
                     const NyquistOptions& options) {
  Contour c;
  c.h = plant.sample_time();
  Eigen::VectorXcd z(plant.order() + controller.order());
  z << plant.poles(), controller.poles();
  const double tol =
      1e-10 * std::max({1.0, plant.A().norm(), controller.order() ? controller.A().norm() : 0.0});
  std::vector<cd> s(z.size());
  for (Index k = 0; k < z.size(); ++k) {
    if (c.h > 0.0) {
      if (std::abs(z[k] + 1.0) <= tol) {
        throw NumericalError(
            "generalized_nyquist: discrete open-loop pole at z = -1 (not supported)");
      }
      s[k] = (z[k] - 1.0) / (z[k] + 1.0);
    } else {
      s[k] = z[k];
    }
    const bool on =
        c.h > 0.0 ? std::abs(std::abs(z[k]) - 1.0) <= tol : std::abs(z[k].real()) <= tol;
    const bool out = c.h > 0.0 ? std::abs(z[k]) > 1.0 + tol : z[k].real() > tol;
    if (on) ++c.boundary;
    if (out) ++c.unstable;
  }
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (const cd& p : s) {
    const double a = std::abs(p);
    if (a > 1e-12) lo = std::min(lo, a), hi = std::max(hi, a);
    if (a > 1e-12) c.features.push_back(a);
    if (std::abs(p.imag()) > 1e-12) c.features.push_back(std::abs(p.imag()));
  }
  if (hi > 0.0) c.ws = std::sqrt(lo * hi);
  // Boundary poles, clustered.
  std::vector<double> nus;
  for (Index k = 0; k < z.size(); ++k) {
    const bool on =
        c.h > 0.0 ? std::abs(std::abs(z[k]) - 1.0) <= tol : std::abs(z[k].real()) <= tol;
    if (on) nus.push_back(s[k].imag());
  }
  std::sort(nus.begin(), nus.end());
  for (double nu : nus) {
    if (!c.indents.empty() &&
        std::abs(nu - c.indents.back().nu) <= 1e-8 * std::max(1.0, std::abs(nu))) {
      continue;
    }
    double r = options.indentation * std::max(std::abs(nu), c.ws);
    // Discrete loops: the contour point z = (1 + s)/(1 - s) is formed in double precision, and
    // an indentation of radius r in s keeps z about 2 r / (1 + nu^2) from the pole, so zI - A
    // has rcond of order r there: below kMinDiscreteIndent the evaluation at the indentation (and
    // on the axis next to it) has no correct digit left ("numerically a pole"). Such a pole is
    // indented at that radius, which must then still leave out every other open-loop pole.
    const double floor_r = c.h > 0.0 ? kMinDiscreteIndent * (1.0 + nu * nu) : 0.0;
    r = std::max(r, floor_r);
    for (const cd& p : s) {
      const double d = std::abs(p - cd(0.0, nu));
      if (d > 1e-8 * std::max(1.0, std::abs(nu))) r = std::min(r, 0.1 * d);
    }
    if (r < floor_r) {
      const cd zc = c.x_of(cd(0.0, nu));
      throw NumericalError(
          "nyquist: the discrete loop has open-loop poles within " +
          std::to_string(10.0 * floor_r) + " of its pole at z = (" + std::to_string(zc.real()) +
          ", " + std::to_string(zc.imag()) +
          ") on the unit circle, too close to indent around in double precision (at a small "
          "sample time the poles cluster at z = 1: sample the loop at a larger h)");
    }
    c.indents.push_back({nu, r});
  }
  return c;
}

double wrapped_step(cd a, cd b) {
  if (a == 0.0 || b == 0.0) return kPi;
  return std::arg(b / a);
}

// Adaptive sampling of f on a parameter interval: appends (u, f(u)) for every sample after the
// first, bisecting where the phase or modulus changes too much.
struct Sampler {
  std::function<cd(double)> f;
  double max_phase, max_log;
  long max_points;
  long count = 0;
  void refine(double ua, cd fa, double ub, cd fb, int depth,
              std::vector<std::pair<double, cd>>& out) {
    const double step = std::abs(wrapped_step(fa, fb));
    const double ma = std::abs(fa), mb = std::abs(fb);
    const bool big_mod = ma > 0.0 && mb > 0.0 && std::abs(std::log(mb / ma)) > max_log;
    const double width = ub - ua;
    if ((step > max_phase || big_mod) && depth < 60 &&
        width > 1e-15 * std::max(1.0, std::abs(ua))) {
      if (++count > max_points) {
        throw NumericalError("generalized_nyquist: more than max_points contour samples");
      }
      const double um = 0.5 * (ua + ub);
      const cd fm = f(um);
      refine(ua, fa, um, fm, depth + 1, out);
      refine(um, fm, ub, fb, depth + 1, out);
      return;
    }
    out.emplace_back(ub, fb);
  }
  std::vector<std::pair<double, cd>> run(std::vector<double> u) {
    std::sort(u.begin(), u.end());
    u.erase(std::unique(u.begin(), u.end()), u.end());
    std::vector<std::pair<double, cd>> out;
    cd fa = f(u[0]);
    out.emplace_back(u[0], fa);
    for (std::size_t i = 1; i < u.size(); ++i) {
      const cd fb = f(u[i]);
      refine(u[i - 1], fa, u[i], fb, 0, out);
      fa = fb;
    }
    count += static_cast<long>(u.size());
    return out;
  }
};

// Axis pieces (in the parameter t, nu = ws tan t) between the indentations, for t in [t0, t1].
struct Piece {
  double ta, tb;
};
std::vector<Piece> axis_pieces(const Contour& c, double t0, double t1) {
  std::vector<Piece> out;
  double ta = t0;
  for (const Contour::Indent& in : c.indents) {
    const double a = std::atan((in.nu - in.radius) / c.ws),
                 b = std::atan((in.nu + in.radius) / c.ws);
    if (b <= t0 || a >= t1) continue;
    if (a > ta) out.push_back({ta, a});
    ta = std::max(ta, b);
  }
  if (t1 > ta) out.push_back({ta, t1});
  return out;
}

std::vector<double> initial_grid(const Contour& c, double ta, double tb, int n_total) {
  std::vector<double> u{ta, tb};
  const int n = std::max(4, static_cast<int>(n_total * (tb - ta) / kPi));
  for (int i = 1; i < n; ++i) u.push_back(ta + (tb - ta) * i / n);
  for (double f : c.features) {
    for (double sgn : {-1.0, 1.0}) {
      const double t = std::atan(sgn * f / c.ws);
      if (t > ta && t < tb) u.push_back(t);
    }
  }
  return u;
}

cd det_return_difference(const StateSpace& plant, const StateSpace& controller, cd x) {
  const MatrixXcd L = loop_transfer(plant, controller, x);
  MatrixXcd M = L;
  M.diagonal().array() += 1.0;
  return M.rows() == 1 ? M(0, 0) : M.partialPivLu().determinant();
}

// keel's verdict (stability_verdict): the margins are given only for a loop proved stable.
bool closed_loop_stable(const StateSpace& plant, const StateSpace& controller) {
  return stability_verdict(form_closed_loop(plant, controller)).verdict == StabilityVerdict::Stable;
}

// Margins of a scalar loop l(nu) on the positive boundary.
LoopMargins scalar_margins(const Contour& c, const std::function<cd(double)>& l_of_nu,
                           bool stable) {
  LoopMargins m;
  m.closed_loop_stable = stable;
  if (!stable) {
    m.gain_increase = 0.0;
    m.phase = 0.0;
    return m;
  }
  std::vector<double> critical_k, critical_w;
  auto add_crossing = [&](double nu, cd l) {
    if (!(l.real() < 0.0)) return;
    const double k = -1.0 / l.real();
    critical_k.push_back(k);
    critical_w.push_back(c.w_of(nu));
    m.phase_crossovers.push_back(c.w_of(nu));
  };
  // Endpoints w = 0 and (discrete) the Nyquist frequency, where l is real.
  bool pole_at_zero = false;
  for (const auto& in : c.indents) pole_at_zero |= std::abs(in.nu) <= in.radius;
  if (!pole_at_zero) add_crossing(0.0, l_of_nu(0.0));
  if (c.h > 0.0) {
    const cd l = l_of_nu(std::numeric_limits<double>::infinity());
    add_crossing(std::numeric_limits<double>::infinity(), l);
  }
  Sampler sampler{[&](double t) { return l_of_nu(c.ws * std::tan(t)); }, 0.1, 0.2, 400000};
  const double t_end = 0.5 * kPi * (1.0 - 1e-12);
  for (const Piece& p : axis_pieces(c, 1e-9, t_end)) {
    const auto samples = sampler.run(initial_grid(c, p.ta, p.tb, 2000));
    for (std::size_t i = 1; i < samples.size(); ++i) {
      const auto& [ta, la] = samples[i - 1];
      const auto& [tb, lb] = samples[i];
      // Real-axis crossing: Im l changes sign.
      if (la.imag() * lb.imag() < 0.0) {
        auto g = [&](double t) { return l_of_nu(c.ws * std::tan(t)).imag(); };
        boost::uintmax_t it = 100;
        const auto r = boost::math::tools::toms748_solve(
            g, ta, tb, la.imag(), lb.imag(), boost::math::tools::eps_tolerance<double>(50), it);
        const double t = 0.5 * (r.first + r.second);
        const cd l = l_of_nu(c.ws * std::tan(t));
        if (std::abs(l.imag()) <= 1e-6 * std::abs(l)) add_crossing(c.ws * std::tan(t), l);
      }
      // Gain crossover: |l| - 1 changes sign.
      const double ga = std::abs(la) - 1.0, gb = std::abs(lb) - 1.0;
      if (ga * gb < 0.0) {
        auto g = [&](double t) { return std::abs(l_of_nu(c.ws * std::tan(t))) - 1.0; };
        boost::uintmax_t it = 100;
        const auto r = boost::math::tools::toms748_solve(
            g, ta, tb, ga, gb, boost::math::tools::eps_tolerance<double>(50), it);
        const double t = 0.5 * (r.first + r.second);
        const double nu = c.ws * std::tan(t);
        const cd l = l_of_nu(nu);
        const double pm = kPi - std::abs(std::arg(l));
        m.gain_crossovers.push_back(c.w_of(nu));
        if (pm < m.phase) m.phase = pm, m.phase_frequency = c.w_of(nu);
      }
    }
  }
  for (std::size_t i = 0; i < critical_k.size(); ++i) {
    const double k = critical_k[i];
    if (k > 1.0 && k < m.gain_increase)
      m.gain_increase = k, m.gain_increase_frequency = critical_w[i];
    if (k < 1.0 && k > m.gain_decrease)
      m.gain_decrease = k, m.gain_decrease_frequency = critical_w[i];
  }
  std::sort(m.phase_crossovers.begin(), m.phase_crossovers.end());
  std::sort(m.gain_crossovers.begin(), m.gain_crossovers.end());
  return m;
}

// Point of evaluation for a boundary frequency parameter nu (inf: s = inf).
cd boundary_x(const Contour& c, double nu) {
  if (std::isinf(nu)) return cd(-1.0, 0.0);  // discrete only: z = -1
  return c.x_of(cd(0.0, nu));
}

}  // namespace

Eigen::MatrixXcd loop_transfer(const StateSpace& plant, const StateSpace& controller, cd x) {
  return -(controller.evaluate(x) * plant.evaluate(x));
}

NyquistResult generalized_nyquist(const StateSpace& plant, const StateSpace& controller,
                                  const NyquistOptions& options) {
  (void)form_closed_loop(plant, controller);  // validates sizes, D_p = 0, sample times
  if (options.initial_points < 10 || !(options.max_phase_step > 0.0) ||
      !(options.indentation > 0.0)) {
    throw InvalidArgument("generalized_nyquist: options out of range");
  }
  const Contour c = make_contour(plant, controller, options);
  NyquistResult out;
  out.open_loop_unstable = c.unstable;
  out.open_loop_boundary = c.boundary;
  // det(I + L) at s = +-j inf (continuous: I - D_c D_p = I; discrete: z = -1).
  const cd f_inf = c.h > 0.0 ? det_return_difference(plant, controller, cd(-1.0, 0.0)) : cd(1.0);
  auto on_axis = [&](double t) {
    if (std::abs(t) >= 0.5 * kPi) return f_inf;
    return det_return_difference(plant, controller, c.x_of(cd(0.0, c.ws * std::tan(t))));
  };
  Sampler axis{on_axis, options.max_phase_step, options.max_log_modulus_step, options.max_points};
  auto push = [&](const std::vector<std::pair<double, cd>>& s, bool indentation, double nu_center,
                  bool skip_first) {
    for (std::size_t i = skip_first ? 1 : 0; i < s.size(); ++i) {
      const double nu =
          indentation ? nu_center
                      : (std::abs(s[i].first) >= 0.5 * kPi
                             ? std::copysign(std::numeric_limits<double>::infinity(), s[i].first)
                             : c.ws * std::tan(s[i].first));
      out.samples.push_back({c.w_of(nu), indentation, s[i].second});
    }
  };
  const std::vector<Piece> pieces = axis_pieces(c, -0.5 * kPi, 0.5 * kPi);
  // Walk: piece, indentation, piece, ... (indentations in order of nu).
  std::size_t next_indent = 0;
  for (std::size_t p = 0; p < pieces.size() || next_indent < c.indents.size();) {
    const double t_piece = p < pieces.size() ? pieces[p].ta : 1e300;
    const double t_indent =
        next_indent < c.indents.size()
            ? std::atan((c.indents[next_indent].nu - c.indents[next_indent].radius) / c.ws)
            : 1e300;
    if (t_piece <= t_indent) {
      push(axis.run(initial_grid(c, pieces[p].ta, pieces[p].tb, options.initial_points)), false,
           0.0, !out.samples.empty());
      ++p;
    } else {
      const Contour::Indent in = c.indents[next_indent++];
      auto on_arc = [&](double phi) {
        const cd s = cd(0.0, in.nu) + in.radius * std::exp(cd(0.0, phi));
        return det_return_difference(plant, controller, c.x_of(s));
      };
      Sampler arc{on_arc, options.max_phase_step, options.max_log_modulus_step, options.max_points};
      std::vector<double> u;
      for (int i = 0; i <= 32; ++i) u.push_back(-0.5 * kPi + kPi * i / 32.0);
      push(arc.run(u), true, in.nu, !out.samples.empty());
      axis.count += arc.count;
    }
  }
  double total = 0.0;
  for (std::size_t i = 0; i < out.samples.size(); ++i) {
    const cd f = out.samples[i].det;
    if (std::abs(f) < out.min_abs_det) {
      out.min_abs_det = std::abs(f);
      out.min_abs_det_frequency = out.samples[i].frequency;
    }
    if (i == 0) continue;
    const double step = wrapped_step(out.samples[i - 1].det, f);
    out.max_phase_step = std::max(out.max_phase_step, std::abs(step));
    total += step;
  }
  out.winding = -total / (2.0 * kPi);
  out.clockwise_encirclements = static_cast<int>(std::lround(out.winding));
  out.closed_loop_unstable = out.open_loop_unstable + out.clockwise_encirclements;
  out.reliable = std::abs(out.winding - out.clockwise_encirclements) < 0.05 &&
                 out.max_phase_step < 0.5 * kPi && out.min_abs_det > 0.0;
  return out;
}

Eigen::MatrixXcd eigenloci(const StateSpace& plant, const StateSpace& controller,
                           const std::vector<double>& frequencies) {
  (void)form_closed_loop(plant, controller);
  const Index m = plant.inputs();
  MatrixXcd out(m, static_cast<Index>(frequencies.size()));
  for (std::size_t k = 0; k < frequencies.size(); ++k) {
    const double w = frequencies[k];
    const cd x = plant.is_discrete() ? std::exp(cd(0.0, w * plant.sample_time())) : cd(0.0, w);
    const MatrixXcd L = loop_transfer(plant, controller, x);
    out.col(static_cast<Index>(k)) =
        m == 1 ? Eigen::VectorXcd(L.col(0))
               : Eigen::VectorXcd(Eigen::ComplexEigenSolver<MatrixXcd>(L, false).eigenvalues());
  }
  return out;
}

LoopMargins siso_margins(const StateSpace& plant, const StateSpace& controller) {
  (void)form_closed_loop(plant, controller);
  if (!plant.is_siso()) throw InvalidArgument("siso_margins: the plant is not SISO");
  const Contour c = make_contour(plant, controller, NyquistOptions{});
  return scalar_margins(
      c, [&](double nu) { return loop_transfer(plant, controller, boundary_x(c, nu))(0, 0); },
      closed_loop_stable(plant, controller));
}

std::vector<LoopMargins> loop_at_a_time_margins(const StateSpace& plant,
                                                const StateSpace& controller) {
  (void)form_closed_loop(plant, controller);
  const Contour c = make_contour(plant, controller, NyquistOptions{});
  const bool stable = closed_loop_stable(plant, controller);
  const Index m = plant.inputs();
  std::vector<LoopMargins> out;
  for (Index i = 0; i < m; ++i) {
    out.push_back(scalar_margins(
        c,
        [&](double nu) {
          MatrixXcd M = loop_transfer(plant, controller, boundary_x(c, nu));
          M.diagonal().array() += 1.0;
          const cd sii = M.partialPivLu().inverse()(i, i);
          return 1.0 / sii - 1.0;
        },
        stable));
  }
  return out;
}

StateSpace input_sensitivity(const StateSpace& plant, const StateSpace& controller) {
  const ClosedLoop cl = form_closed_loop(plant, controller);
  const Index np = plant.order(), nc = controller.order(), m = plant.inputs();
  MatrixXd B = MatrixXd::Zero(np + nc, m);
  B.topRows(np) = plant.B();
  MatrixXd C(m, np + nc);
  C << controller.D() * plant.C(), controller.C();
  return StateSpace(cl.A_cl(), B, C, MatrixXd::Identity(m, m), cl.sample_time);
}

DiskMargins disk_margins(const StateSpace& plant, const StateSpace& controller) {
  DiskMargins out;
  const StateSpace S = input_sensitivity(plant, controller);
  if (!S.is_stable()) return out;
  const StateSpace S_half(S.A(), S.B(), S.C(), 0.5 * S.D(), S.sample_time());
  const HinfNorm a = hinf_norm(S_half);
  out.alpha = 1.0 / a.norm;
  out.alpha_frequency = a.frequency;
  if (out.alpha < 2.0) {
    out.gain_low = (2.0 - out.alpha) / (2.0 + out.alpha);
    out.gain_high = (2.0 + out.alpha) / (2.0 - out.alpha);
  } else {
    out.gain_low = 0.0;
    out.gain_high = std::numeric_limits<double>::infinity();
  }
  out.phase = 2.0 * std::atan(0.5 * out.alpha);
  const HinfNorm s = hinf_norm(S);
  out.return_difference = 1.0 / s.norm;
  out.return_difference_frequency = s.frequency;
  return out;
}

}  // namespace keel
