#include "synthesis/implicit_fixed_point.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "base/error.hpp"

namespace keel {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// ceil(log2 v) for v > 0.
int ifp_ceil_log2(double v) {
  int e = 0;
  const double f = std::frexp(v, &e);  // v = f 2^e, f in [0.5, 1)
  return f == 0.5 ? e - 1 : e;
}

// Z's block containing entry (i, j), as a number 0..8 (rows t, x, u; columns t, x, e).
int ifp_block(Index i, Index j, Index l, Index n) {
  const int r = i < l ? 0 : (i < l + n ? 1 : 2);
  const int c = j < l ? 0 : (j < l + n ? 1 : 2);
  return 3 * r + c;
}

void ifp_check_formats(const std::vector<FixedPointFormat>& v, Index count, const char* name) {
  if (static_cast<Index>(v.size()) != count) {
    throw InvalidArgument(std::string("implicit formats: ") + name + " has " +
                          std::to_string(v.size()) + " formats, expected " + std::to_string(count));
  }
  for (const FixedPointFormat& f : v) {
    validate_format(f, std::string("implicit formats: ") + name);
  }
}

}  // namespace

VectorXd implicit_signal_bounds(const ImplicitForm& form, int horizon) {
  if (horizon < 1) {
    throw InvalidArgument("implicit_signal_bounds: horizon " + std::to_string(horizon) +
                          ", expected >= 1");
  }
  const StateSpace ss = form.state_space();
  const Index l = form.intermediates(), n = form.states(), m = form.outputs(), p = form.inputs();
  // t(k+1) = J^-1 (M x(k) + N e(k)): outputs [t; x; u] = Cs x + Ds e.
  MatrixXd Cs(l + n + m, n), Ds(l + n + m, p);
  const MatrixXd JM =
      l > 0 ? MatrixXd(form.J.triangularView<Eigen::UnitLower>().solve(form.M)) : MatrixXd(0, n);
  const MatrixXd JN =
      l > 0 ? MatrixXd(form.J.triangularView<Eigen::UnitLower>().solve(form.N)) : MatrixXd(0, p);
  // Block by block: a comma initializer into an empty Cs (a static controller, n = 0) would
  // offset its null data pointer.
  Cs.topRows(l) = JM;
  Cs.middleRows(l, n).setIdentity();
  Cs.bottomRows(m) = ss.C();
  Ds.topRows(l) = JN;
  Ds.middleRows(l, n).setZero();
  Ds.bottomRows(m) = ss.D();
  // The state x(k) is driven by e(k - 1): its row sums start one step later, which the same
  // recursion covers (its Ds is 0).
  VectorXd bound = Ds.cwiseAbs().rowwise().sum();
  MatrixXd AkB = ss.B();
  for (int k = 1; k < horizon; ++k) {
    bound += (Cs * AkB).cwiseAbs().rowwise().sum();
    AkB = ss.A() * AkB;
  }
  return bound;
}

ImplicitFormats implicit_formats(const ImplicitForm& form, int word_length, double e_max,
                                 int guard_bits, int horizon) {
  if (!(e_max > 0.0) || !std::isfinite(e_max)) {
    throw InvalidArgument("implicit_formats: e_max " + std::to_string(e_max) + ", expected > 0");
  }
  if (guard_bits < 0) {
    throw InvalidArgument("implicit_formats: guard_bits " + std::to_string(guard_bits) +
                          ", expected >= 0");
  }
  const VectorXd b = implicit_signal_bounds(form, horizon) * e_max;
  const Index l = form.intermediates(), n = form.states(), m = form.outputs();
  const auto format_for = [&](double bound) {
    // Integer bits i with 2^i > bound (at least one value bit), the rest fractional.
    const int msb = bound > 0.0 ? ifp_ceil_log2(bound * (1.0 + 1e-12)) : 0;
    FixedPointFormat f{word_length, word_length - 1 - msb - guard_bits};
    validate_format(f, "the fixed-point format of a signal of the implicit form (bound " +
                           std::to_string(bound) + ")");
    return f;
  };
  ImplicitFormats f;
  f.coefficient_bits = word_length;
  f.e.assign(static_cast<std::size_t>(form.inputs()), format_for(e_max));
  for (Index i = 0; i < l; ++i) f.t.push_back(format_for(b[i]));
  for (Index i = 0; i < n; ++i) f.x.push_back(format_for(b[l + i]));
  for (Index i = 0; i < m; ++i) f.u.push_back(format_for(b[l + n + i]));
  for (FixedPointFormat& e : f.e) e.fractional_bits += guard_bits;  // the input needs no guard
  return f;
}

