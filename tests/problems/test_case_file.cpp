// Case files (problems/case_file.hpp, docs/case-format.md): the built-in cases as case files
// reproduce the C++ models exactly, a user-style example closes a stable loop, every field maps
// onto the existing options, and every malformed file under tests/cases/bad/ gives its one-line
// error naming the file, the JSON path of the bad field and what is wrong.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "models/large_plants.hpp"
#include "models/quadrotor.hpp"
#include "models/quadrotor_control.hpp"
#include "models/quadrotor_lqg.hpp"
#include "models/uh60.hpp"
#include "problems/case_file.hpp"
#include "problems/lqr_tuning.hpp"
#include "require_solvers.hpp"
#include "solvers/registry.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/polynomial.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXcd;
using Eigen::VectorXd;

const std::string kCases = std::string(KEEL_SOURCE_DIR) + "/problems/cases/";
const std::string kBad = std::string(KEEL_SOURCE_DIR) + "/tests/cases/bad/";

CaseFileOptions registry() {
  return CaseFileOptions{solver_names()};
}

CaseFile load(const std::string& file) {
  return parse_case_file(kCases + file, registry());
}

void expect_same_model(const StateSpace& a, const StateSpace& b, double tol) {
  ASSERT_EQ(a.order(), b.order());
  ASSERT_EQ(a.inputs(), b.inputs());
  ASSERT_EQ(a.outputs(), b.outputs());
  EXPECT_LE((a.A() - b.A()).cwiseAbs().maxCoeff(), tol);
  EXPECT_LE((a.B() - b.B()).cwiseAbs().maxCoeff(), tol);
  EXPECT_LE((a.C() - b.C()).cwiseAbs().maxCoeff(), tol);
  if (a.D().size() > 0) {
    EXPECT_LE((a.D() - b.D()).cwiseAbs().maxCoeff(), tol);
  }
  EXPECT_EQ(a.sample_time(), b.sample_time());
}

VectorXcd closed_loop_eigenvalues(const StateSpace& plant, const StateSpace& controller) {
  return form_closed_loop(plant, controller).A_cl().eigenvalues();
}

// A minimal valid case around `fields` (JSON members without the braces).
std::string with(const std::string& fields) {
  return "{\"name\": \"t\", " + fields + "}";
}
const std::string kPlant =
    "\"plant\": {\"type\": \"state_space\", \"A\": [[0, 1], [1, 0]], \"B\": [[0], [1]], "
    "\"C\": [[1, 0]]}";
const std::string kLeadLag =
    "\"controller\": {\"type\": \"transfer_function\", \"num\": [50, 30, 2.5], "
    "\"den\": [1, 10.01, 0.1]}";

TEST(CaseFile, Uh60CaseFilesAreTheBuiltInModels) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
  for (const auto& [file, variant] : {std::pair{"uh60.json", models::Uh60Variant::RadianConsistent},
                                      std::pair{"uh60-deg.json", models::Uh60Variant::Tabulated}}) {
    SCOPED_TRACE(file);
    const CaseFile c = load(file);
    EXPECT_EQ(c.name, models::uh60_variant_name(variant));
    const StateSpace plant = models::uh60_plant(variant);
    const StateSpace controller = controllable_companion(models::uh60_pitch_controller());
    expect_same_model(c.plant, plant, 1e-12);
    ASSERT_TRUE(c.controller.has_value());
    expect_same_model(*c.controller, controller, 1e-12);
    EXPECT_EQ(c.sample_time, 0.0);
    EXPECT_EQ(c.feedback_sign, 1);
    EXPECT_FALSE(c.continuous_plant.has_value());
    const VectorXcd ev = closed_loop_eigenvalues(c.plant, *c.controller);
    const VectorXcd ev0 = closed_loop_eigenvalues(plant, controller);
    EXPECT_LE(test::spectrum_distance(ev, ev0), 1e-9 * ev0.cwiseAbs().maxCoeff());
    // The discrete loop of `keel analyze` (plant ZOH, controller Tustin at 0.01 s).
    const auto [pd, kd] = case_models_at(c, 0.01);
    expect_same_model(pd, discretize(plant, 0.01, Discretization::ZeroOrderHold), 1e-12);
    expect_same_model(kd, discretize(controller, 0.01, Discretization::Tustin), 1e-12);
    // Tasks: analyze, realize psi with nlopt:lbfgs, realize rs with nlopt:slsqp (README).
    ASSERT_EQ(c.tasks.size(), 3u);
    EXPECT_TRUE(std::holds_alternative<AnalyzeTask>(c.tasks[0]));
    const auto& psi = std::get<RealizeTask>(c.tasks[1]);
    EXPECT_EQ(psi.objectives, std::vector<RealizationObjective>{RealizationObjective::Psi});
    EXPECT_EQ(psi.solvers, std::vector<std::string>{"nlopt:lbfgs"});
    EXPECT_EQ(psi.options.random_starts, 2);
    const auto& rs = std::get<RealizeTask>(c.tasks[2]);
    EXPECT_EQ(rs.options.objective, RealizationObjective::RealRadius);
    EXPECT_EQ(rs.solvers, std::vector<std::string>{"nlopt:slsqp"});
  }
}

