#include "studies/quadrotor_envelope.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <iomanip>
#include <limits>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/error.hpp"
#include "models/quadrotor_envelope.hpp"
#include "studies/gnuplot.hpp"
#include "studies/json_util.hpp"

namespace keel::studies {

namespace {

using models::EnvelopePoint;
using models::EnvelopeSweep;
using models::QuadrotorState;
using models::TrajectoryMetrics;

// A number for the Markdown tables: "inf"/"never" spelled out, otherwise 4 significant digits.
std::string envelope_num(double x, int digits = 4) {
  if (std::isnan(x)) return "never";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  std::ostringstream os;
  os << std::setprecision(digits) << x;
  return os.str();
}

// Eigenvalues as "a", "a+-bj" (one entry per conjugate pair), sorted by real part.
std::string poles_text(const Eigen::VectorXcd& ev) {
  std::vector<std::complex<double>> v(ev.data(), ev.data() + ev.size());
  std::sort(v.begin(), v.end(), [](auto a, auto b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  std::ostringstream os;
  os << std::setprecision(3);
  bool first = true;
  for (const std::complex<double>& l : v) {
    const bool real = std::abs(l.imag()) <= 1e-9 * std::max(1.0, std::abs(l));
    if (!real && l.imag() < 0) continue;
    if (!first) os << ", ";
    first = false;
    os << l.real();
    if (!real) os << "+-" << l.imag() << "j";
  }
  return os.str();
}

// Rounding-level values (|x| <= tiny) shown as 0 in the Markdown (the CSVs keep them).
double snap(double x, double tiny) {
  return std::abs(x) <= tiny ? 0.0 : x;
}

double relative_gain_change(const Eigen::MatrixXd& K, const Eigen::MatrixXd& K_hover) {
  return (K - K_hover).norm() / K_hover.norm();
}

double min_channel_pm(const models::LoopMargins& m) {
  double pm = std::numeric_limits<double>::infinity();
  for (const auto& c : m.channels) pm = std::min(pm, c.phase_margin_deg);
  return pm;
}

std::string envelope_csv(const EnvelopeSweep& s) {
  std::ostringstream os;
  os << "axis,state,value";
  for (const char* c : models::kCouplingNames) os << "," << c;
  os << ",open_loop_abscissa,closed_loop_abscissa,min_damping,alpha,alpha_frequency,"
        "alpha_weighted,gain_margin_low,gain_margin_high,phase_margin_deg,alpha_u2,alpha_u3,"
        "alpha_u4,pm_u2_deg,pm_u3_deg,pm_u4_deg,dK_rel,care_relative_residual,"
        "hover_gain_abscissa,hover_gain_alpha,hover_gain_alpha_weighted,hover_gain_min_pm_deg";
  for (int i = 1; i <= 3; ++i) {
    for (int j = 1; j <= 6; ++j) os << ",K" << i << j;
  }
  for (int k = 1; k <= 6; ++k) os << ",eig" << k << "_re,eig" << k << "_im";
  os << "\n" << std::setprecision(10);
  for (const auto& axis : s.axes) {
    for (const EnvelopePoint& pt : axis) {
      const models::LoopMargins& m = pt.margins;
      os << pt.axis << "," << models::kRotationalNames[static_cast<std::size_t>(pt.axis)] << ","
         << pt.value;
      for (double c : pt.coupling) os << "," << c;
      os << "," << pt.open_loop_abscissa << "," << pt.spectral_abscissa << "," << pt.min_damping
         << "," << m.alpha << "," << m.alpha_frequency << "," << m.alpha_weighted << ","
         << m.gain_margin_low << "," << m.gain_margin_high << "," << m.phase_margin_deg;
      for (const auto& c : m.channels) os << "," << c.alpha;
      for (const auto& c : m.channels) os << "," << c.phase_margin_deg;
      os << "," << relative_gain_change(pt.lqr.K, s.hover.K) << "," << pt.lqr.relative_residual;
      os << "," << pt.hover_gain_abscissa << "," << pt.hover_gain_margins.alpha << ","
         << pt.hover_gain_margins.alpha_weighted << "," << min_channel_pm(pt.hover_gain_margins);
      for (Eigen::Index i = 0; i < 3; ++i) {
        for (Eigen::Index j = 0; j < 6; ++j) os << "," << pt.lqr.K(i, j);
      }
      for (Eigen::Index k = 0; k < pt.lqr.closed_loop_eigenvalues.size(); ++k) {
        os << "," << pt.lqr.closed_loop_eigenvalues[k].real() << ","
           << pt.lqr.closed_loop_eigenvalues[k].imag();
      }
      os << "\n";
    }
  }
  return os.str();
}

struct EnvelopeRun {
  std::string initial_condition;
  double attitude = 0.0, rate = 0.0;
  std::string controller;
  bool saturated = false;
  TrajectoryMetrics metrics;
};

void axis_table(std::ostringstream& md, const EnvelopeSweep& s, int axis) {
  const auto& pts = s.axes[static_cast<std::size_t>(axis)];
  std::vector<std::size_t> active;
  for (std::size_t c = 0; c < 6; ++c) {
    for (const EnvelopePoint& pt : pts) {
      if (pt.coupling[c] != 0.0) {
        active.push_back(c);
        break;
      }
    }
  }
  const bool rate = models::is_rate_axis(axis);
  md << "### " << models::kRotationalNames[static_cast<std::size_t>(axis)] << " ("
     << (rate ? "rad/s" : "rad") << ")\n\n";
  if (active.empty()) {
    md << "All six coupling terms are 0 at every point: the angles do not enter the "
          "rotational equations (the Euler rates stand for the body rates, seed eq. 5), so the "
          "linearization, the LQR and its margins are those of hover at every point.\n\n";
  }
  md << "| value |";
  for (std::size_t c : active) md << " " << models::kCouplingNames[c] << " |";
  md << " open-loop abscissa | closed-loop poles | abscissa | min damping | alpha (at w rad/s) | "
        "guaranteed GM | guaranteed PM (deg) | single-loop PM u2/u3/u4 (deg) | "
        "\\|K - K_hover\\|/\\|K_hover\\| | K_hover here: abscissa / alpha / single-loop PM "
        "|\n|---|";
  for (std::size_t k = 0; k < active.size(); ++k) md << "---|";
  md << "---|---|---|---|---|---|---|---|---|---|\n";
  for (const EnvelopePoint& pt : pts) {
    const models::LoopMargins& m = pt.margins;
    md << "| " << envelope_num(pt.value) << " |";
    for (std::size_t c : active) md << " " << envelope_num(pt.coupling[c]) << " |";
    md << " " << envelope_num(pt.open_loop_abscissa) << " | "
       << poles_text(pt.lqr.closed_loop_eigenvalues) << " | " << envelope_num(pt.spectral_abscissa)
       << " | " << envelope_num(pt.min_damping, 3) << " | " << envelope_num(m.alpha) << " ("
       << envelope_num(m.alpha_frequency, 3) << ") | [" << envelope_num(m.gain_margin_low, 3)
       << ", " << envelope_num(m.gain_margin_high, 3) << "] | "
       << envelope_num(m.phase_margin_deg, 3) << " | ";
    for (std::size_t c = 0; c < m.channels.size(); ++c) {
      md << (c ? "/" : "") << envelope_num(m.channels[c].phase_margin_deg, 3);
    }
    md << " | " << envelope_num(relative_gain_change(pt.lqr.K, s.hover.K), 3) << " | "
       << envelope_num(pt.hover_gain_abscissa) << " / " << envelope_num(pt.hover_gain_margins.alpha)
       << " / " << envelope_num(min_channel_pm(pt.hover_gain_margins), 3) << " |\n";
  }
  md << "\n";
}

}  // namespace

std::map<std::string, std::string> quadrotor_envelope_report(
    const QuadrotorEnvelopeReportOptions& o) {
  if (!(o.t_end > 0.0) || !std::isfinite(o.t_end) || o.t_end > 1e4) {
    std::ostringstream msg;
    msg << "--t-end: " << o.t_end << " s, expected 0 < t_end <= 1e4";
    throw InvalidArgument(msg.str());
  }
  if (!(o.max_omega >= 0.0) || !std::isfinite(o.max_omega)) {
    std::ostringstream msg;
    msg << "--max-omega: " << o.max_omega << " rad/s, expected >= 0 (0 = no saturated runs)";
    throw InvalidArgument(msg.str());
  }
  if (!std::isfinite(o.attitude) || !std::isfinite(o.rate) || std::abs(o.attitude) > 3.0 ||
      std::abs(o.rate) > 10.0) {
    std::ostringstream msg;
    msg << "--attitude " << o.attitude << " rad / --rate " << o.rate
        << " rad/s: expected |attitude| <= 3 rad and |rate| <= 10 rad/s";
    throw InvalidArgument(msg.str());
  }
  if (o.points < 3 || o.points % 2 == 0 || o.points > 201) {
    std::ostringstream msg;
    msg << "--points: " << o.points << ", expected an odd number in [3, 201]";
    throw InvalidArgument(msg.str());
  }
  const models::QuadrotorParameters p;
  models::EnvelopeOptions eo;
  eo.points = o.points;
  const EnvelopeSweep sweep = models::sweep_quadrotor_envelope(p, eo);
  const models::GainSchedule schedule = models::make_gain_schedule(sweep);
  const models::QuadrotorInput u_hover = models::hover_input(p);

  // The three controllers.
  const models::QuadrotorGainFunction hover_gain = [&](const QuadrotorState&) {
    return sweep.hover.K;
  };
  const models::QuadrotorGainFunction scheduled_gain = [&](const QuadrotorState& X) {
    return schedule.gain(X);
  };
  const models::QuadrotorGainFunction pointwise_gain = [&](const QuadrotorState& X) {
    return lqr(models::rotational_subsystem(models::linearize_quadrotor(X, u_hover, p)), eo.Q, eo.R)
        .K;
  };
  struct Controller {
    const char* name;
    const models::QuadrotorGainFunction* gain;
  };
  const std::vector<Controller> controllers{{"hover LQR", &hover_gain},
                                            {"scheduled", &scheduled_gain},
                                            {"pointwise LQR", &pointwise_gain}};
  struct Ic {
    std::string name;
    double attitude, rate;
    bool main;
  };
  std::vector<Ic> ics{{"seed", 0.5, 0.5, false}};
  for (double sc : {0.5, 0.75, 1.0, 1.25}) {
    std::ostringstream name;
    name << sc << " x main";
    ics.push_back({name.str(), sc * o.attitude, sc * o.rate, sc == 1.0});
  }
  std::vector<double> saturations{0.0};
  if (o.max_omega > 0.0) saturations.push_back(o.max_omega);

  std::map<std::string, std::string> files;
  std::vector<EnvelopeRun> runs;
  std::ostringstream schedule_error;
  schedule_error << std::setprecision(3);
  for (const Ic& ic : ics) {
    const QuadrotorState X0 = models::attitude_initial_condition(ic.attitude, ic.rate);
    const Eigen::MatrixXd K_pw = pointwise_gain(X0);
    schedule_error << "| " << ic.name << " (" << ic.attitude << " rad, " << ic.rate << " rad/s) | "
                   << relative_gain_change(schedule.gain(X0), K_pw) << " | "
                   << relative_gain_change(sweep.hover.K, K_pw) << " |\n";
    for (double sat : saturations) {
      models::QuadrotorSimulationOptions so;
      so.t_end = o.t_end;
      so.max_omega_squared = sat * sat;
      for (const Controller& c : controllers) {
        const models::QuadrotorTrajectory tr =
            c.gain == &hover_gain ? models::simulate_quadrotor(X0, sweep.hover.K, p, so)
                                  : models::simulate_quadrotor_scheduled(X0, *c.gain, p, so);
        EnvelopeRun r;
        r.initial_condition = ic.name;
        r.attitude = ic.attitude;
        r.rate = ic.rate;
        r.controller = c.name;
        r.saturated = sat > 0.0;
        r.metrics = models::trajectory_metrics(tr, eo.Q, eo.R, p);
        runs.push_back(r);
        if (ic.main && sat == 0.0) {
          const std::string file = c.gain == &hover_gain       ? "hover.csv"
                                   : c.gain == &scheduled_gain ? "scheduled.csv"
                                                               : "pointwise.csv";
          files[file] = quadrotor_trajectory_csv(tr);
        }
      }
    }
  }

  files["envelope.csv"] = envelope_csv(sweep);
  std::ostringstream cmp;
  cmp << "initial_condition,attitude,rate,controller,saturated,max_omega,settling_time_1mrad,"
         "peak_attitude,peak_rate,lqr_cost,control_effort,peak_rotor_speed,min_omega_squared\n"
      << std::setprecision(10);
  for (const EnvelopeRun& r : runs) {
    const TrajectoryMetrics& m = r.metrics;
    cmp << r.initial_condition << "," << r.attitude << "," << r.rate << "," << r.controller << ","
        << (r.saturated ? 1 : 0) << "," << (r.saturated ? o.max_omega : 0.0) << ","
        << m.settling_time_1mrad << "," << m.peak_attitude << "," << m.peak_rate << ","
        << m.lqr_cost << "," << m.control_effort << "," << m.peak_rotor_speed << ","
        << m.min_omega_squared << "\n";
  }
  files["comparison.csv"] = cmp.str();
  nlohmann::json jruns = nlohmann::json::array();
  for (const EnvelopeRun& r : runs) {
    const TrajectoryMetrics& m = r.metrics;
    jruns.push_back({{"initial_condition", r.initial_condition},
                     {"attitude", r.attitude},
                     {"rate", r.rate},
                     {"controller", r.controller},
                     {"saturated", r.saturated},
                     {"max_omega", r.saturated ? o.max_omega : 0.0},
                     {"settling_time_1mrad", number_or_null(m.settling_time_1mrad)},
                     {"peak_attitude", number_or_null(m.peak_attitude)},
                     {"peak_rate", number_or_null(m.peak_rate)},
                     {"lqr_cost", number_or_null(m.lqr_cost)},
                     {"control_effort", number_or_null(m.control_effort)},
                     {"peak_rotor_speed", number_or_null(m.peak_rotor_speed)},
                     {"min_omega_squared", number_or_null(m.min_omega_squared)}});
  }
  files["envelope.json"] = nlohmann::json{{"options",
                                           {{"t_end", o.t_end},
                                            {"max_omega", o.max_omega},
                                            {"attitude", o.attitude},
                                            {"rate", o.rate},
                                            {"points", o.points}}},
                                          {"comparison", jruns}}
                               .dump(2) +
                           "\n";

  // Plots: the rate axes of the sweep (the angle axes are the hover design throughout) and the
  // main initial condition's trajectories.
  std::ostringstream gp;
  gp << "set datafile separator ','\nset terminal pngcairo noenhanced size 1000,700\nset grid\n"
        "set key bottom right\n"
        "set output 'envelope.png'\nset multiplot layout 2,1 title 'LQR along the rate axes "
        "(others at hover; dashed: the fixed hover gain)'\nset xlabel 'swept rate (rad/s)'\n"
        "set ylabel 'closed-loop abscissa (1/s)'\n"
        "plot 'envelope.csv' u ($1==1?$3:1/0):11 w lp lc 1 t 'phid', '' u ($1==3?$3:1/0):11 w lp "
        "lc 2 t 'thetad', '' u ($1==5?$3:1/0):11 w lp lc 3 t 'psid', '' u ($1==1?$3:1/0):27 w l "
        "dt 2 lc 1 t 'phid, K_hover', '' u ($1==3?$3:1/0):27 w l dt 2 lc 2 t 'thetad, K_hover', '' "
        "u ($1==5?$3:1/0):27 w l dt 2 lc 3 t 'psid, K_hover'\n"
        "set ylabel '|K - K_hover| / |K_hover|'\n"
        "plot 'envelope.csv' u ($1==1?$3:1/0):25 w lp t 'phid', '' u ($1==3?$3:1/0):25 w lp t "
        "'thetad', '' u ($1==5?$3:1/0):25 w lp t 'psid'\nunset multiplot\n"
        "set output 'margins.png'\nset multiplot layout 2,1 title 'margins along the rate "
        "axes'\nset ylabel 'alpha = min sigma(I + L)'\n"
        "plot 'envelope.csv' u ($1==1?$3:1/0):13 w lp lc 1 t 'phid', '' u ($1==3?$3:1/0):13 w lp "
        "lc 2 t 'thetad', '' u ($1==5?$3:1/0):13 w lp lc 3 t 'psid', '' u ($1==1?$3:1/0):28 w l "
        "dt 2 lc 1 t 'phid, K_hover', '' u ($1==3?$3:1/0):28 w l dt 2 lc 2 t 'thetad, K_hover', '' "
        "u ($1==5?$3:1/0):28 w l dt 2 lc 3 t 'psid, K_hover'\n"
        "set ylabel 'single-loop PM, min over u2..u4 "
        "(deg)'\nmin3(a,b,c)=(a<b?(a<c?a:c):(b<c?b:c))\n"
        "plot 'envelope.csv' u ($1==1?$3:1/0):(min3($22,$23,$24)) w lp t 'phid', '' u "
        "($1==3?$3:1/0):(min3($22,$23,$24)) w lp t 'thetad', '' u "
        "($1==5?$3:1/0):(min3($22,$23,$24)) w lp t 'psid'\nunset multiplot\n"
        "set terminal pngcairo noenhanced size 1000,500\nset key top right\nset xlabel 't (s)'\n"
     << "set xrange [0:" << std::min(o.t_end, 4.0)
     << "]\n"
        "set output 'attitudes.png'\nset ylabel 'rad'\nset title 'attitudes from the main "
        "initial condition, unsaturated (solid: hover LQR, dashed: scheduled)'\n"
        "plot 'hover.csv' u 1:8 w l lw 2 lc 1 t 'phi', '' u 1:10 w l lw 2 lc 2 t 'theta', '' u "
        "1:12 w l lw 2 lc 3 t 'psi', 'scheduled.csv' u 1:8 w l lw 2 dt 2 lc 1 t 'phi sched', '' "
        "u 1:10 w l lw 2 dt 2 lc 2 t 'theta sched', '' u 1:12 w l lw 2 dt 2 lc 3 t 'psi sched'\n"
        "set output 'rotors.png'\nset ylabel 'rad/s'\nset title 'rotor speeds (solid: hover "
        "LQR, dashed: scheduled)'\n"
        "plot for [k=18:21] 'hover.csv' u 1:k w l lw 2 lc (k-17) t columnhead(k), for [k=18:21] "
        "'scheduled.csv' u 1:k w l lw 2 dt 2 lc (k-17) notitle\n";
  files["plots.gp"] = gp.str();
  render_gnuplot(files, "plots.gp", {"envelope.png", "margins.png", "attitudes.png", "rotors.png"});

  // Report.
  std::ostringstream md;
  md << std::setprecision(4);
  md << "# keel quadrotor envelope\n\n"
        "One rotational state of the operating point varied at a time (the others at hover), "
     << o.points << " evenly spaced points: angles phi, theta, psi in [-" << eo.angle_limit << ", "
     << eo.angle_limit << "] rad, rates phid, thetad, psid in [-" << eo.rate_limit << ", "
     << eo.rate_limit
     << "] rad/s. At each point: linearize_quadrotor at (X_e, hover_input), the rotational "
        "subsystem, LQR with Q = diag(10, 1, 10, 1, 10, 1), R = diag(10, 10, 100). A non-zero "
        "rate is not an equilibrium: X_e is a point of a trajectory (steady spin of the rate "
        "equations, the angle moving) and the design is for the frozen linearization there.\n\n"
        "Margins of the loop broken at the plant input, L(s) = K (sI - A)^-1 B, over "
     << eo.frequencies << " log-spaced frequencies in [" << eo.w_min << ", " << eo.w_max
     << "] rad/s and the limit w -> inf: alpha = min sigma_min(I + L(jw)) guarantees "
        "simultaneous channel gains in [1/(1+alpha), 1/(1-alpha)] and phases within "
        "2 asin(alpha/2) (inverse-multiplicative input perturbations of norm < alpha); the "
        "R-weighted alpha_R = min sigma_min(R^1/2 (I + L) R^-1/2) is >= 1 by the LQR "
        "return-difference inequality (min over the sweep: ";
  double alpha_w_min = 1e300, alpha_min = 1e300, abscissa_max = -1e300, abscissa_min = 1e300;
  double damping_min = 1e300, pm_min = 1e300, dk_max = 0.0;
  double hover_abscissa_max = -1e300, hover_alpha_min = 1e300, hover_pm_min = 1e300;
  for (const auto& axis : sweep.axes) {
    for (const EnvelopePoint& pt : axis) {
      alpha_w_min = std::min(alpha_w_min, pt.margins.alpha_weighted);
      alpha_min = std::min(alpha_min, pt.margins.alpha);
      abscissa_max = std::max(abscissa_max, pt.spectral_abscissa);
      abscissa_min = std::min(abscissa_min, pt.spectral_abscissa);
      damping_min = std::min(damping_min, pt.min_damping);
      for (const auto& c : pt.margins.channels) pm_min = std::min(pm_min, c.phase_margin_deg);
      dk_max = std::max(dk_max, relative_gain_change(pt.lqr.K, sweep.hover.K));
      hover_abscissa_max = std::max(hover_abscissa_max, pt.hover_gain_abscissa);
      hover_alpha_min = std::min(hover_alpha_min, pt.hover_gain_margins.alpha);
      hover_pm_min = std::min(hover_pm_min, min_channel_pm(pt.hover_gain_margins));
    }
  }
  md << envelope_num(alpha_w_min, 10)
     << "). Single-loop phase margin: channel i broken, the other two closed "
        "(180 deg - |arg l_i| at |l_i| = 1).\n\n"
        "Over the whole sweep: closed-loop spectral abscissa in ["
     << envelope_num(abscissa_min) << ", " << envelope_num(abscissa_max) << "] 1/s, min damping "
     << envelope_num(damping_min, 3) << ", alpha >= " << envelope_num(alpha_min)
     << ", single-loop PM >= " << envelope_num(pm_min, 3)
     << " deg, \\|K - K_hover\\|/\\|K_hover\\| <= " << envelope_num(dk_max, 3)
     << ". The fixed hover gain on the same linearizations: abscissa <= "
     << envelope_num(hover_abscissa_max) << " 1/s, alpha >= " << envelope_num(hover_alpha_min)
     << ", single-loop PM >= " << envelope_num(hover_pm_min, 3) << " deg.\n\n## Sweep\n\n";
  for (int axis = 0; axis < 6; ++axis) axis_table(md, sweep, axis);

  md << "## K range over the sweep (min .. max; hover value in brackets)\n\n| | ";
  for (const char* n : models::kRotationalNames) md << n << " | ";
  md << "\n|---|---|---|---|---|---|---|\n";
  for (Eigen::Index i = 0; i < 3; ++i) {
    md << "| u" << i + 2 << " |";
    for (Eigen::Index j = 0; j < 6; ++j) {
      double lo = 1e300, hi = -1e300;
      for (const auto& axis : sweep.axes) {
        for (const EnvelopePoint& pt : axis) {
          lo = std::min(lo, pt.lqr.K(i, j));
          hi = std::max(hi, pt.lqr.K(i, j));
        }
      }
      const double tiny = 1e-12 * sweep.hover.K.norm();
      md << " " << envelope_num(snap(lo, tiny)) << " .. " << envelope_num(snap(hi, tiny)) << " ["
         << envelope_num(snap(sweep.hover.K(i, j), tiny)) << "] |";
    }
    md << "\n";
  }

  md << "\n## Gain schedule\n\nK(X) = K_hover + sum_i (K_i(X_i) - K_hover), K_i piecewise "
        "linear along the grid of rotational state i, clamped at the grid ends. Exact at the "
        "sweep points; with several rates non-zero at once it superposes one-axis designs. "
        "Distance to the LQR of the linearization at the initial condition itself "
        "(\"pointwise\"):\n\n| initial condition | \\|K_sched - K_pw\\|/\\|K_pw\\| | "
        "\\|K_hover - K_pw\\|/\\|K_pw\\| |\n|---|---|---|\n"
     << schedule_error.str();

  md << "\n## Comparison (nonlinear model, Dormand-Prince 5(4), tolerances 1e-9, " << o.t_end
     << " s)\n\nControllers: hover LQR (fixed K_hover), scheduled (K(X) from the schedule at "
        "the current state), pointwise LQR (the LQR of the linearization at the current state, "
        "recomputed at every right-hand-side evaluation: a reference, not a practical "
        "controller). Initial conditions: phi = theta = psi = attitude, all rates = rate; the "
        "main one is ("
     << o.attitude << " rad, " << o.rate
     << " rad/s). Cost = int x_r^T Q x_r + v^T R v dt and effort = int |v|^2 dt, v = "
        "(u2, u3, u4) applied (trapezoid on the 0.01 s samples). min Omega^2 < 0 means an "
        "unsaturated run commanded negative rotor thrust (shown as 0 when within 1e-6 of it: "
        "the clamp of the saturated runs).\n\n"
        "| initial condition | controller | rotors | settling to 1e-3 rad (s) | peak "
        "\\|attitude\\| "
        "(rad) | peak \\|rate\\| (rad/s) | cost | effort (N^2 s) | peak Omega (rad/s) | min "
        "Omega^2 (rad^2/s^2) |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const EnvelopeRun& r : runs) {
    const TrajectoryMetrics& m = r.metrics;
    std::ostringstream rotors;
    if (r.saturated) {
      rotors << "0 .. " << o.max_omega << " rad/s";
    } else {
      rotors << "free";
    }
    md << "| " << r.initial_condition << " (" << r.attitude << ", " << r.rate << ") | "
       << r.controller << " | " << rotors.str() << " | " << envelope_num(m.settling_time_1mrad)
       << " | " << envelope_num(m.peak_attitude) << " | " << envelope_num(m.peak_rate) << " | "
       << envelope_num(m.lqr_cost) << " | " << envelope_num(m.control_effort) << " | "
       << envelope_num(m.peak_rotor_speed) << " | " << envelope_num(snap(m.min_omega_squared, 1e-6))
       << " |\n";
  }
  md << "\n![envelope](envelope.png)\n\n![margins](margins.png)\n\n![attitudes](attitudes.png)"
        "\n\n![rotors](rotors.png)\n\nData: envelope.csv (one row per grid point), "
        "comparison.csv (one row per run), hover.csv, scheduled.csv, pointwise.csv (main "
        "initial condition, unsaturated; t, states, u, rotor speeds).\n";
  files["envelope.md"] = md.str();
  return files;
}

}  // namespace keel::studies