ImplicitFixedPoint::ImplicitFixedPoint(const ImplicitForm& form, ImplicitFormats formats)
    : form_(form), f_(std::move(formats)) {
  validate_implicit_form(form_);
  const Index l = form_.intermediates(), n = form_.states(), m = form_.outputs(),
              p = form_.inputs();
  if (f_.coefficient_bits < 2 || f_.coefficient_bits > 32) {
    throw InvalidArgument("implicit formats: coefficient_bits " +
                          std::to_string(f_.coefficient_bits) + ", expected 2..32");
  }
  ifp_check_formats(f_.e, p, "e");
  ifp_check_formats(f_.t, l, "t");
  ifp_check_formats(f_.x, n, "x");
  ifp_check_formats(f_.u, m, "u");
  std::vector<FixedPointFormat> sources;  // formats of (t, x, e)
  sources.insert(sources.end(), f_.t.begin(), f_.t.end());
  sources.insert(sources.end(), f_.x.begin(), f_.x.end());
  sources.insert(sources.end(), f_.e.begin(), f_.e.end());
  // Coefficients: Z with J's unit diagonal (implicit) left out, one format per block.
  MatrixXd Z = form_.Z();
  for (Index i = 0; i < l; ++i) Z(i, i) = 0.0;
  std::vector<FixedPointFormat> block_format(9);
  for (int b = 0; b < 9; ++b) {
    const Index r0 = b / 3 == 0 ? 0 : (b / 3 == 1 ? l : l + n);
    const Index rows = b / 3 == 0 ? l : (b / 3 == 1 ? n : m);
    const Index c0 = b % 3 == 0 ? 0 : (b % 3 == 1 ? l : l + n);
    const Index cols = b % 3 == 0 ? l : (b % 3 == 1 ? n : p);
    block_format[static_cast<std::size_t>(b)] =
        coefficient_format(Z.block(r0, c0, rows, cols), f_.coefficient_bits);
  }
  zq_ = MatrixXd::Zero(Z.rows(), Z.cols());
  zq_.topLeftCorner(l, l).diagonal().setConstant(-1.0);  // J's unit diagonal: implicit, exact
  for (Index i = 0; i < Z.rows(); ++i) {
    ImplicitRow row;
    row.target = i < l ? f_.t[static_cast<std::size_t>(i)]
                       : (i < l + n ? f_.x[static_cast<std::size_t>(i - l)]
                                    : f_.u[static_cast<std::size_t>(i - l - n)]);
    // Sources: t_1 .. t_{i-1} for intermediate i, all t for the others; x and e always.
    const Index t_end = i < l ? i : l;
    std::vector<int> product_bits;
    for (Index j = 0; j < Z.cols(); ++j) {
      if (j < l && j >= t_end) continue;
      if (Z(i, j) == 0.0) continue;
      const FixedPointFormat& cf = block_format[static_cast<std::size_t>(ifp_block(i, j, l, n))];
      const std::int64_t c = quantize_value(Z(i, j), cf, f_.rounding);
      if (c == 0) continue;  // rounded to zero: no product
      zq_(i, j) = std::ldexp(static_cast<double>(c), -cf.fractional_bits);
      row.terms.push_back({static_cast<int>(j), c, 0});
      product_bits.push_back(cf.fractional_bits +
                             sources[static_cast<std::size_t>(j)].fractional_bits);
    }
    // Accumulator: the largest product fractional bits, lowered until the worst case fits 62
    // bits (|coefficient| |signal max| 2^(F_acc - F_product) summed).
    int acc = product_bits.empty() ? row.target.fractional_bits
                                   : *std::max_element(product_bits.begin(), product_bits.end());
    for (;; --acc) {
      double worst = 0.0;
      for (std::size_t k = 0; k < row.terms.size(); ++k) {
        const FixedPointFormat& sf = sources[static_cast<std::size_t>(row.terms[k].source)];
        worst += std::abs(static_cast<double>(row.terms[k].coefficient)) *
                 static_cast<double>(-sf.min_integer()) * std::ldexp(1.0, acc - product_bits[k]);
      }
      if (worst < std::ldexp(1.0, 62)) break;
      if (acc < -62)
        throw InvalidArgument("implicit formats: row " + std::to_string(i) +
                              ": the sum of products cannot fit 64 bits");
    }
    row.accumulator_bits = acc;
    for (std::size_t k = 0; k < row.terms.size(); ++k) row.terms[k].shift = product_bits[k] - acc;
    row.result_shift = acc - row.target.fractional_bits;
    rows_.push_back(std::move(row));
  }
  reset();
}

