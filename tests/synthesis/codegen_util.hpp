// Helpers of the generated-C tests (test_codegen.cpp, test_wcpg.cpp): a fresh temporary folder,
// a driver main() for the fixed-point code, and compile-and-run with the system C compiler.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

namespace keel::codegen_test {

namespace fs = std::filesystem;
inline bool have_cc() {
  return std::system("cc --version >/dev/null 2>&1") == 0;
}

inline fs::path fresh_dir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() /
      (std::string("keel_codegen_").append(name).append("_") +
       std::to_string(static_cast<long>(::testing::UnitTest::GetInstance()->random_seed())) + "_" +
       std::to_string(std::random_device{}()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

inline void write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

inline std::string fixed_main(const std::string& word, long p, long m) {
  std::ostringstream c;
  c << "#include <stdio.h>\n#include <stdint.h>\n"
    << "#include \"controller.c\"\n"
    << "int main(void) {\n  ctl_state s;\n  " << word << " y[" << p << "], u[" << m
    << "];\n  long k, steps, v;\n  int j;\n  ctl_reset(&s);\n"
    << "  if (scanf(\"%ld\", &steps) != 1) return 1;\n"
    << "  for (k = 0; k < steps; ++k) {\n"
    << "    for (j = 0; j < " << p << "; ++j) { if (scanf(\"%ld\", &v) != 1) return 1; y[j] = ("
    << word << ")v; }\n"
    << "    ctl_step(&s, y, u);\n"
    << "    for (j = 0; j < " << m << "; ++j) printf(\"%ld \", (long)u[j]);\n"
    << "    printf(\"\\n\");\n  }\n  return 0;\n}\n";
  return c.str();
}

// Compiles dir/main.c (which includes controller.c from dir) to dir/run with cc, C99, no FP
// contraction, and runs it with dir/input.txt on stdin and dir/output.txt as stdout; compiler
// messages go to dir/cc.log. True when both steps succeed.
inline bool compile_and_run(const fs::path& dir) {
  std::string cmd = "cc -std=c99 -O2 -ffp-contract=off -Wall -o ";
  cmd.append((dir / "run").string())
      .append(" ")
      .append((dir / "main.c").string())
      .append(" -I")
      .append(dir.string())
      .append(" 2> ")
      .append((dir / "cc.log").string());
  if (std::system(cmd.c_str()) != 0) return false;
  std::string run = (dir / "run").string();
  run.append(" < ")
      .append((dir / "input.txt").string())
      .append(" > ")
      .append((dir / "output.txt").string());
  return std::system(run.c_str()) == 0;
}

}  // namespace keel::codegen_test
