#include "synthesis/circle.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <boost/math/tools/minima.hpp>
#include <boost/numeric/odeint.hpp>

#include "base/error.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/nyquist.hpp"
#include "synthesis/simulation.hpp"
#include "synthesis/stability_radius.hpp"
#include "synthesis/stability_verdict.hpp"

namespace keel {

using cd = std::complex<double>;
using Eigen::Index;
using Eigen::MatrixXcd;
using Eigen::MatrixXd;

namespace {

// The remedy of a discrete nonlinear-loop run too long for the simulation bound: the longest
// t_end at the period h that fits, rounded down to 3 digits.
std::string nonlinear_run_remedy(double h) {
  const double longest = h * static_cast<double>(kMaxSimulationPoints - 1);
  const double scale = std::pow(10.0, std::floor(std::log10(longest)) - 2.0);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", std::floor(longest / scale * (1.0 + 1e-12)) * scale);
  return std::string("give --t-end of at most ") + buf +
         " s, or a larger sample time (--h, or the case file's sample_time)";
}

StateSpace scaled_controller(const StateSpace& K, double k) {
  return StateSpace(K.A(), K.B(), k * K.C(), k * K.D(), K.sample_time());
}

// Stability proved by keel's verdict (stability_verdict: rounding bounds, then exact): a pole that
// double precision puts just inside the boundary (an integrator at z = 1 computed at
// 1 - 1e-16, a double one at 1 +- 1e-8) is not stable, and the frequency sweeps below never
// evaluate a model at its pole on the boundary.
bool established_stable(const MatrixXd& A, double h) {
  return A.rows() == 0 || stability_verdict(A, h).verdict == StabilityVerdict::Stable;
}

bool strictly_stable(const StateSpace& s) {
  return s.order() == 0 || established_stable(s.A(), s.sample_time());
}

void check_sector(const Sector& s, const char* who) {
  if (!std::isfinite(s.lower) || !std::isfinite(s.upper) || !(s.lower < s.upper)) {
    throw InvalidArgument(std::string(who) + ": sector must satisfy k1 < k2 < inf, got [" +
                          std::to_string(s.lower) + ", " + std::to_string(s.upper) + "]");
  }
}

// Brent refinement of the local minima of g over the frequency samples w (sorted by position
// along the curve, not necessarily monotone): returns (min, argmin).
std::pair<double, double> refined_minimum(const std::vector<double>& w,
                                          const std::vector<double>& v,
                                          const std::function<double(double)>& g) {
  double best = std::numeric_limits<double>::infinity(), arg = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i] < best) best = v[i], arg = w[i];
  }
  for (std::size_t i = 1; i + 1 < v.size(); ++i) {
    if (!(v[i] <= v[i - 1] && v[i] <= v[i + 1])) continue;
    double a = std::min(w[i - 1], w[i + 1]), b = std::max(w[i - 1], w[i + 1]);
    if (!std::isfinite(a) || !std::isfinite(b) || !(b > a)) continue;
    boost::uintmax_t it = 100;
    const auto [x, fx] = boost::math::tools::brent_find_minima(g, a, b, 40, it);
    if (fx < best) best = fx, arg = x;
  }
  return {best, arg};
}

}  // namespace

