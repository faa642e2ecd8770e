#include "studies/quadrotor.hpp"

#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "base/error.hpp"
#include "studies/gnuplot.hpp"
#include "studies/json_util.hpp"

namespace keel::studies {

std::map<std::string, std::string> quadrotor_simulation_report(double t_end, double max_omega) {
  // At least one output step of the simulation (QuadrotorSimulationOptions::output_step).
  const double step = models::QuadrotorSimulationOptions{}.output_step;
  if (!(t_end >= step) || !std::isfinite(t_end) || t_end > 1e4) {
    std::ostringstream msg;
    msg << "--t-end: " << t_end << " s, expected " << step << " <= t_end <= 1e4";
    throw InvalidArgument(msg.str());
  }
  if (!(max_omega >= 0.0) || !std::isfinite(max_omega)) {
    throw InvalidArgument("--max-omega: " + std::to_string(max_omega) +
                          " rad/s, expected >= 0 (0 = no saturation)");
  }
  const models::QuadrotorParameters p;
  const RiccatiSolution lqr = models::hover_attitude_lqr(p);
  models::QuadrotorSimulationOptions o;
  o.t_end = t_end;
  o.max_omega_squared = max_omega * max_omega;
  const models::QuadrotorTrajectory nl =
      models::simulate_quadrotor(models::seed_initial_condition(), lqr.K, p, o);
  o.linear = true;
  const models::QuadrotorTrajectory li =
      models::simulate_quadrotor(models::seed_initial_condition(), lqr.K, p, o);

  std::map<std::string, std::string> files;
  files["nonlinear.csv"] = quadrotor_trajectory_csv(nl);
  files["linear.csv"] = quadrotor_trajectory_csv(li);
  const std::string gp =
      "set datafile separator ','\nset terminal pngcairo size 900,500\nset grid\n"
      "set xlabel 't (s)'\nset key autotitle columnhead\n"
      "set output 'attitudes.png'\nset ylabel 'rad'\nset title 'attitudes (lines: nonlinear, "
      "points: linear)'\n"
      "plot 'nonlinear.csv' u 1:8 w l lw 2, '' u 1:10 w l lw 2, '' u 1:12 w l lw 2, "
      "'linear.csv' u 1:8 every 25 w p pt 6, '' u 1:10 every 25 w p pt 6, '' u 1:12 every 25 w p "
      "pt 6\n"
      "set output 'rates.png'\nset ylabel 'rad/s'\nset title 'rates (nonlinear)'\n"
      "plot 'nonlinear.csv' u 1:9 w l lw 2, '' u 1:11 w l lw 2, '' u 1:13 w l lw 2\n"
      "set output 'rotors.png'\nset ylabel 'rad/s'\nset title 'rotor speeds (nonlinear)'\n"
      "plot 'nonlinear.csv' u 1:18 w l lw 2, '' u 1:19 w l lw 2, '' u 1:20 w l lw 2, '' u 1:21 "
      "w l lw 2\n";
  files["plots.gp"] = gp;
  render_gnuplot(files, "plots.gp", {"attitudes.png", "rates.png", "rotors.png"});

  double wmax = 0.0;
  for (const Eigen::Vector4d& w : nl.omega) wmax = std::max(wmax, w.maxCoeff());
  // Omega^2 the applied input needs; negative = a rotor would have to push the other way.
  const Eigen::Matrix4d unmix = models::rotor_mixing_matrix(p).inverse();
  double min_omega2 = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector4d& u : nl.u) min_omega2 = std::min(min_omega2, (unmix * u).minCoeff());
  std::ostringstream md;
  md << std::setprecision(4);
  md << "# keel quadrotor simulate\n\nHover LQR on the rotational subsystem (Q = diag(10, 1, 10, "
        "1, 10, 1), R = diag(10, 10, 100); docs/quadrotor.md), from the seed's initial "
        "condition (phi = theta = psi = 0.5 rad, rates 0.5 rad/s), "
     << t_end << " s, Dormand-Prince 5(4) (Boost.Odeint, tolerances 1e-9)"
     << (max_omega > 0 ? ", rotor speeds saturated at " : ", no rotor saturation");
  if (max_omega > 0) md << max_omega << " rad/s";
  md << ".\n\n| model | attitudes within 1e-3 rad after (s) | max rotor speed (rad/s) | min "
        "commanded Omega^2 (rad^2/s^2) |\n|---|---|---|---|\n| nonlinear | "
     << nl.settling_time_1mrad << " | " << wmax << " | " << min_omega2
     << " |\n| linearized at hover | " << li.settling_time_1mrad << " | | |\n\n"
     << (min_omega2 < -1e-9 * p.m * p.g / (4.0 * p.b)  // below rounding of the unmixing
             ? "A negative commanded Omega^2 is not realizable (a rotor would need negative "
               "thrust; the yaw channel needs large speed differences because d is small): "
               "the unsaturated run is an idealization. --max-omega W clamps every rotor to "
               "[0, W] rad/s.\n\n"
             : "")
     << "Closed-loop eigenvalues at hover:";
  for (Eigen::Index k = 0; k < lqr.closed_loop_eigenvalues.size(); ++k) {
    md << " " << lqr.closed_loop_eigenvalues[k].real()
       << (lqr.closed_loop_eigenvalues[k].imag() < 0 ? "" : "+")
       << lqr.closed_loop_eigenvalues[k].imag() << "j";
  }
  nlohmann::json eig = nlohmann::json::array();
  for (Eigen::Index k = 0; k < lqr.closed_loop_eigenvalues.size(); ++k) {
    eig.push_back({lqr.closed_loop_eigenvalues[k].real(), lqr.closed_loop_eigenvalues[k].imag()});
  }
  auto run_json = [](const std::string& model, const models::QuadrotorTrajectory& r) {
    return nlohmann::json{{"model", model},
                          {"settling_time_1mrad", number_or_null(r.settling_time_1mrad)},
                          {"final_time", r.t.back()},
                          {"final_state", vector_json(r.X.back())}};
  };
  nlohmann::json runs = {run_json("nonlinear", nl), run_json("linearized", li)};
  runs[0]["max_rotor_speed"] = wmax;
  runs[0]["min_commanded_omega_squared"] = min_omega2;
  const nlohmann::json report = {{"t_end", t_end},
                                 {"max_omega", max_omega},
                                 {"initial_state", vector_json(models::seed_initial_condition())},
                                 {"lqr_gain", matrix_json(lqr.K)},
                                 {"closed_loop_eigenvalues", eig},
                                 {"runs", runs}};
  files["report.json"] = report.dump(2) + "\n";
  md << "\n\n![attitudes](attitudes.png)\n\n![rates](rates.png)\n\n![rotors](rotors.png)\n\n"
        "Data: nonlinear.csv, linear.csv (t, states, u, rotor speeds); report.json (the "
        "figures above, the final states, the gain).\n";
  files["report.md"] = md.str();
  return files;
}

}  // namespace keel::studies