TEST(CaseFile, QuadrotorCaseFileIsTheBuiltInLqgLoop) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
  const CaseFile c = load("quadrotor.json");
  const models::AttitudeLqg lqg = models::hover_attitude_lqg();
  const models::QuadrotorParameters p;
  const StateSpace rot = models::rotational_subsystem(
      models::linearize_quadrotor(models::QuadrotorState::Zero(), models::hover_input(p), p));
  expect_same_model(c.plant, rot, 1e-12);
  expect_same_model(c.plant, lqg.plant, 1e-12);
  ASSERT_TRUE(c.controller.has_value());
  expect_same_model(*c.controller, lqg.controller, 1e-12);
  // Closed-loop eigenvalues: those of the built-in loop, and by the separation principle the
  // regulator's eig(A - B K) together with the estimator's eig(A - L C).
  const VectorXcd ev = closed_loop_eigenvalues(c.plant, *c.controller);
  const VectorXcd ev0 = closed_loop_eigenvalues(lqg.plant, lqg.controller);
  const double scale = ev0.cwiseAbs().maxCoeff();
  EXPECT_LE(test::spectrum_distance(ev, ev0), 1e-9 * scale);
  VectorXcd separated(12);
  separated << lqg.regulator.closed_loop_eigenvalues, lqg.estimator.closed_loop_eigenvalues;
  EXPECT_LE(test::spectrum_distance(ev, separated), 1e-7 * scale);
  // LQR weights and the tuning problem built from the file: its nominal gain is the hover LQR.
  ASSERT_TRUE(c.lqr.has_value());
  EXPECT_EQ(c.lqr->q, VectorXd(models::default_attitude_q().diagonal()));
  EXPECT_EQ(c.lqr->r, VectorXd(models::default_attitude_r().diagonal()));
  EXPECT_EQ(c.lqr->x0, VectorXd(models::seed_initial_condition().tail(6)));
  ASSERT_EQ(c.tasks.size(), 3u);
  const auto& tuning = std::get<LqrTuningTask>(c.tasks[2]);
  EXPECT_EQ(tuning.solvers, solver_names());  // "all"
  EXPECT_EQ(tuning.options.objective, LqrTuningObjective::Psi);
  EXPECT_EQ(tuning.options.cost_margin, 0.1);
  const LqrWeightTuning problem(c.plant, c.lqr->q, c.lqr->r, c.lqr->x0, tuning.options);
  const MatrixXd K0 = models::hover_attitude_lqr(p).K;
  EXPECT_LE((problem.nominal().K - K0).cwiseAbs().maxCoeff(), 1e-9 * K0.cwiseAbs().maxCoeff());
}

TEST(CaseFile, LeadLagExampleStabilizesTheUnstablePlant) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
  const CaseFile c = load("example_lead_lag.json");
  // G(s) = 1/(s^2 - 1): poles +-1.
  EXPECT_FALSE(c.plant.is_stable());
  EXPECT_EQ(c.feedback_sign, -1);
  // u = -C(s) y with C = 50 (s + 0.5)(s + 0.1) / ((s + 10)(s + 0.01)): the closed-loop
  // characteristic polynomial is den_G den_C + num_G num_C.
  const Polynomial den_g({1.0, 0.0, -1.0});
  const Polynomial num_c = Polynomial({1.0, 0.5}) * Polynomial({1.0, 0.1}) * 50.0;
  const Polynomial den_c = Polynomial({1.0, 10.0}) * Polynomial({1.0, 0.01});
  const VectorXcd expected = (den_g * den_c + num_c).roots();
  ASSERT_TRUE(c.controller.has_value());
  const VectorXcd ev = closed_loop_eigenvalues(c.plant, *c.controller);
  EXPECT_LE(test::spectrum_distance(ev, expected), 1e-9 * expected.cwiseAbs().maxCoeff());
  for (Eigen::Index k = 0; k < ev.size(); ++k) EXPECT_LT(ev[k].real(), 0.0) << ev[k];
  // The effective controller is -C(s): its transfer function at s = 1 is -C(1).
  const double c1 = 50.0 * 1.5 * 1.1 / (11.0 * 1.01);
  EXPECT_NEAR(c.controller->evaluate(1.0)(0, 0).real(), -c1, 1e-12 * c1);
}

TEST(CaseFile, FeedbackSignNegatesTheControllerOutput) {
  const CaseFile plus = parse_case_json(
      with(kPlant + ", " + kLeadLag + ", \"interconnection\": {\"feedback_sign\": 1}"), "plus");
  const CaseFile minus = parse_case_json(
      with(kPlant + ", " + kLeadLag + ", \"interconnection\": {\"feedback_sign\": -1}"), "minus");
  EXPECT_EQ(plus.controller->A(), minus.controller->A());
  EXPECT_EQ(plus.controller->B(), minus.controller->B());
  EXPECT_EQ(plus.controller->C(), MatrixXd(-minus.controller->C()));
  EXPECT_EQ(plus.controller->D(), MatrixXd(-minus.controller->D()));
  // +1 is the transfer function's controllable companion form as it is.
  const StateSpace tf = controllable_companion(TransferFunction({50, 30, 2.5}, {1, 10.01, 0.1}));
  expect_same_model(*plus.controller, tf, 0.0);
}