void ImplicitFixedPoint::reset() {
  x_ = VectorXi64::Zero(form_.states());
  saturations_.assign(rows_.size(), 0);
}

VectorXi64 ImplicitFixedPoint::step(const VectorXi64& e) {
  const Index l = form_.intermediates(), n = form_.states(), m = form_.outputs(),
              p = form_.inputs();
  if (e.size() != p) {
    throw InvalidArgument("ImplicitFixedPoint::step: " + std::to_string(e.size()) +
                          " inputs, expected " + std::to_string(p));
  }
  VectorXi64 s(l + n + p);  // (t, x, e)
  s << VectorXi64::Zero(l), x_, e;
  VectorXi64 x_next(n), u(m);
  for (std::size_t r = 0; r < rows_.size(); ++r) {
    const ImplicitRow& row = rows_[r];
    std::int64_t acc = 0;
    for (const ImplicitTerm& t : row.terms) {
      acc += shift_round(t.coefficient * s[t.source], t.shift, f_.rounding);
    }
    const std::int64_t rounded = shift_round(acc, row.result_shift, f_.rounding);
    const std::int64_t v = saturate(rounded, row.target);
    if (v != rounded) ++saturations_[r];
    const Index i = static_cast<Index>(r);
    if (i < l) {
      s[i] = v;
    } else if (i < l + n) {
      x_next[i - l] = v;
    } else {
      u[i - l - n] = v;
    }
  }
  x_ = x_next;
  return u;
}

VectorXd ImplicitFixedPoint::step_real(const VectorXd& e) {
  VectorXi64 q(e.size());
  for (Index j = 0; j < e.size(); ++j) {
    q[j] = quantize_value(e[j], f_.e.at(static_cast<std::size_t>(j)), f_.rounding);
  }
  const VectorXi64 u = step(q);
  VectorXd out(u.size());
  for (Index i = 0; i < u.size(); ++i) {
    out[i] =
        std::ldexp(static_cast<double>(u[i]), -f_.u[static_cast<std::size_t>(i)].fractional_bits);
  }
  return out;
}