CircleTestResult circle_test(const StateSpace& plant, const StateSpace& controller,
                             const Sector& sector) {
  (void)form_closed_loop(plant, controller);
  check_sector(sector, "circle_test");
  CircleTestResult out;
  const double k1 = sector.lower, delta = sector.upper - sector.lower, h = plant.sample_time();
  const ClosedLoop cl = form_closed_loop(plant, scaled_controller(controller, k1));
  const MatrixXd A = cl.A_cl();
  const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(A).eigenvalues();
  out.lower_gain_stable = established_stable(A, h);
  if (!out.lower_gain_stable) return out;
  // Z = I + delta G_T, G_T: e -> -v with u = e + k1 v (see the header).
  const Index np = plant.order(), nc = controller.order(), m = plant.inputs();
  MatrixXd B = MatrixXd::Zero(np + nc, m);
  B.topRows(np) = plant.B();
  MatrixXd C(m, np + nc);
  C << controller.D() * plant.C(), controller.C();
  C *= -delta;
  const StateSpace Z(A, B, C, MatrixXd::Identity(m, m), h);

  // Sweep of lambda_min of the Hermitian part.
  double best = std::numeric_limits<double>::infinity(), arg = 0.0;
  auto herm_min = [&](double w) {
    const MatrixXcd z = Z.frequency_response(w);
    const MatrixXcd He = 0.5 * (z + z.adjoint());
    return Eigen::SelfAdjointEigenSolver<MatrixXcd>(He, Eigen::EigenvaluesOnly).eigenvalues()(0);
  };
  const std::vector<double> grid = boundary_frequency_grid(ev, h, 400);
  std::vector<double> vals(grid.size());
  for (std::size_t i = 0; i < grid.size(); ++i) vals[i] = herm_min(grid[i]);
  std::tie(best, arg) = refined_minimum(grid, vals, herm_min);
  out.min_margin = best;
  out.min_frequency = arg;

  // Hamiltonian test on a continuous realization.
  MatrixXd Ac = A, Bc = B, Cc = C, Dc = MatrixXd::Identity(m, m);
  if (h > 0.0) {
    const Index n = A.rows();
    const Eigen::PartialPivLU<MatrixXd> lu(A + MatrixXd::Identity(n, n));
    const MatrixXd Ainv = lu.inverse();
    const double r2 = std::sqrt(2.0);
    Ac = (A - MatrixXd::Identity(n, n)) * Ainv;
    Bc = r2 * Ainv * B;
    Cc = r2 * C * Ainv;
    Dc = Dc - C * Ainv * B;
  }
  const MatrixXd R = Dc + Dc.transpose();
  const Eigen::LLT<MatrixXd> llt(R);
  if (llt.info() != Eigen::Success) return out;  // Z + Z^H not positive at w = inf / z = -1
  const Index n = Ac.rows();
  const MatrixXd RiC = llt.solve(Cc), RiBt = llt.solve(Bc.transpose());
  const MatrixXd AH = Ac - Bc * RiC;
  MatrixXd H(2 * n, 2 * n);
  H << AH, -Bc * RiBt, Cc.transpose() * RiC, -AH.transpose();
  const Eigen::VectorXcd hev = Eigen::EigenSolver<MatrixXd>(H, false).eigenvalues();
  const double tol = 100.0 * std::numeric_limits<double>::epsilon() * std::max(1.0, H.norm());
  out.hamiltonian_clear = true;
  for (Index k = 0; k < hev.size(); ++k) {
    if (std::abs(hev[k].real()) <= tol + 1e-8 * std::abs(hev[k])) out.hamiltonian_clear = false;
  }
  out.certified = out.hamiltonian_clear && out.min_margin > 0.0;
  return out;
}

CircleTestResult circle_test_siso(const StateSpace& plant, const StateSpace& controller,
                                  const Sector& sector) {
  (void)form_closed_loop(plant, controller);
  if (!plant.is_siso()) throw InvalidArgument("circle_test_siso: the loop is not SISO");
  check_sector(sector, "circle_test_siso");
  if (sector.lower < 0.0) throw InvalidArgument("circle_test_siso: k1 must be >= 0");
  CircleTestResult out;
  const double k1 = sector.lower, k2 = sector.upper;
  const ClosedLoop cl1 = form_closed_loop(plant, scaled_controller(controller, k1));
  out.lower_gain_stable = established_stable(cl1.A_cl(), cl1.sample_time);
  const double h = plant.sample_time();
  auto L_at = [&](double w) {
    const cd x = h > 0.0 ? std::exp(cd(0.0, w * h)) : cd(0.0, w);
    return loop_transfer(plant, controller, x)(0, 0);
  };
  std::vector<double> w, v;
  if (k1 > 0.0) {
    const double kc = 2.0 / (1.0 / k1 + 1.0 / k2), r = 0.5 * (1.0 / k1 - 1.0 / k2);
    const NyquistResult ny = generalized_nyquist(plant, scaled_controller(controller, kc));
    for (const NyquistSample& s : ny.samples) {
      if (s.on_indentation || !std::isfinite(s.frequency)) continue;
      w.push_back(s.frequency);
      v.push_back(std::abs(s.det) / kc - r);
    }
    const cd c(-1.0 / kc, 0.0);
    auto g = [&](double x) { return std::abs(L_at(std::abs(x)) - c) - r; };
    std::tie(out.min_margin, out.min_frequency) = refined_minimum(w, v, g);
    out.min_frequency = std::abs(out.min_frequency);
    out.certified = ny.reliable && ny.closed_loop_unstable == 0 && out.min_margin > 0.0;
  } else {
    if (!strictly_stable(plant) || !strictly_stable(controller)) return out;
    const NyquistResult ny = generalized_nyquist(plant, controller);
    for (const NyquistSample& s : ny.samples) {
      if (!std::isfinite(s.frequency)) continue;
      w.push_back(s.frequency);
      v.push_back((s.det - 1.0).real() + 1.0 / k2);
    }
    auto g = [&](double x) { return L_at(std::abs(x)).real() + 1.0 / k2; };
    std::tie(out.min_margin, out.min_frequency) = refined_minimum(w, v, g);
    out.min_frequency = std::abs(out.min_frequency);
    out.certified = out.min_margin > 0.0;
  }
  return out;
}

