// Bit-exact fixed-point implementation of a controller in the implicit form
// (synthesis/implicit_form.hpp; docs/structures.md) and its C code: every structure (state space,
// delta, DFIIt, rho-DFIIt) runs through the same integer program, one sum of products per
// intermediate variable, new state and output:
//   t_i(k+1)  = sum_j Z(i, j) s_j          over s = (t_1 .. t_{i-1}, x(k), e(k))
//   x_i(k+1)  = sum_j Z(l + i, j) s_j      over s = (t(k+1), x(k), e(k))
//   u_i(k)    = sum_j Z(l + n + i, j) s_j
// Each product of a coefficient (its block's format) and a signal (its own format) is exact in
// 64 bits; products are aligned to the row's accumulator format (left shifts exact, right shifts
// rounded; the accumulator keeps the largest product fractional bits unless the worst-case sum
// would not fit 63 bits), summed exactly, and the sum rounded once to the target's format and
// saturated.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "synthesis/eigen.hpp"

#include "synthesis/finite_precision.hpp"
#include "synthesis/implicit_form.hpp"

namespace keel {

/// Formats of an implicit-form implementation: one word length for every coefficient (each of
/// Z's nine blocks gets its own fractional bits by coefficient_format), and one format per signal.
struct ImplicitFormats {
  int coefficient_bits = 16;        ///< W of the coefficients, 2..32
  std::vector<FixedPointFormat> e;  ///< per input (p), word length <= 32
  std::vector<FixedPointFormat> t;  ///< per intermediate variable (l)
  std::vector<FixedPointFormat> x;  ///< per state (n)
  std::vector<FixedPointFormat> u;  ///< per output (m)
  Rounding rounding = Rounding::Nearest;
};

/// Per-signal bounds for |e_j| <= 1: the l1 norm over `horizon` steps of the impulse response
/// from e to each t_i, x_i and u_i (in that order, l + n + m values), from the equivalent state
/// space. Exact bounds for a stable controller whose response has decayed within the horizon;
/// not a certificate (docs/wcpg.md gives certified ones).
Eigen::VectorXd implicit_signal_bounds(const ImplicitForm& form, int horizon = 2000);

/// Formats with word length W for every signal: e with F = W - 1 - ceil(log2 e_max), and
/// t, x, u with the most significant bit of e_max times implicit_signal_bounds, plus guard_bits.
ImplicitFormats implicit_formats(const ImplicitForm& form, int word_length, double e_max,
                                 int guard_bits = 1, int horizon = 2000);

/// One sum of products of the integer program.
struct ImplicitTerm {
  int source = 0;                ///< index into (t, x, e): 0..l-1, l..l+n-1, l+n..l+n+p-1
  std::int64_t coefficient = 0;  ///< the quantized coefficient, in `coefficient_bits` format
  int shift = 0;                 ///< product fractional bits - accumulator's (> 0: right, rounded)
};
struct ImplicitRow {
  std::vector<ImplicitTerm> terms;  ///< nonzero coefficients only, in column order of Z
  int accumulator_bits = 0;         ///< fractional bits of the accumulator
  int result_shift = 0;             ///< accumulator's - target's fractional bits
  FixedPointFormat target;          ///< format of t_i, x_i or u_i
};

/// The bit-exact simulator. The state starts at 0.
class ImplicitFixedPoint {
 public:
  /// InvalidArgument for formats of the wrong count, invalid formats, signal word lengths above
  /// 32 or a coefficient word length outside 2..32.
  ImplicitFixedPoint(const ImplicitForm& form, ImplicitFormats formats);

  void reset();
  /// Integer level: e as integers in its formats; returns u in its formats.
  VectorXi64 step(const VectorXi64& e);
  /// Real level: e rounded into its formats (saturating), one step, u as reals.
  Eigen::VectorXd step_real(const Eigen::VectorXd& e);

  const ImplicitForm& form() const { return form_; }
  const ImplicitFormats& formats() const { return f_; }
  /// Rows in evaluation order: t_1 .. t_l, x_1(k+1) .. x_n(k+1), u_1 .. u_m.
  const std::vector<ImplicitRow>& rows() const { return rows_; }
  /// The quantized coefficients as reals: Z with every used entry rounded (J's unit diagonal,
  /// which is implicit, kept), so form().with_z(quantized_z()) is the implemented form.
  const Eigen::MatrixXd& quantized_z() const { return zq_; }
  const VectorXi64& state() const { return x_; }
  /// Saturations so far, per row (same order as rows()).
  const std::vector<long>& saturations() const { return saturations_; }

 private:
  ImplicitForm form_;
  ImplicitFormats f_;
  std::vector<ImplicitRow> rows_;
  Eigen::MatrixXd zq_;
  VectorXi64 x_;
  std::vector<long> saturations_;
};

/// C99 source of the simulator's integer program for prefix P (a C identifier):
///   typedef struct { int32_t x[n]; } P_state;
///   void P_reset(P_state* s);
///   void P_step(P_state* s, const int32_t e[p], int32_t u[m]);
/// int64_t products and accumulators, shifts written as floor divisions and multiplications (no
/// implementation-defined behaviour); bit-exact with ImplicitFixedPoint::step.
std::string generate_implicit_form_c(const ImplicitFixedPoint& implementation,
                                     const std::string& prefix);

}  // namespace keel