TEST(CaseFile, SelectionPicksPlantOutputsAndInputsInOrder) {
  const std::string text = with(
      "\"plant\": {\"type\": \"state_space\", \"A\": [[-1, 0, 0], [0, -2, 0], [0, 0, -3]], "
      "\"B\": [[1, 2], [3, 4], [5, 6]], \"C\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "
      "\"D\": [[0, 7], [0, 8], [0, 9]]}, "
      "\"controller\": {\"type\": \"gain\", \"D\": [[0.5, 0.25]]}, "
      "\"interconnection\": {\"feedback_sign\": 1, \"measured_outputs\": [2, 0], "
      "\"actuated_inputs\": [0]}");
  const CaseFile c = parse_case_json(text, "sel");
  EXPECT_EQ(c.measured_outputs, (std::vector<Eigen::Index>{2, 0}));
  EXPECT_EQ(c.actuated_inputs, (std::vector<Eigen::Index>{0}));
  EXPECT_EQ(c.plant.C(), (MatrixXd(2, 3) << 0, 0, 1, 1, 0, 0).finished());
  EXPECT_EQ(c.plant.B(), (MatrixXd(3, 1) << 1, 3, 5).finished());
  EXPECT_EQ(c.plant.D(), MatrixXd::Zero(2, 1));  // column 1 (the 7, 8, 9) is not connected
  EXPECT_EQ(c.controller->order(), 0);
  // A_cl = A + B_sel D_c C_sel.
  const MatrixXd expected = c.plant.A() + c.plant.B() * c.controller->D() * c.plant.C();
  EXPECT_EQ(form_closed_loop(c.plant, *c.controller).A_cl(), expected);
}

TEST(CaseFile, DefaultsAndLeadingZerosOfTheNumerator) {
  const CaseFile c = parse_case_json(
      with(kPlant + ", \"controller\": {\"type\": \"transfer_function\", \"num\": [0, 0, 3, 1], "
                    "\"den\": [2, 4, 6]}, \"interconnection\": {\"feedback_sign\": 1}"),
      "defaults");
  EXPECT_EQ(c.description, "");
  EXPECT_EQ(c.sample_time, 0.0);
  EXPECT_EQ(c.plant.D(), MatrixXd::Zero(1, 1));
  EXPECT_EQ(c.measured_outputs, std::vector<Eigen::Index>{0});
  EXPECT_EQ(c.plant_discretization, Discretization::ZeroOrderHold);
  EXPECT_EQ(c.controller_discretization, Discretization::Tustin);
  EXPECT_TRUE(c.tasks.empty());
  EXPECT_FALSE(c.stability_radius.has_value());
  EXPECT_FALSE(c.lqr.has_value());
  const FragilityOptions f0;
  EXPECT_EQ(c.fragility.perturbation, f0.perturbation);
  EXPECT_EQ(c.fragility.eigenvalue_weighting, f0.eigenvalue_weighting);
  // (3 s + 1) / (2 s^2 + 4 s + 6) = (1.5 s + 0.5) / (s^2 + 2 s + 3).
  const StateSpace expected = controllable_companion(TransferFunction({1.5, 0.5}, {1, 2, 3}));
  expect_same_model(*c.controller, expected, 1e-15);
}