LargestSector largest_certified_sector(const StateSpace& plant, const StateSpace& controller,
                                       SectorFamily family, bool mimo, double tolerance) {
  if (!(tolerance > 0.0 && tolerance < 0.1)) {
    throw InvalidArgument("largest_certified_sector: tolerance must be in (0, 0.1)");
  }
  LargestSector out;
  auto test = [&](Sector s) {
    ++out.iterations;
    return mimo ? circle_test(plant, controller, s).certified
                : circle_test_siso(plant, controller, s).certified;
  };
  if (family == SectorFamily::AroundNominal) {
    auto sec = [](double e) { return Sector{1.0 - e, 1.0 + e}; };
    double lo = tolerance, hi = 1.0;
    if (!test(sec(lo))) return out;
    while (hi - lo > tolerance * hi) {
      const double mid = 0.5 * (lo + hi);
      (test(sec(mid)) ? lo : hi) = mid;
    }
    out.exists = true;
    out.parameter = lo;
    out.sector = sec(lo);
    return out;
  }
  auto sec = [](double k) { return Sector{0.0, k}; };
  const double kmax = 1e8;
  double lo = 1.0, hi = 1.0;
  if (test(sec(1.0))) {
    while (hi < kmax && test(sec(hi * 4.0))) hi *= 4.0;
    if (hi >= kmax) {
      out.exists = true;
      out.parameter = std::numeric_limits<double>::infinity();
      out.sector = Sector{0.0, out.parameter};
      return out;
    }
    lo = hi;
    hi *= 4.0;
  } else {
    while (lo > 1e-8 && !test(sec(lo * 0.25))) lo *= 0.25;
    if (lo <= 1e-8) return out;
    hi = lo;
    lo *= 0.25;
  }
  while (hi - lo > tolerance * hi) {
    const double mid = std::sqrt(lo * hi);
    (test(sec(mid)) ? lo : hi) = mid;
  }
  out.exists = true;
  out.parameter = lo;
  out.sector = sec(lo);
  return out;
}

void check_nonlinear_run_length(double t_end, double sample_time) {
  if (!(t_end > 0.0) || !std::isfinite(t_end)) {
    throw InvalidArgument("--t-end: " + std::to_string(t_end) + ", expected a finite time > 0 s");
  }
  if (sample_time > 0.0) {  // t_end / h steps of the recurrence, bounded before the first
    (void)simulation_samples(t_end, sample_time, "--t-end: the simulation",
                             nonlinear_run_remedy(sample_time));
  }
}

