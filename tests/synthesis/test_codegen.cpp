// Generated C code: written to a temporary directory, compiled with the system C compiler (`cc`)
// and run on 1,000 steps of a seeded input sequence read from a file; its outputs must equal the
// bit-exact simulator's (integers) or FloatingPointController(23)'s (floats) exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "codegen_util.hpp"
#include "models/uh60.hpp"
#include "synthesis/codegen.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/finite_precision.hpp"
#include "synthesis/realization.hpp"
#include "test_util.hpp"

namespace keel {
namespace {

namespace fs = std::filesystem;
using namespace codegen_test;
constexpr int kSteps = 1000;

// Controller in a fixed-point variant: C output vs FixedPointController, integer for integer.
void check_fixed(const StateSpace& k, int W, FixedPointCodeVariant variant, Rounding r,
                 double amplitude, const std::string& name) {
  const QuantizedRealization q = quantize_realization(k, coefficient_formats(k, W), r);
  SignalFormats s = signal_formats(k, W, 0.5);
  s.rounding = r;
  s.accumulator_bits = variant == FixedPointCodeVariant::Int16 ? 32 : 64;
  FixedPointController sim(q, s);
  const fs::path dir = fresh_dir(name);
  // main.c includes controller.c (one translation unit; the file is also compiled alone).
  write(dir / "controller.c", generate_fixed_point_c(sim, variant, "ctl"));
  const std::string word = variant == FixedPointCodeVariant::Int16 ? "int16_t" : "int32_t";
  write(dir / "main.c", fixed_main(word, k.inputs(), k.outputs()));
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> ud(-amplitude, amplitude);
  std::ostringstream in;
  in << kSteps << "\n";
  std::vector<VectorXi64> ys;
  for (int i = 0; i < kSteps; ++i) {
    VectorXi64 y(k.inputs());
    for (Eigen::Index j = 0; j < y.size(); ++j) {
      y[j] = quantize_value(ud(rng), s.y, r);
      in << y[j] << " ";
    }
    in << "\n";
    ys.push_back(y);
  }
  write(dir / "input.txt", in.str());
  ASSERT_TRUE(compile_and_run(dir)) << "compile or run failed, see " << (dir / "cc.log");
  // The generated file also compiles on its own, pedantic C99.
  std::string alone = "cc -std=c99 -pedantic -Wall -Wextra -Werror -Wno-unused-function -c ";
  alone.append((dir / "controller.c").string())
      .append(" -o ")
      .append((dir / "controller.o").string())
      .append(" 2>> ")
      .append((dir / "cc.log").string());
  ASSERT_EQ(std::system(alone.c_str()), 0) << "see " << (dir / "cc.log");
  std::ifstream out(dir / "output.txt");
  long mismatches = 0;
  for (int i = 0; i < kSteps; ++i) {
    const VectorXi64 u = sim.step_integer(ys[i]);
    for (Eigen::Index j = 0; j < u.size(); ++j) {
      long v = 0;
      ASSERT_TRUE(static_cast<bool>(out >> v)) << "output ended at step " << i;
      if (v != u[j]) ++mismatches;
      EXPECT_EQ(v, u[j]) << name << " step " << i << " output " << j;
      if (mismatches > 5) FAIL() << "too many mismatches";
    }
  }
  fs::remove_all(dir);
}

StateSpace uh60_discrete(const StateSpace& continuous) {
  return discretize(continuous, 0.01, Discretization::Tustin);
}

TEST(Codegen, FixedPointInt32MatchesSimulatorOnUh60Forms) {
  if (!have_cc()) GTEST_SKIP() << "no system C compiler (cc)";
  const StateSpace tf = controllable_companion(models::uh60_pitch_controller());
  check_fixed(uh60_discrete(tf), 24, FixedPointCodeVariant::Int32, Rounding::Nearest, 0.5, "tf24");
  check_fixed(uh60_discrete(tf), 32, FixedPointCodeVariant::Int32, Rounding::Truncate, 0.5,
              "tf32t");
  check_fixed(uh60_discrete(normalized_modal_form(tf).system), 20, FixedPointCodeVariant::Int32,
              Rounding::Nearest, 0.5, "nmodal20");
}

TEST(Codegen, FixedPointInt16MatchesSimulatorIncludingSaturation) {
  if (!have_cc()) GTEST_SKIP() << "no system C compiler (cc)";
  const StateSpace tf = controllable_companion(models::uh60_pitch_controller());
  check_fixed(uh60_discrete(tf), 16, FixedPointCodeVariant::Int16, Rounding::Nearest, 0.5, "tf16");
  check_fixed(uh60_discrete(balanced_realization(tf).system), 16, FixedPointCodeVariant::Int16,
              Rounding::Truncate, 0.5, "bal16t");
  // Inputs beyond the declared range +-0.5 saturate y (and then states/outputs).
  check_fixed(uh60_discrete(tf), 12, FixedPointCodeVariant::Int16, Rounding::Nearest, 3.0,
              "tf12sat");
}

TEST(Codegen, FixedPointMimoRandomRealization) {
  if (!have_cc()) GTEST_SKIP() << "no system C compiler (cc)";
  std::mt19937 rng(99);
  const StateSpace k =
      discretize(test::random_system(rng, 4, 2, 3, true, true), 0.05, Discretization::Tustin);
  check_fixed(k, 16, FixedPointCodeVariant::Int16, Rounding::Nearest, 0.5, "mimo16");
  check_fixed(k, 28, FixedPointCodeVariant::Int32, Rounding::Truncate, 0.5, "mimo28");
}

TEST(Codegen, FloatMatchesReducedMantissaSimulatorWith23Bits) {
  if (!have_cc()) GTEST_SKIP() << "no system C compiler (cc)";
  for (const bool modal : {false, true}) {
    const StateSpace tf = controllable_companion(models::uh60_pitch_controller());
    const StateSpace k = uh60_discrete(modal ? modal_form(tf).system : tf);
    const fs::path dir = fresh_dir(modal ? "float_modal" : "float_tf");
    write(dir / "controller.c", generate_float_c(k, "ctl"));
    std::ostringstream c;
    c << "#include <stdio.h>\n#include \"controller.c\"\n"
      << "int main(void) {\n  ctl_state s;\n  float y[1], u[1];\n  double v;\n  long k, steps;\n"
      << "  ctl_reset(&s);\n  if (scanf(\"%ld\", &steps) != 1) return 1;\n"
      << "  for (k = 0; k < steps; ++k) {\n    if (scanf(\"%lf\", &v) != 1) return 1;\n"
      << "    y[0] = (float)v;\n    ctl_step(&s, y, u);\n    printf(\"%a\\n\", (double)u[0]);\n"
      << "  }\n  return 0;\n}\n";
    write(dir / "main.c", c.str());
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> ud(-0.5, 0.5);
    std::ostringstream in;
    in << kSteps << "\n";
    std::vector<double> ys;
    for (int i = 0; i < kSteps; ++i) {
      const double y = static_cast<double>(static_cast<float>(ud(rng)));
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.17g\n", y);
      in << buf;
      ys.push_back(y);
    }
    write(dir / "input.txt", in.str());
    ASSERT_TRUE(compile_and_run(dir)) << "compile or run failed, see " << (dir / "cc.log");
    FloatingPointController sim(k, 23);
    std::ifstream out(dir / "output.txt");
    std::string line;
    for (int i = 0; i < kSteps; ++i) {
      ASSERT_TRUE(static_cast<bool>(std::getline(out, line)));
      const double v = std::strtod(line.c_str(), nullptr);
      const double u = sim.step(Eigen::VectorXd::Constant(1, ys[i]))[0];
      ASSERT_EQ(v, u) << (modal ? "modal" : "tf") << " step " << i;
    }
    fs::remove_all(dir);
  }
}

TEST(Codegen, RejectsVariantThatDoesNotFit) {
  const StateSpace k = uh60_discrete(controllable_companion(models::uh60_pitch_controller()));
  const QuantizedRealization q = quantize_realization(k, coefficient_formats(k, 24));
  const FixedPointController sim(q, signal_formats(k, 24, 0.5));
  EXPECT_THROW(generate_fixed_point_c(sim, FixedPointCodeVariant::Int16, "ctl"), InvalidArgument);
  EXPECT_THROW(generate_fixed_point_c(sim, FixedPointCodeVariant::Int32, "1bad"), InvalidArgument);
  EXPECT_NO_THROW(generate_fixed_point_c(sim, FixedPointCodeVariant::Int32, "ctl"));
}

}  // namespace
}  // namespace keel