TEST(CaseFile, TaskFieldsMapOntoTheExistingOptions) {
  KEEL_REQUIRE_SOLVERS("ceres:bfgs", "ipopt", "nlopt:slsqp");
  const std::string text =
      with(kPlant + ", " + kLeadLag +
           ", \"interconnection\": {\"feedback_sign\": -1}, "
           "\"fragility\": {\"perturbation\": \"multiplicative\", \"sensitivity_of\": "
           "\"stability_distance\", \"parameter_weighting\": \"all\", "
           "\"eigenvalue_weighting\": \"stability_margin\", \"max_eigenvector_condition\": 1e8}, "
           "\"stability_radius\": {\"grid_points\": 200, \"use_bounds\": false, "
           "\"refine_fraction\": 0.25, \"refine_bits\": 30}, "
           "\"lqr\": {\"Q\": [[2, 0], [0, 3]], \"R\": [4], \"x0\": [1, -1]}, "
           "\"run\": [{\"task\": \"realize\", \"objectives\": [\"mix\", \"psi\", \"rs\"], "
           "\"solvers\": [\"ipopt\", \"ceres:bfgs\"], \"starts\": 0, \"seed\": 42, "
           "\"mix_weight\": 0.3, \"l2_scaling\": true, \"max_condition\": 1e6, "
           "\"variable_bound\": 5, \"tolerance\": 1e-8}, "
           "{\"task\": \"lqr_tuning\", \"objective\": \"rs\", \"solvers\": [\"nlopt:slsqp\"], "
           "\"starts\": 3, \"seed\": 9, \"log_range\": 2, \"sigma_min\": 0.5, "
           "\"decay_fraction\": 0.5, \"cost_margin\": 0.2}, {\"task\": \"lqr_tuning\"}]");
  const CaseFile c = parse_case_json(text, "tasks", registry());
  EXPECT_EQ(c.fragility.perturbation, Perturbation::Multiplicative);
  EXPECT_EQ(c.fragility.sensitivity_of, SensitivityOf::StabilityDistance);
  EXPECT_EQ(c.fragility.parameter_weighting, ParameterWeighting::All);
  EXPECT_EQ(c.fragility.eigenvalue_weighting, EigenvalueWeighting::StabilityMargin);
  EXPECT_EQ(c.fragility.max_eigenvector_condition, 1e8);
  ASSERT_TRUE(c.stability_radius.has_value());
  EXPECT_EQ(c.stability_radius->grid_points, 200);
  EXPECT_FALSE(c.stability_radius->use_bounds);
  EXPECT_EQ(c.stability_radius->refine_fraction, 0.25);
  EXPECT_EQ(c.stability_radius->refine_bits, 30);
  EXPECT_EQ(c.lqr->q, (VectorXd(2) << 2, 3).finished());
  EXPECT_EQ(c.lqr->r, (VectorXd(1) << 4).finished());
  EXPECT_EQ(c.lqr->x0, (VectorXd(2) << 1, -1).finished());

  ASSERT_EQ(c.tasks.size(), 3u);
  const auto& r = std::get<RealizeTask>(c.tasks[0]);
  EXPECT_EQ(r.objectives, (std::vector<RealizationObjective>{RealizationObjective::Mixed,
                                                             RealizationObjective::Psi,
                                                             RealizationObjective::RealRadius}));
  EXPECT_EQ(r.options.objective, RealizationObjective::Mixed);
  EXPECT_EQ(r.solvers, (std::vector<std::string>{"ipopt", "ceres:bfgs"}));
  EXPECT_EQ(r.options.random_starts, 0);
  EXPECT_EQ(r.options.random_seed, 42u);
  EXPECT_EQ(r.options.mix_weight, 0.3);
  EXPECT_TRUE(r.options.l2_scaling);
  EXPECT_EQ(r.options.max_condition, 1e6);
  EXPECT_EQ(r.options.variable_bound, 5.0);
  EXPECT_EQ(r.tolerance, 1e-8);
  EXPECT_EQ(r.options.fragility.perturbation, Perturbation::Multiplicative);
  EXPECT_EQ(r.options.radius.grid_points, 200);

  const auto& q = std::get<LqrTuningTask>(c.tasks[1]);
  EXPECT_EQ(q.options.objective, LqrTuningObjective::RealRadius);
  EXPECT_EQ(q.solvers, std::vector<std::string>{"nlopt:slsqp"});
  EXPECT_EQ(q.options.random_starts, 3);
  EXPECT_EQ(q.options.random_seed, 9u);
  EXPECT_EQ(q.options.log_range, 2.0);
  EXPECT_EQ(q.options.sigma_min, 0.5);
  EXPECT_EQ(q.options.decay_fraction, 0.5);
  EXPECT_EQ(q.options.cost_margin, 0.2);
  EXPECT_EQ(q.options.radius.refine_bits, 30);  // the case's stability_radius applies

  // Defaults: those of LqrTuningOptions, every registered solver.
  const auto& d = std::get<LqrTuningTask>(c.tasks[2]);
  const LqrTuningOptions o;
  EXPECT_EQ(d.options.objective, o.objective);
  EXPECT_EQ(d.options.random_starts, o.random_starts);
  EXPECT_EQ(d.options.log_range, o.log_range);
  EXPECT_TRUE(std::isnan(d.options.sigma_min));
  EXPECT_EQ(d.options.decay_fraction, o.decay_fraction);
  EXPECT_EQ(d.options.cost_margin, o.cost_margin);
  EXPECT_EQ(d.solvers, solver_names());
}

TEST(CaseFile, RealizeDefaultsAreThoseOfKeelRealize) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs");
  const CaseFile c = parse_case_json(
      with(kPlant + ", " + kLeadLag +
           ", \"interconnection\": {\"feedback_sign\": -1}, \"run\": [{\"task\": \"realize\"}]"),
      "realize");
  const auto& r = std::get<RealizeTask>(c.tasks[0]);
  EXPECT_EQ(r.objectives, std::vector<RealizationObjective>{RealizationObjective::Psi});
  EXPECT_EQ(r.solvers, std::vector<std::string>{"nlopt:lbfgs"});
  EXPECT_EQ(r.options.random_starts, 2);
  EXPECT_EQ(r.options.random_seed, 1u);
  EXPECT_EQ(r.tolerance, 1e-10);
  EXPECT_EQ(r.options.radius.refine_bits, StabilityRadiusOptions{}.refine_bits);
}

TEST(CaseFile, ContinuousModelsAreDiscretizedAtTheSampleTime) {
  const std::string text =
      with(kPlant + ", " + kLeadLag +
           ", \"interconnection\": {\"feedback_sign\": -1}, \"sample_time\": 0.01, "
           "\"discretization\": {\"plant\": \"zoh\", \"controller\": \"zoh\"}");
  const CaseFile c = parse_case_json(text, "sampled");
  EXPECT_EQ(c.sample_time, 0.01);
  ASSERT_TRUE(c.continuous_plant && c.continuous_controller);
  expect_same_model(c.plant, discretize(*c.continuous_plant, 0.01), 0.0);
  expect_same_model(*c.controller, discretize(*c.continuous_controller, 0.01), 0.0);
  EXPECT_EQ(c.controller_discretization, Discretization::ZeroOrderHold);
  // case_models_at: the continuous models at h = 0, discretized anew at another h.
  const auto [p0, k0] = case_models_at(c, 0.0);
  expect_same_model(p0, *c.continuous_plant, 0.0);
  expect_same_model(k0, *c.continuous_controller, 0.0);
  const auto [p2, k2] = case_models_at(c, 0.02);
  expect_same_model(p2, discretize(*c.continuous_plant, 0.02), 1e-15);
  expect_same_model(k2, discretize(*c.continuous_controller, 0.02), 1e-15);
  // The default controller method is Tustin.
  const CaseFile t = parse_case_json(with(kPlant + ", " + kLeadLag +
                                          ", \"interconnection\": {\"feedback_sign\": -1}, "
                                          "\"sample_time\": 0.01"),
                                     "tustin");
  expect_same_model(*t.controller,
                    discretize(*t.continuous_controller, 0.01, Discretization::Tustin), 0.0);
}