std::string generate_implicit_form_c(const ImplicitFixedPoint& impl, const std::string& P) {
  bool ok = !P.empty() && (std::isalpha(static_cast<unsigned char>(P[0])) || P[0] == '_');
  for (char c : P) ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_');
  if (!ok) throw InvalidArgument("codegen prefix '" + P + "' is not a C identifier");
  const ImplicitForm& f = impl.form();
  const ImplicitFormats& fm = impl.formats();
  const Index l = f.intermediates(), n = f.states(), m = f.outputs(), p = f.inputs();
  const bool nearest = fm.rounding == Rounding::Nearest;
  std::ostringstream c;
  c << "/* Generated by keel (synthesis/implicit_fixed_point.hpp): the " << f.structure
    << " structure in fixed point,\n   bit-exact with ImplicitFixedPoint. " << p << " inputs, " << l
    << " intermediate variables, " << n << " states, " << m << " outputs.\n"
    << "   Signal formats (word length W, fractional bits F; value = integer * 2^-F):\n";
  const auto list = [&](const char* name, const std::vector<FixedPointFormat>& v) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      c << "     " << name << "[" << i << "]: W = " << v[i].word_length
        << ", F = " << v[i].fractional_bits << "\n";
    }
  };
  list("e", fm.e);
  list("t", fm.t);
  list("x", fm.x);
  list("u", fm.u);
  c << "   Rounding: " << (nearest ? "to nearest, ties up" : "truncation (floor)") << ". */\n"
    << "#include <stdint.h>\n\n"
    << "typedef struct { int32_t x[" << std::max<Index>(n, 1) << "]; } " << P << "_state;\n\n"
    << "/* v 2^-r, r >= 1, rounded (floor division: no implementation-defined shift). */\n"
    << "static int64_t " << P << "_shr(int64_t v, int r) {\n"
    << "  const int64_t d = (int64_t)1 << r;\n"
    << (nearest ? "  v += d / 2;\n" : "")
    << "  return (v >= 0 || v % d == 0) ? v / d : v / d - 1;\n}\n\n"
    << "static int32_t " << P << "_sat(int64_t v, int64_t lo, int64_t hi) {\n"
    << "  return (int32_t)(v < lo ? lo : (v > hi ? hi : v));\n}\n\n"
    << "void " << P << "_reset(" << P << "_state* s) {\n  int i;\n  for (i = 0; i < "
    << std::max<Index>(n, 1) << "; ++i) s->x[i] = 0;\n}\n\n"
    << "void " << P << "_step(" << P << "_state* s, const int32_t e[" << std::max<Index>(p, 1)
    << "], int32_t u[" << std::max<Index>(m, 1) << "]) {\n";
  if (l > 0) c << "  int32_t t[" << l << "];\n";
  c << "  int32_t xn[" << std::max<Index>(n, 1) << "];\n  int64_t acc;\n";
  const auto source = [&](int j) {
    std::ostringstream s;
    if (j < l) {
      s << "t[" << j << "]";
    } else if (j < l + n) {
      s << "s->x[" << (j - l) << "]";
    } else {
      s << "e[" << (j - l - n) << "]";
    }
    return s.str();
  };
  const auto shifted = [&](const std::string& v, int r) {
    std::ostringstream s;
    if (r > 0) {
      if (r >= 63) return std::string(nearest ? "0" : "(" + v + " < 0 ? -1 : 0)");
      s << P << "_shr(" << v << ", " << r << ")";
    } else if (r < 0) {
      s << "(" << v << ") * ((int64_t)1 << " << -r << ")";
    } else {
      s << v;
    }
    return s.str();
  };
  const std::vector<ImplicitRow>& rows = impl.rows();
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const Index i = static_cast<Index>(r);
    const ImplicitRow& row = rows[r];
    c << "  acc = 0;\n";
    for (const ImplicitTerm& t : row.terms) {
      const std::string product =
          "(int64_t)" + std::to_string(t.coefficient) + " * (int64_t)" + source(t.source);
      c << "  acc += " << shifted(product, t.shift) << ";\n";
    }
    const std::string target = i < l ? "t[" + std::to_string(i) + "]"
                                     : (i < l + n ? "xn[" + std::to_string(i - l) + "]"
                                                  : "u[" + std::to_string(i - l - n) + "]");
    c << "  " << target << " = " << P << "_sat(" << shifted("acc", row.result_shift) << ", "
      << row.target.min_integer() << "LL, " << row.target.max_integer() << "LL);\n";
  }
  if (n > 0) {
    c << "  {\n    int i;\n    for (i = 0; i < " << n << "; ++i) s->x[i] = xn[i];\n  }\n";
  }
  c << "}\n";
  return c.str();
}

}  // namespace keel
