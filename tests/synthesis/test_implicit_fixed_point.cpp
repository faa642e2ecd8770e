// The fixed-point implementation of the implicit form (synthesis/implicit_fixed_point.hpp): the
// generated C is bit-exact with the simulator for every structure, the simulator follows the
// exact (double) controller to within its rounding, and bad formats are refused.
#include "synthesis/implicit_fixed_point.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "codegen_util.hpp"
#include "loop_util.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/implicit_form.hpp"

namespace keel {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// The structures of one controller: state space and delta for any, the transfer-function ones
// for SISO controllers.
std::vector<ImplicitForm> ifp_forms(const StateSpace& c) {
  std::vector<ImplicitForm> forms{state_space_form(c), delta_form(c, 1.0 / 16)};
  if (c.is_siso()) {
    const TransferFunction tf = to_transfer_function(c);
    const Index n = c.order();
    forms.push_back(dfiit_form(tf));
    forms.push_back(rho_dfiit_form(tf, VectorXd::Constant(n, 0.875), VectorXd::Constant(n, 0.25)));
  }
  return forms;
}

std::vector<StateSpace> ifp_controllers() {
  std::mt19937 rng(41);
  std::vector<StateSpace> c;
  // The UH-60 pitch-hold controller at h = 0.001 s has its integrator pole at z = 1: its bounds
  // grow with the horizon, and it saturates on long inputs, which the C must match as well.
  c.push_back(discretize(test::uh60_companion_controller(), 0.001, Discretization::Tustin));
  c.push_back(
      discretize(test::random_system(rng, 3, 1, 1, true, true), 0.05, Discretization::Tustin));
  c.push_back(
      discretize(test::random_system(rng, 4, 2, 3, true, true), 0.05, Discretization::Tustin));
  return c;
}

TEST(ImplicitFixedPoint, GeneratedCIsBitExactWithTheSimulatorForEveryStructure) {
  if (!codegen_test::have_cc()) GTEST_SKIP() << "no C compiler (cc)";
  std::mt19937 rng(7);
  int compared = 0;
  for (const StateSpace& c : ifp_controllers()) {
    for (const ImplicitForm& f : ifp_forms(c)) {
      // Word lengths 16 and 24 in turn (one C compile per structure keeps the test short).
      for (int W : {compared % 2 == 0 ? 16 : 24}) {
        ImplicitFixedPoint sim(f, implicit_formats(f, W, 1.0));
        const codegen_test::fs::path dir = codegen_test::fresh_dir("sif");
        codegen_test::write(dir / "controller.c", generate_implicit_form_c(sim, "ctl"));
        codegen_test::write(dir / "main.c",
                            codegen_test::fixed_main("int32_t", static_cast<long>(c.inputs()),
                                                     static_cast<long>(c.outputs())));
        // 3000 steps: random values over the input's whole range, then runs of full-scale
        // values of one sign (the integrator's worst case, which saturates).
        const int steps = 3000;
        const FixedPointFormat ef = sim.formats().e[0];
        std::uniform_int_distribution<long> any(ef.min_integer(), ef.max_integer());
        std::ostringstream input;
        std::vector<VectorXi64> inputs;
        input << steps << "\n";
        for (int k = 0; k < steps; ++k) {
          VectorXi64 e(c.inputs());
          for (Index j = 0; j < e.size(); ++j) {
            e[j] = k < 2000 ? any(rng) : ((k / 250) % 2 ? ef.max_integer() : ef.min_integer());
            input << e[j] << " ";
          }
          input << "\n";
          inputs.push_back(e);
        }
        codegen_test::write(dir / "input.txt", input.str());
        ASSERT_TRUE(codegen_test::compile_and_run(dir)) << "see " << dir;
        std::ifstream out(dir / "output.txt");
        long mismatches = 0;
        for (int k = 0; k < steps; ++k) {
          const VectorXi64 u = sim.step(inputs[static_cast<std::size_t>(k)]);
          for (Index i = 0; i < u.size(); ++i) {
            long v = 0;
            ASSERT_TRUE(static_cast<bool>(out >> v)) << f.structure << " step " << k;
            mismatches += v != u[i];
          }
        }
        EXPECT_EQ(mismatches, 0) << f.structure << ", W = " << W << ", order " << c.order();
        codegen_test::fs::remove_all(dir);
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 4 + 4 + 2);
}

// x(k+1) = A x + B e, u = C x + D e in double, the exact controller.
std::vector<VectorXd> ifp_exact_run(const StateSpace& c, const std::vector<VectorXd>& e) {
  VectorXd x = VectorXd::Zero(c.order());
  std::vector<VectorXd> u;
  for (const VectorXd& ek : e) {
    u.push_back(c.C() * x + c.D() * ek);
    x = c.A() * x + c.B() * ek;
  }
  return u;
}

// The signals' rounding is all that separates the integer program from the same coefficients in
// double: the simulator's outputs follow the double run of its rounded coefficients to within
// a few least significant bits' worth, 2^12 times closer at 28 bits than at 16.
TEST(ImplicitFixedPoint, FollowsTheExactControllerToWithinItsRounding) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> unit(-0.9, 0.9);
  const std::vector<StateSpace> controllers = ifp_controllers();
  for (std::size_t ci = 1; ci < controllers.size(); ++ci) {  // the stable ones
    const StateSpace& c = controllers[ci];
    std::vector<VectorXd> e;
    for (int k = 0; k < 2000; ++k) {
      VectorXd v(c.inputs());
      for (Index j = 0; j < v.size(); ++j) v[j] = unit(rng);
      e.push_back(v);
    }
    double scale = 0.0;
    for (const VectorXd& u : ifp_exact_run(c, e)) scale = std::max(scale, u.cwiseAbs().maxCoeff());
    for (const ImplicitForm& f : ifp_forms(c)) {
      double error16 = 0.0, error28 = 0.0;
      for (int W : {16, 28}) {
        ImplicitFixedPoint sim(f, implicit_formats(f, W, 1.0));
        const std::vector<VectorXd> exact =
            ifp_exact_run(f.with_z(sim.quantized_z()).state_space(), e);
        double worst = 0.0;
        for (std::size_t k = 0; k < e.size(); ++k) {
          worst = std::max(worst, (sim.step_real(e[k]) - exact[k]).cwiseAbs().maxCoeff());
        }
        for (long s : sim.saturations()) EXPECT_EQ(s, 0) << f.structure << ", W = " << W;
        (W == 16 ? error16 : error28) = worst;
      }
      // 28 bits: within 1e-3 of the output's range, and 2^12 = 4096 times smaller least
      // significant bits than at 16 make the error at least 256 times smaller. (The DFIIt's
      // roundoff is 50-500 times the other structures' on these controllers: 0.4 at 16 bits.)
      std::cout << "  " << f.structure << ", order " << c.order() << ": max |u - u_exact| "
                << error16 << " at 16 bits, " << error28 << " at 28 (outputs up to " << scale
                << ")\n";
      EXPECT_LT(error28, 1e-3 * scale) << f.structure;
      EXPECT_LT(error28, error16 / 256) << f.structure;
      EXPECT_GT(error16, 0.0) << f.structure;
    }
  }
}

TEST(ImplicitFixedPoint, BadFormatsAreRefusedNamingTheField) {
  std::mt19937 rng(4);
  const StateSpace c =
      discretize(test::random_system(rng, 2, 1, 1, true, true), 0.05, Discretization::Tustin);
  const ImplicitForm f = delta_form(c, 0.5);
  ImplicitFormats fm = implicit_formats(f, 16, 1.0);
  fm.x.pop_back();
  try {
    ImplicitFixedPoint sim(f, fm);
    ADD_FAILURE() << "one state format short accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_TRUE(test::contains(e.what(), "x has 1 formats, expected 2")) << e.what();
  }
  fm = implicit_formats(f, 16, 1.0);
  fm.coefficient_bits = 40;
  EXPECT_THROW(ImplicitFixedPoint(f, fm), InvalidArgument);
  EXPECT_THROW(implicit_formats(f, 16, 0.0), InvalidArgument);
  EXPECT_THROW(implicit_formats(f, 40, 1.0), InvalidArgument);
  ImplicitFixedPoint sim(f, implicit_formats(f, 16, 1.0));
  EXPECT_THROW(sim.step(VectorXi64::Zero(2)), InvalidArgument);
  EXPECT_THROW(generate_implicit_form_c(sim, "1bad"), InvalidArgument);
}

}  // namespace
}  // namespace keel