TEST(CaseFile, DiscreteModelsAtTheCaseSampleTimeAreKept) {
  const std::string text = with(
      "\"plant\": {\"type\": \"state_space\", \"A\": [[1, 0.01], [0.01, 1]], \"B\": [[0], "
      "[0.01]], \"C\": [[1, 0]], \"sample_time\": 0.01}, \"controller\": {\"type\": "
      "\"transfer_function\", \"num\": [-2, 1.8], \"den\": [1, -0.5], \"sample_time\": 0.01}, "
      "\"interconnection\": {\"feedback_sign\": 1}, \"sample_time\": 0.01");
  const CaseFile c = parse_case_json(text, "discrete");
  EXPECT_EQ(c.sample_time, 0.01);
  EXPECT_FALSE(c.continuous_plant.has_value());
  EXPECT_EQ(c.plant.A(), (MatrixXd(2, 2) << 1, 0.01, 0.01, 1).finished());
  EXPECT_EQ(c.controller->sample_time(), 0.01);
  EXPECT_THROW(case_models_at(c, 0.02), InvalidArgument);
  // Without the top-level sample_time the loop takes the models' common one.
  const std::string no_h = text.substr(0, text.rfind(", \"sample_time\"")) + "}";
  EXPECT_EQ(parse_case_json(no_h, "discrete").sample_time, 0.01);
}

TEST(CaseFile, EnumNamesRoundTrip) {
  for (const Perturbation v : {Perturbation::Additive, Perturbation::Multiplicative}) {
    const CaseFile c = parse_case_json(
        with(kPlant + ", \"fragility\": {\"perturbation\": \"" + case_name_of(v) + "\"}"), "e");
    EXPECT_EQ(c.fragility.perturbation, v);
  }
  for (const SensitivityOf v : {SensitivityOf::Eigenvalue, SensitivityOf::StabilityDistance}) {
    const CaseFile c = parse_case_json(
        with(kPlant + ", \"fragility\": {\"sensitivity_of\": \"" + case_name_of(v) + "\"}"), "e");
    EXPECT_EQ(c.fragility.sensitivity_of, v);
  }
  for (const ParameterWeighting v : {ParameterWeighting::All, ParameterWeighting::SkipTrivial}) {
    const CaseFile c = parse_case_json(
        with(kPlant + ", \"fragility\": {\"parameter_weighting\": \"" + case_name_of(v) + "\"}"),
        "e");
    EXPECT_EQ(c.fragility.parameter_weighting, v);
  }
  for (const EigenvalueWeighting v :
       {EigenvalueWeighting::Unit, EigenvalueWeighting::StabilityMargin}) {
    const CaseFile c = parse_case_json(
        with(kPlant + ", \"fragility\": {\"eigenvalue_weighting\": \"" + case_name_of(v) + "\"}"),
        "e");
    EXPECT_EQ(c.fragility.eigenvalue_weighting, v);
  }
  const CaseFile u = parse_case_json(
      with(kPlant + ", " + kLeadLag +
           ", \"interconnection\": {\"feedback_sign\": -1}, \"fragility\": "
           "{\"eigenvalue_weighting\": \"" +
           case_name_of(EigenvalueWeighting::User) + "\", \"user_weights\": [1, 2, 3, 0]}"),
      "e");
  EXPECT_EQ(u.fragility.eigenvalue_weighting, EigenvalueWeighting::User);
  EXPECT_EQ(u.fragility.user_weights, (VectorXd(4) << 1, 2, 3, 0).finished());
  for (const Discretization v : {Discretization::ZeroOrderHold, Discretization::Tustin}) {
    const CaseFile c = parse_case_json(
        with(kPlant + ", \"discretization\": {\"controller\": \"" + case_name_of(v) + "\"}"), "e");
    EXPECT_EQ(c.controller_discretization, v);
  }
}

// The error of parse_case_json(text, "src"), or "" if it parses.
std::string error_of(const std::string& text, const CaseFileOptions& options = {}) {
  try {
    parse_case_json(text, "src", options);
  } catch (const CaseFileError& e) {
    return e.what();
  }
  return "";
}

TEST(CaseFile, SyntaxErrorsGiveLineAndColumn) {
  // The unexpected character: the 'x' at line 2, column 12.
  EXPECT_EQ(error_of("{\"name\": \"t\",\n  \"plant\": x}")
                .rfind("src: line 2 column 12: JSON syntax error", 0),
            0u);
  // A key after a missing comma: the quote that opens it, line 3 column 1.
  EXPECT_EQ(error_of("{\n\"name\": \"t\"\n\"plant\": 1}").rfind("src: line 3 column 1: ", 0), 0u);
  // Columns count characters, not bytes: "é" is two bytes in UTF-8.
  EXPECT_EQ(error_of("{\"description\": \"\xc3\xa9\", ]}").rfind("src: line 1 column 22: ", 0), 0u);
  // Text after the document.
  EXPECT_EQ(error_of("{\"name\": \"t\"} x").rfind("src: line 1 column 15: ", 0), 0u);
}

