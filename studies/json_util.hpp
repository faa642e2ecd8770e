// JSON helpers shared by the report writers: numbers (non-finite -> null, table text), vectors,
// matrices (as arrays of rows) and eigenvalue lists.
#pragma once

#include <algorithm>
#include <cmath>
#include <complex>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include "synthesis/eigen.hpp"

namespace keel::studies {

/// A JSON number for a report table, `digits` significant digits; "-" when v is not a number.
inline std::string number_text(const nlohmann::json& v, int digits = 3) {
  if (!v.is_number()) return "-";
  std::ostringstream os;
  os << std::setprecision(digits) << v.get<double>();
  return os.str();
}

/// v, or null when v is NaN or infinite (JSON has no such numbers).
inline nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

inline nlohmann::json vector_json(const Eigen::Ref<const Eigen::VectorXd>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

/// M as an array of rows.
inline nlohmann::json matrix_json(const Eigen::Ref<const Eigen::MatrixXd>& M) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) rows.push_back(vector_json(M.row(i).transpose()));
  return rows;
}

/// Inverse of matrix_json (rows of equal length).
inline Eigen::MatrixXd matrix_from_json(const nlohmann::json& rows) {
  const Eigen::Index r = static_cast<Eigen::Index>(rows.size());
  const Eigen::Index c = r ? static_cast<Eigen::Index>(rows[0].size()) : 0;
  Eigen::MatrixXd M(r, c);
  for (Eigen::Index i = 0; i < r; ++i)
    for (Eigen::Index j = 0; j < c; ++j) M(i, j) = rows[i][j].get<double>();
  return M;
}

/// Eigenvalues as [re, im] pairs sorted by decreasing real part (ties within 1e-9 relative),
/// then decreasing imaginary part.
inline nlohmann::json poles_json(const Eigen::Ref<const Eigen::VectorXcd>& p) {
  using cd = std::complex<double>;
  std::vector<cd> v(p.data(), p.data() + p.size());
  std::sort(v.begin(), v.end(), [](cd a, cd b) {
    if (std::abs(a.real() - b.real()) > 1e-9 * (1.0 + std::abs(a.real())))
      return a.real() > b.real();
    return a.imag() > b.imag();
  });
  nlohmann::json out = nlohmann::json::array();
  for (cd z : v) out.push_back({z.real(), z.imag()});
  return out;
}

}  // namespace keel::studies