NonlinearLoopSimulation simulate_nonlinear_loop(const StateSpace& plant,
                                                const StateSpace& controller,
                                                const InputNonlinearity& phi,
                                                const Eigen::VectorXd& x0, double t_end,
                                                int points) {
  (void)form_closed_loop(plant, controller);
  const Index np = plant.order(), nc = controller.order(), n = np + nc;
  if (x0.size() != n) {
    throw InvalidArgument("simulate_nonlinear_loop: x0 has " + std::to_string(x0.size()) +
                          " entries, expected " + std::to_string(n));
  }
  if (!(t_end > 0.0) || !std::isfinite(t_end) || points < 2 || !phi) {
    throw InvalidArgument("simulate_nonlinear_loop: need t_end > 0, points >= 2 and a phi");
  }
  if (points > kMaxSimulationPoints) {
    throw InvalidArgument("simulate_nonlinear_loop: " + std::to_string(points) +
                          " output points, above the bound of " +
                          std::to_string(kMaxSimulationPoints));
  }
  check_nonlinear_run_length(t_end, plant.sample_time());
  const MatrixXd DcCp = controller.D() * plant.C(), BcCp = controller.B() * plant.C();
  auto step_map = [&](const Eigen::VectorXd& x, double t, Eigen::VectorXd& dx) {
    const Eigen::VectorXd xp = x.head(np), xc = x.tail(nc);
    const Eigen::VectorXd v = DcCp * xp + controller.C() * xc;
    const Eigen::VectorXd u = phi(v, t);
    dx.resize(n);
    dx.head(np) = plant.A() * xp + plant.B() * u;
    dx.tail(nc) = controller.A() * xc + BcCp * xp;
  };
  NonlinearLoopSimulation out;
  const double n0 = x0.norm();
  const double limit = 1e6 * std::max(n0, 1e-300);
  std::vector<double> times(static_cast<std::size_t>(points));
  for (int i = 0; i < points; ++i) times[static_cast<std::size_t>(i)] = t_end * i / (points - 1);
  if (plant.is_discrete()) {
    const double h = plant.sample_time();
    Eigen::VectorXd x = x0, next;
    long k = 0;
    for (double T : times) {
      while (k * h < T - 1e-12 * h && !out.diverged) {
        step_map(x, k * h, next);
        x = next;
        ++k;
        out.diverged = !(x.norm() <= limit);
      }
      out.t.push_back(T);
      out.state_norm.push_back(x.norm());
      if (out.diverged) break;
    }
  } else {
    // Integrated in the scaled time tau = t / t_end in [0, 1], dx/dtau = t_end f(x, tau t_end):
    // the same ODE and, the step control being invariant under the scaling (its error norm has
    // dt |dx/dt| = dtau |dx/dtau|), the same steps. Odeint's integrate_times compares times with
    // an absolute tolerance of machine epsilon, so output times closer than 2.2e-16 s (t_end
    // below about 1e-13 s) were all "reached" right after initialize and interpolated from the
    // dense-output stepper's still empty buffers: SIGSEGV. In tau they are 1 / (points - 1)
    // apart.
    namespace ode = boost::numeric::odeint;
    using State = std::vector<double>;
    auto rhs = [&](const State& s, State& ds, double tau) {
      const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(s.data(), n);
      Eigen::VectorXd dx;
      step_map(x, tau * t_end, dx);
      dx *= t_end;
      ds.assign(dx.data(), dx.data() + n);
    };
    std::vector<double> taus(static_cast<std::size_t>(points));
    for (int i = 0; i < points; ++i) {
      taus[static_cast<std::size_t>(i)] = static_cast<double>(i) / (points - 1);
    }
    State s(x0.data(), x0.data() + n);
    auto stepper = ode::make_dense_output(1e-10, 1e-10, ode::runge_kutta_dopri5<State>());
    struct Diverged {};
    try {
      ode::integrate_times(stepper, rhs, s, taus.begin(), taus.end(), 1.0 / (points - 1),
                           [&](const State& st, double tau) {
                             const double nr =
                                 Eigen::Map<const Eigen::VectorXd>(st.data(), n).norm();
                             out.t.push_back(tau * t_end);
                             out.state_norm.push_back(nr);
                             if (!(nr <= limit)) throw Diverged{};
                           });
    } catch (const Diverged&) {
      out.diverged = true;
    }
  }
  out.final_ratio = out.state_norm.back() / std::max(n0, 1e-300);
  return out;
}

}  // namespace keel