TEST(CaseFile, SolverNamesWithoutARegistry) {
  auto text = [](const std::string& solvers) {
    return with(kPlant + ", " + kLeadLag +
                ", \"interconnection\": {\"feedback_sign\": -1}, \"run\": [{\"task\": "
                "\"realize\", \"solvers\": " +
                solvers + "}]");
  };
  const CaseFile c = parse_case_json(text("[\"any:thing\", \"ipopt\"]"), "free");
  EXPECT_EQ(std::get<RealizeTask>(c.tasks[0]).solvers,
            (std::vector<std::string>{"any:thing", "ipopt"}));
  const CaseFile all = parse_case_json(text("\"all\""), "free");
  EXPECT_EQ(std::get<RealizeTask>(all.tasks[0]).solvers, std::vector<std::string>{"all"});
  EXPECT_NE(error_of(text("[\"nlopt:\"]")).find("src: run[0].solvers[0]: malformed solver"),
            std::string::npos);
  // With the registry, "all" is every registered solver and unknown names are refused.
  const CaseFile reg = parse_case_json(text("\"all\""), "reg", registry());
  EXPECT_EQ(std::get<RealizeTask>(reg.tasks[0]).solvers, solver_names());
  EXPECT_NE(error_of(text("[\"any:thing\"]"), registry()).find("unknown solver \"any:thing\""),
            std::string::npos);
}

TEST(CaseFile, UnreadableFile) {
  const std::string path = kBad + "does-not-exist.json";
  try {
    parse_case_file(path);
    FAIL() << "no exception";
  } catch (const CaseFileError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": no such file");
    EXPECT_EQ(e.source(), path);
    EXPECT_EQ(e.field(), "");
  }
  EXPECT_THROW(parse_case_file(kBad), CaseFileError);  // a directory
}

TEST(CaseFile, ErrorsAreInvalidArgumentAndOneLine) {
  // A key holding a newline stays one line in what().
  const std::string e = error_of(with(kPlant + ", \"a\\nb\": 1"));
  EXPECT_EQ(e.find('\n'), std::string::npos);
  EXPECT_NE(e.find("src: a\\nb: unknown key"), std::string::npos);
  EXPECT_THROW(parse_case_json("[]", "src"), InvalidArgument);
}

struct Expectation {
  std::string file, field, message;
  bool at_run = false;  ///< the fourth column "run": refused by require_runnable_tasks only
};

std::vector<Expectation> expectations() {
  std::ifstream in(kBad + "expected.txt");
  std::vector<Expectation> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const std::size_t a = line.find('\t'), b = line.find('\t', a + 1);
    if (a == std::string::npos || b == std::string::npos) {
      ADD_FAILURE() << "malformed line in expected.txt: " << line;
      continue;
    }
    const std::size_t c = line.find('\t', b + 1);
    const std::string when = c == std::string::npos ? "" : line.substr(c + 1);
    if (!when.empty() && when != "run") ADD_FAILURE() << "unknown fourth column: " << line;
    out.push_back({line.substr(0, a), line.substr(a + 1, b - a - 1),
                   line.substr(b + 1, c == std::string::npos ? std::string::npos : c - b - 1),
                   when == "run"});
  }
  return out;
}

// Peak resident memory of this process, MB.
double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;
}

