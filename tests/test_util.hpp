// Shared helpers for keel's tests: seeded random matrices and systems.
#pragma once

#include <algorithm>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

#include "base/error.hpp"
#include "synthesis/eigen.hpp"

#include "synthesis/state_space.hpp"
#include "test_paths.hpp"

namespace keel::test {

/// The element of `items` whose `name` member is `name`; std::out_of_range if there is none.
template <class T>
const T& named(const std::vector<T>& items, const std::string& name) {
  const auto it =
      std::find_if(items.begin(), items.end(), [&](const T& item) { return item.name == name; });
  if (it == items.end()) throw std::out_of_range("no element named '" + name + "'");
  return *it;
}

/// Whether `part` occurs in `text` (error-message checks).
inline bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

/// True in the sanitizer and fuzzer builds (KEEL_TEST_INSTRUMENTED, tests/CMakeLists.txt), where
/// Eigen-heavy code runs 10 to 40 times slower: the largest tests then take smaller sizes or fewer
/// inputs (the same code paths) so that each stays under 60 s there (docs/build.md).
#if defined(KEEL_TEST_INSTRUMENTED)
inline constexpr bool kInstrumented = true;
#else
inline constexpr bool kInstrumented = false;
#endif

/// The message of the InvalidArgument `f` throws ("" when it throws none).
inline std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "";
}

/// An empty folder TMPDIR/PREFIX-PID-TEST for the running test, removed with everything in it
/// at the end of the scope.
struct ScratchDir {
  std::filesystem::path path;
  explicit ScratchDir(const std::string& prefix) {
    path = std::filesystem::temp_directory_path() /
           (prefix + "-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~ScratchDir() { std::filesystem::remove_all(path); }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
};

/// The text of a file ("" if it cannot be read).
inline std::string read_text_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

/// The walk-through check of docs/add-a-problem.md and docs/add-a-solver.md: the lines strictly
/// between "// walkthrough:begin NAME" and "// walkthrough:end NAME" of `source_file`, with the
/// indentation of the begin marker removed (a block inside a function is shown unindented), must
/// appear verbatim as a ```cpp block of `doc_file` (both relative to the repository root, found
/// from KEEL_FIXTURE_DIR). Returns "" when they do, else the reason.
inline std::string walkthrough_mismatch(const std::string& source_file, const std::string& doc_file,
                                        const std::string& name) {
  const std::filesystem::path root =
      std::filesystem::path(KEEL_FIXTURE_DIR).parent_path().parent_path();
  const std::string doc = read_text_file(root / doc_file);
  if (doc.empty()) return doc_file + " is missing or empty";
  std::istringstream in(read_text_file(root / source_file));
  std::string line, block, indent;
  bool inside = false, closed = false;
  while (!closed && std::getline(in, line)) {
    const std::size_t first = line.find_first_not_of(' ');
    const std::string text = first == std::string::npos ? "" : line.substr(first);
    if (text == "// walkthrough:begin " + name) {
      inside = true;
      indent = line.substr(0, first);
    } else if (text == "// walkthrough:end " + name) {
      closed = inside;
    } else if (inside) {
      block +=
          (line.compare(0, indent.size(), indent) == 0 ? line.substr(indent.size()) : line) + "\n";
    }
  }
  if (!closed || block.empty()) return source_file + " has no block '" + name + "'";
  if (doc.find("```cpp\n" + block + "```\n") == std::string::npos) {
    return doc_file + " does not show the '" + name + "' block of " + source_file + " verbatim";
  }
  return "";
}

/// Deterministic normal(0,1) matrix.
inline Eigen::MatrixXd random_matrix(std::mt19937& rng, Eigen::Index rows, Eigen::Index cols) {
  std::normal_distribution<double> nd(0.0, 1.0);
  Eigen::MatrixXd M(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) M(i, j) = nd(rng);
  return M;
}

/// A random well-conditioned nonsingular matrix: I + 0.3 * normal entries / sqrt(n), times a
/// random scale in [0.5, 2] per column.
inline Eigen::MatrixXd random_transform(std::mt19937& rng, Eigen::Index n) {
  std::uniform_real_distribution<double> ud(0.5, 2.0);
  Eigen::MatrixXd T = Eigen::MatrixXd::Identity(n, n) +
                      0.3 / std::sqrt(static_cast<double>(n)) * random_matrix(rng, n, n);
  for (Eigen::Index j = 0; j < n; ++j) T.col(j) *= ud(rng);
  return T;
}

/// A random continuous system whose poles are -spectral_shift + (eigenvalues of a random
/// matrix scaled to spectral radius < spectral_shift), hence stable when stable == true.
inline StateSpace random_system(std::mt19937& rng, Eigen::Index n, Eigen::Index m, Eigen::Index p,
                                bool stable = true, bool with_d = false) {
  Eigen::MatrixXd A = random_matrix(rng, n, n);
  if (stable) {
    const double rho = A.eigenvalues().cwiseAbs().maxCoeff();
    A = A / (rho + 1e-3) - 1.1 * Eigen::MatrixXd::Identity(n, n);
  }
  Eigen::MatrixXd D = with_d ? random_matrix(rng, p, m) : Eigen::MatrixXd::Zero(p, m);
  // Draws in sequence (C before B, the order GCC happened to use): the order of evaluation of
  // function arguments is unspecified, and clang drew another loop from the same seed.
  Eigen::MatrixXd C = random_matrix(rng, p, n);
  Eigen::MatrixXd B = random_matrix(rng, n, m);
  return StateSpace(A, B, C, D);
}

/// Relative difference ||a - b|| / max(||b||, tiny).
template <class M1, class M2>
double rel_diff(const M1& a, const M2& b) {
  const double nb = b.norm();
  return (a - b).norm() / (nb > 0 ? nb : 1e-300);
}

/// Sorts complex numbers by (real, imag) for comparisons of spectra.
inline Eigen::VectorXcd sorted(Eigen::VectorXcd v) {
  std::sort(v.data(), v.data() + v.size(), [](std::complex<double> a, std::complex<double> b) {
    if (std::abs(a.real() - b.real()) > 1e-9 * (1.0 + std::abs(a.real())))
      return a.real() < b.real();
    return a.imag() < b.imag();
  });
  return v;
}

/// Max over pairs of the distance between two spectra matched greedily (multisets).
inline double spectrum_distance(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b) {
  if (a.size() != b.size()) return std::numeric_limits<double>::infinity();
  std::vector<bool> used(b.size(), false);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    Eigen::Index bj = -1;
    for (Eigen::Index j = 0; j < b.size(); ++j) {
      if (used[j]) continue;
      const double d = std::abs(a[i] - b[j]);
      if (d < best) best = d, bj = j;
    }
    used[bj] = true;
    worst = std::max(worst, best);
  }
  return worst;
}

}  // namespace keel::test