// 1 MB of any shape is refused or parsed without growing: deep nesting (which cost memory
// quadratic in the depth, 4.6 GB for 100 KB) is refused at 32 levels, naming where; wide arrays,
// many keys and long strings fail on their first wrong field. The ceilings are the issue's 200 MB
// over the process's earlier peak (each shape measured at under 34 MB for the whole keel run) and
// 2 s per shape.
TEST(CaseFile, MegabyteFilesOfAnyShapeStayCheap) {
  const std::size_t n = 1000000;
  const std::string deep_arrays = std::string(n / 2, '[') + std::string(n / 2, ']');
  std::string deep_objects;
  for (std::size_t i = 0; i < n / 5; ++i) deep_objects += "{\"a\":";
  deep_objects += "0" + std::string(n / 5, '}');
  std::string wide = "{\"name\":\"w\",\"plant\":{\"type\":\"state_space\",\"A\":[0";
  while (wide.size() < n) wide += ",0";
  wide += "]}}";
  std::string keys = "{\"k0\":0";
  for (std::size_t i = 1; keys.size() < n; ++i) keys += ",\"k" + std::to_string(i) + "\":0";
  keys += "}";
  const std::string long_name = "{\"name\":\"" + std::string(n, 'a') + "\"}";
  struct Shape {
    const char* name;
    const std::string& text;
    std::string field, message;
  };
  const std::string deep32 = [] {
    std::string p;
    for (int i = 0; i < 32; ++i) p += "[0]";
    return p;
  }();
  const std::string a32 = [] {
    std::string p = "a";
    for (int i = 1; i < 32; ++i) p += ".a";
    return p;
  }();
  const std::vector<Shape> shapes = {
      {"deep arrays", deep_arrays, deep32, "nested deeper than 32 levels of arrays and objects"},
      {"deep objects", deep_objects, a32, "nested deeper than 32 levels"},
      {"wide array", wide, "plant.A[0]", "expected a row"},
      {"many keys", keys, "k0", "unknown key"},
      {"long string", long_name, "name", "expected at most 100"}};
  const double before = peak_rss_mb();
  for (const Shape& shape : shapes) {
    const auto t0 = std::chrono::steady_clock::now();
    try {
      parse_case_json(shape.text, "big.json", {});
      ADD_FAILURE() << shape.name << ": parsed";
    } catch (const CaseFileError& e) {
      EXPECT_EQ(e.field(), shape.field) << shape.name;
      EXPECT_NE(e.message().find(shape.message), std::string::npos)
          << shape.name << ": " << e.what();
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(peak_rss_mb() - before, 200.0) << shape.name;
    // The issue's 2 s (each shape takes under 0.1 s here); the sanitizers run several times slower.
    if (!test::kInstrumented) EXPECT_LT(seconds, 2.0) << shape.name;
  }
}

// A sparse plant of 10^6 entries (a 20 MB file): parsed
// within 400 bytes of memory per entry (about 215 measured here; 250 for the whole `keel analyze`
// process that reads such a file and refuses its last field: 0.25 GB for 10^6 entries, 2.4 GB for
// 10^7) and within 10 s (1.7 s measured; 22 s for 10^7 entries). Under the sanitizers 10^5
// entries are parsed and checked, without the ceilings.
TEST(CaseFile, AMillionSparseEntriesStayWithinTheirCeiling) {
  const int n = test::kInstrumented ? 100000 : 1000000;
  std::string text =
      "{\"name\": \"sp\", \"plant\": {\"type\": \"sparse_state_space\", \"states\": " +
      std::to_string(n) + ", \"inputs\": 1, \"outputs\": 1, \"A\": [";
  for (int i = 0; i < n; ++i) {
    if (i > 0) text += ",";
    text += "[" + std::to_string(i) + "," + std::to_string(i) + ",-" + std::to_string(1 + i % 7) +
            ".5]";
  }
  text += "], \"B\": [[0,0,1]], \"C\": [[0,0,1]]}}";
  const double before = peak_rss_mb();
  const auto t0 = std::chrono::steady_clock::now();
  const CaseFile c = parse_case_json(text, "sparse.json", {});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double bytes_per_entry = (peak_rss_mb() - before) * 1048576.0 / n;
  ASSERT_TRUE(c.sparse_plant.has_value());
  const SparseMatrixD& A = c.sparse_plant->A();
  ASSERT_EQ(A.nonZeros(), n);
  for (int i : {0, 1, 6, n / 2, n - 1}) EXPECT_EQ(A.coeff(i, i), -(1 + i % 7) - 0.5) << i;
  // The ceilings hold for the plain build; the sanitizers' allocator pads and quarantines every
  // block (about 1 KB per entry there) and runs several times slower.
  if (!test::kInstrumented) {
    EXPECT_LT(bytes_per_entry, 400.0);
    EXPECT_LT(seconds, 10.0);
  }
  std::cout << "  " << n << " sparse entries: " << seconds << " s, " << bytes_per_entry
            << " bytes of peak memory per entry\n";
}

// A file over kMaxCaseFileBytes is refused from its size, before anything is read (a sparse
// file of 256 MiB + 1 byte: no disk space used, no memory).
TEST(CaseFile, FilesOverTheSizeLimitAreRefusedBeforeReading) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("keel-size-limit-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path big = dir / "big.json";
  std::ofstream(big) << "{";
  std::filesystem::resize_file(big, kMaxCaseFileBytes + 1);
  const double before = peak_rss_mb();
  try {
    parse_case_file(big.string());
    ADD_FAILURE() << "parsed";
  } catch (const CaseFileError& e) {
    EXPECT_EQ(e.field(), "");
    EXPECT_EQ(e.message(),
              "a file of 268435457 bytes, more than the 268435456 (256 MiB) a case file may have");
  }
  EXPECT_LT(peak_rss_mb() - before, 10.0);
  std::filesystem::resize_file(big, 100);  // at the limit and below: read (and refused as JSON)
  EXPECT_THROW(parse_case_file(big.string()), CaseFileError);
  std::filesystem::remove_all(dir);
}

TEST(CaseFile, EveryMalformedFileGivesItsOneLineError) {
  KEEL_REQUIRE_SOLVERS("ipopt", "nlopt:lbfgs", "ceres:lbfgs");
  const std::vector<Expectation> expected = expectations();
  std::set<std::string> listed, present;
  for (const Expectation& e : expected) {
    EXPECT_TRUE(listed.insert(e.file).second) << e.file << " listed twice";
  }
  for (const auto& entry : std::filesystem::directory_iterator(kBad)) {
    if (entry.path().extension() == ".json") present.insert(entry.path().filename().string());
  }
  EXPECT_EQ(listed, present) << "every file in tests/cases/bad/ needs one line in expected.txt";
  EXPECT_GE(present.size(), 25u);
  for (const Expectation& e : expected) {
    SCOPED_TRACE(e.file);
    const std::string path = kBad + e.file;
    try {
      const CaseFile c = parse_case_file(path, registry());
      if (e.at_run) {
        // It parses (every study of the loop takes it); running its tasks is refused.
        require_runnable_tasks(c);
        ADD_FAILURE() << e.file << ": its tasks were accepted";
      } else {
        ADD_FAILURE() << e.file << " parsed without error";
      }
    } catch (const CaseFileError& error) {
      const std::string what = error.what();
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
      EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
      EXPECT_EQ(error.field(), e.field) << what;
      EXPECT_EQ(what.rfind(path + ": " + e.field + ": ", 0), 0u) << what;
      EXPECT_NE(error.message().find(e.message), std::string::npos)
          << what << "\n  expected to contain: " << e.message;
    } catch (const std::exception& other) {
      ADD_FAILURE() << e.file << ": not a CaseFileError: " << other.what();
    }
  }
}

}  // namespace
}  // namespace keel

namespace keel {
namespace {

// problems/cases/chain-1000.json (written by scripts/make-chain-case.sh, an awk implementation of
// the chain) holds the same plant as models::mass_spring_chain and the controller of the large
// suite.
TEST(CaseFileSparse, ChainFileEqualsTheGenerator) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
  const CaseFile c = load("chain-1000.json");
  ASSERT_TRUE(c.sparse_plant.has_value());
  const SparseStateSpace ref = models::mass_spring_chain(1000);
  const SparseStateSpace& p = *c.sparse_plant;
  ASSERT_EQ(p.order(), 1000);
  EXPECT_EQ(p.A().nonZeros(), ref.A().nonZeros());
  EXPECT_LE(MatrixXd(p.A() - ref.A()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LE(MatrixXd(p.B() - ref.B()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LE(MatrixXd(p.C() - ref.C()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(p.sample_time(), 0.0);
  // Effective controller: the file's, negated (feedback_sign -1).
  expect_same_model(*c.controller, models::passive_lowpass_controller(3, 0.5, 0.5, 5.0), 1e-15);
  // At most dense_plant_limit states the dense copy is kept, equal to the sparse one.
  expect_same_model(c.plant, p.to_dense(), 0.0);
  EXPECT_EQ(&dense_case_plant(c, "test"), &c.plant);
  EXPECT_EQ(c.tasks.size(), 3u);
}

TEST(CaseFileSparse, LargerThanTheDenseLimitKeepsNoDenseCopy) {
  KEEL_REQUIRE_SOLVERS("nlopt:lbfgs", "nlopt:slsqp");
  CaseFileOptions o = registry();
  o.dense_plant_limit = 500;
  const CaseFile c = parse_case_file(kCases + "chain-1000.json", o);
  EXPECT_EQ(c.plant.order(), 0);
  EXPECT_EQ(c.plant.inputs(), 1);
  EXPECT_EQ(c.plant.outputs(), 1);
  try {
    dense_case_plant(c, "keel certify");
    FAIL() << "no exception";
  } catch (const CaseFileError& e) {
    EXPECT_EQ(std::string(e.what()),
              kCases +
                  "chain-1000.json: plant: 1000 states in sparse_state_space form; keel certify "
                  "needs the dense plant, which is kept only up to 500 states");
  }
  EXPECT_THROW(case_models_at(c, 0.0), CaseFileError);
}

// The selection of outputs and inputs, the sign and a discrete sample time act on a sparse plant
// as on the same plant written densely (the dense parser is the reference).
TEST(CaseFileSparse, SelectionSignAndSampleTimeMatchTheDenseForm) {
  const std::string sparse =
      R"({"type": "sparse_state_space", "states": 3, "inputs": 2, "outputs": 2, "sample_time": 0.1,
          "A": [[0, 0, 0.5], [1, 1, 0.25], [2, 2, -0.5], [0, 2, 0.1], [2, 1, 0.2]],
          "B": [[0, 0, 1], [1, 1, 2], [2, 0, 3]],
          "C": [[0, 1, 4], [1, 2, 5], [1, 0, 6]], "D": [[0, 7], [0, 0]]})";
  const std::string dense =
      R"({"type": "state_space", "sample_time": 0.1,
          "A": [[0.5, 0, 0.1], [0, 0.25, 0], [0, 0.2, -0.5]], "B": [[1, 0], [0, 2], [3, 0]],
          "C": [[0, 4, 0], [6, 0, 5]], "D": [[0, 7], [0, 0]]})";
  auto file = [](const std::string& plant) {
    return "{\"name\": \"s\", \"plant\": " + plant +
           ", \"controller\": {\"type\": \"state_space\", \"A\": [[0.3]], \"B\": [[1]], \"C\": "
           "[[-0.2]], \"sample_time\": 0.1}, \"interconnection\": {\"feedback_sign\": -1, "
           "\"measured_outputs\": [1], \"actuated_inputs\": [0]}}";
  };
  const CaseFile s = parse_case_json(file(sparse), "sparse");
  const CaseFile d = parse_case_json(file(dense), "dense");
  ASSERT_TRUE(s.sparse_plant.has_value());
  EXPECT_FALSE(d.sparse_plant.has_value());
  expect_same_model(s.sparse_plant->to_dense(), d.plant, 0.0);
  expect_same_model(s.plant, d.plant, 0.0);
  expect_same_model(*s.controller, *d.controller, 0.0);
  EXPECT_EQ(s.sample_time, 0.1);
  // Output 1 and input 0 connect D(1, 0) = 0; output 0 with input 1 would connect D = 7.
  std::string bad = file(sparse);
  const std::string sel = "\"measured_outputs\": [1], \"actuated_inputs\": [0]";
  bad.replace(bad.find(sel), sel.size(), "\"measured_outputs\": [0], \"actuated_inputs\": [1]");
  EXPECT_NE(
      error_of(bad).find("src: plant.D[0][1]: 7, but the closed loop needs a strictly proper"),
      std::string::npos)
      << error_of(bad);
}

TEST(CaseFileSparse, LqrIsRefused) {
  const std::string text =
      R"({"name": "s", "plant": {"type": "sparse_state_space", "states": 1, "inputs": 1,
          "outputs": 1, "A": [[0, 0, -1]], "B": [[0, 0, 1]], "C": [[0, 0, 1]]},
          "lqr": {"Q": [1], "R": [1], "x0": [1]}})";
  EXPECT_NE(error_of(text).find("src: lqr: not available with a sparse_state_space plant"),
            std::string::npos)
      << error_of(text);
}

}  // namespace
}  // namespace keel
