#include "problems/case_file.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>

#include "problems/input_file.hpp"
#include "solvers/registry.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/sparse_loop.hpp"
#include "synthesis/transfer_function.hpp"

namespace keel {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;
using nlohmann::json;

// Control characters (a JSON string may hold "\n") are escaped so that what() stays one line.
std::string one_line(const std::string& s) {
  std::string out;
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (u < 0x20 || u == 0x7f) {
      out += '?';
    } else {
      out += c;
    }
  }
  return out;
}

std::string what_line(const std::string& source, const std::string& field,
                      const std::string& message) {
  return one_line(field.empty() ? source + ": " + message : source + ": " + field + ": " + message);
}

}  // namespace

CaseFileError::CaseFileError(std::string source, std::string field, std::string message)
    : InvalidArgument(what_line(source, field, message)),
      source_(std::move(source)),
      field_(std::move(field)),
      message_(std::move(message)) {}

std::string case_name_of(Discretization method) {
  return method == Discretization::ZeroOrderHold ? "zoh" : "tustin";
}
std::string case_name_of(Perturbation perturbation) {
  return perturbation == Perturbation::Additive ? "additive" : "multiplicative";
}
std::string case_name_of(SensitivityOf sensitivity_of) {
  return sensitivity_of == SensitivityOf::Eigenvalue ? "eigenvalue" : "stability_distance";
}
std::string case_name_of(ParameterWeighting weighting) {
  return weighting == ParameterWeighting::All ? "all" : "skip_trivial";
}
std::string case_name_of(EigenvalueWeighting weighting) {
  switch (weighting) {
    case EigenvalueWeighting::Unit:
      return "unit";
    case EigenvalueWeighting::StabilityMargin:
      return "stability_margin";
    case EigenvalueWeighting::User:
      return "user";
  }
  return "unit";
}

namespace {

// Why a discretization failed, without the kernel's class names: "A(0,0) is not finite (the
// model is too fast or too large for this sample time)".
std::string discretize_failure(const std::exception& e) {
  std::string what = e.what();
  if (what.rfind("StateSpace: ", 0) == 0) what = what.substr(12);
  if (what.find("not finite") != std::string::npos) {
    what += " in the sampled model (the model is too fast or too large for this sample time)";
  }
  return what;
}

// Shortest decimal that reads back as v.
std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// "1 row", "3 rows".
std::string count(Index n, const std::string& noun) {
  if (n == 1) return "1 " + noun;
  if (noun.back() == 'y') return std::to_string(n) + " " + noun.substr(0, noun.size() - 1) + "ies";
  return std::to_string(n) + " " + noun + "s";
}

std::string key_path(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}
std::string index_path(const std::string& path, Index i) {
  return path + "[" + std::to_string(i) + "]";
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

// "string \"inf\"", "an array", "2.5", ... for "got ..." messages.
std::string describe(const json& j) {
  switch (j.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return j.get<bool>() ? "true" : "false";
    case json::value_t::string: {
      std::string s = j.get<std::string>();
      if (s.size() > 40) s = s.substr(0, 37) + "...";
      return "string \"" + s + "\"";
    }
    case json::value_t::object:
      return "an object";
    case json::value_t::array:
      return "an array";
    default:
      return j.dump();
  }
}

// Line and column (1-based, in characters: UTF-8 continuation bytes do not count) of the
// character at byte offset `pos` (0-based) of text.
std::pair<std::size_t, std::size_t> line_column(const std::string& text, std::size_t pos) {
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i < pos && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else if ((static_cast<unsigned char>(text[i]) & 0xC0) != 0x80) {
      ++column;
    }
  }
  return {line, column};
}

std::string location(const std::string& text, std::size_t pos) {
  const auto [line, column] = line_column(text, pos);
  return "line " + std::to_string(line) + " column " + std::to_string(column);
}

// Deepest nesting of arrays and objects a case file may have (docs/case-format.md).
constexpr std::size_t kMaxNesting = 32;

// True when `token` (a JSON number as written) has a nonzero digit before its exponent: a
// value that reads as 0 then underflowed.
bool nonzero_mantissa(const std::string& token) {
  for (char c : token) {
    if (c == 'e' || c == 'E') break;
    if (c >= '1' && c <= '9') return true;
  }
  return false;
}

// A number token as written, its middle cut when it is long: "1000000000000000...0000 (321
// characters)".
std::string shortened(const std::string& token) {
  if (token.size() <= 32) return token;
  return token.substr(0, 16) + "..." + token.substr(token.size() - 4) + " (" +
         std::to_string(token.size()) + " characters)";
}

// The non-finite literal ("NaN", "Infinity", "-inf", ...) that starts at text[pos], or "".
std::string non_finite_literal(const std::string& text, std::size_t pos) {
  std::size_t end = pos;
  if (end < text.size() && (text[end] == '-' || text[end] == '+')) ++end;
  while (end < text.size() && std::isalpha(static_cast<unsigned char>(text[end]))) ++end;
  std::string word = text.substr(pos, end - pos), lower;
  for (char c : word) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const std::size_t sign = !lower.empty() && (lower[0] == '-' || lower[0] == '+') ? 1 : 0;
  const std::string bare = lower.substr(sign);
  return bare == "nan" || bare == "inf" || bare == "infinity" ? word : "";
}

// Builds the document of JSON text event by event (nlohmann's SAX interface), keeping the JSON
// path of the value being read, so that every error names it: a duplicate key, nesting deeper
// than kMaxNesting, a number that overflows or underflows double precision, a NaN or Infinity
// literal. Other syntax errors are located by line and column.
class DocumentBuilder {
 public:
  DocumentBuilder(const std::string& text, const std::string& source)
      : text_(text), source_(source) {}

  json& root() { return root_; }

  bool null() { return value(nullptr); }
  bool boolean(bool v) { return value(v); }
  bool number_integer(json::number_integer_t v) { return value(v); }
  bool number_unsigned(json::number_unsigned_t v) {
    // plant.states above the cap: refused before the plant's entries are read into memory.
    if (stack_.size() == 2 && !stack_[0].array && !stack_[1].array && stack_[0].key == "plant" &&
        stack_[1].key == "states" &&
        v > static_cast<json::number_unsigned_t>(max_sparse_states())) {
      throw CaseFileError(source_, "plant.states",
                          std::to_string(v) + " states, above the cap of " +
                              std::to_string(max_sparse_states()) +
                              " states of a sparse plant (the largest size whose cost was "
                              "measured: docs/large-plants.md); KEEL_MAX_SPARSE_STATES=N raises "
                              "the cap");
    }
    return value(v);
  }
  bool number_float(json::number_float_t v, const std::string& token) {
    if (v == 0.0 && nonzero_mantissa(token)) {
      throw CaseFileError(source_, value_path(),
                          shortened(token) +
                              " underflows to 0 in double precision (the smallest positive "
                              "double is about 4.9e-324; write 0 if 0 is meant)");
    }
    return value(v);
  }
  bool string(std::string& v) { return value(std::move(v)); }
  bool binary(json::binary_t&) { return false; }  // not produced by the JSON reader

  bool start_object(std::size_t) { return start(json::object()); }
  bool start_array(std::size_t) { return start(json::array()); }
  bool end_object() { return end(); }
  bool end_array() { return end(); }
  bool key(std::string& k) {
    Frame& f = stack_.back();
    if (!f.keys.insert(k).second) {
      throw CaseFileError(source_, key_path(f.path, k),
                          "duplicate key (an object may name each key once)");
    }
    f.key = k;
    slot_ = &(*refs_.back())[k];
    return true;
  }

  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception& ex) {
    const std::string path = value_path();
    if (ex.id == 406) {  // out_of_range: "number overflow parsing '1e400'"
      throw CaseFileError(source_, path.empty() ? "(top level)" : path,
                          shortened(last_token) +
                              " overflows double precision (the largest double is "
                              "about 1.8e308)");
    }
    // position counts the characters read, up to the last one of the offending token: the
    // location is that character, or the opening quote when the token is a whole string (a key
    // after a missing comma).
    std::string what = ex.what();
    std::size_t pos = position == 0 ? 0 : position - 1;
    // The word that holds the offending character ("N" of NaN, "a" of nan), with its sign.
    std::size_t token_start = std::min(pos, text_.size());
    while (token_start > 0 && std::isalpha(static_cast<unsigned char>(text_[token_start - 1]))) {
      --token_start;
    }
    if (token_start > 0 && (text_[token_start - 1] == '-' || text_[token_start - 1] == '+')) {
      --token_start;
    }
    if (const std::string literal = non_finite_literal(text_, token_start); !literal.empty()) {
      throw CaseFileError(source_, path.empty() ? location(text_, token_start) : path,
                          literal +
                              " is not a number in JSON (infinite and NaN values are not "
                              "allowed; " +
                              location(text_, token_start) + ")");
    }
    if (what.find("unexpected string literal") != std::string::npos && pos < text_.size() &&
        text_[pos] == '"') {
      // pos is the closing quote: back to the opening one (a quote not escaped by an odd number
      // of backslashes).
      for (std::size_t i = pos; i-- > 0;) {
        std::size_t slashes = 0;
        while (slashes < i && text_[i - 1 - slashes] == '\\') ++slashes;
        if (text_[i] == '"' && slashes % 2 == 0) {
          pos = i;
          break;
        }
      }
    }
    const std::size_t colon = what.find(": ", what.find("parse error"));
    if (colon != std::string::npos) what = what.substr(colon + 2);
    throw CaseFileError(
        source_, location(text_, pos),
        what.rfind("syntax error ", 0) == 0 ? "JSON " + what : "JSON syntax error: " + what);
  }

 private:
  struct Frame {
    bool array = false;
    std::string path;
    Index next = 0;
    std::set<std::string> keys;
    std::string key;
  };

  // The JSON path of the value that comes next ("" at the top level).
  std::string value_path() const {
    if (stack_.empty()) return "";
    const Frame& f = stack_.back();
    return f.array ? index_path(f.path, f.next) : key_path(f.path, f.key);
  }
  template <class V>
  json* place(V&& v) {
    if (refs_.empty()) {
      root_ = json(std::forward<V>(v));
      return &root_;
    }
    json* parent = refs_.back();
    if (parent->is_array()) {
      parent->emplace_back(std::forward<V>(v));
      return &parent->back();
    }
    *slot_ = json(std::forward<V>(v));
    return slot_;
  }
  void advance() {
    if (!stack_.empty() && stack_.back().array) ++stack_.back().next;
  }
  template <class V>
  bool value(V&& v) {
    place(std::forward<V>(v));
    advance();
    return true;
  }
  bool start(json container) {
    // Each level keeps its JSON path, so that errors can name it: depth d costs O(d^2) memory.
    // A case file needs 5 levels; deeper text is refused before it grows.
    if (stack_.size() >= kMaxNesting) {
      throw CaseFileError(
          source_, value_path(),
          "nested deeper than " + std::to_string(kMaxNesting) + " levels of arrays and objects");
    }
    Frame f;
    f.array = container.is_array();
    f.path = value_path();
    refs_.push_back(place(std::move(container)));
    stack_.push_back(std::move(f));
    return true;
  }
  bool end() {
    refs_.pop_back();
    stack_.pop_back();
    advance();
    return true;
  }

  const std::string& text_;
  const std::string& source_;
  json root_;
  std::vector<json*> refs_;
  std::vector<Frame> stack_;
  json* slot_ = nullptr;
};

}  // namespace

long max_sparse_states() {
  const char* v = std::getenv("KEEL_MAX_SPARSE_STATES");
  if (v == nullptr) return kDefaultMaxSparseStates;
  const std::string text(v);
  long cap = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), cap);
  if (ec != std::errc() || end != text.data() + text.size() || cap < 1) {
    throw InvalidArgument("KEEL_MAX_SPARSE_STATES: '" + text +
                          "', expected a whole number of states >= 1");
  }
  return cap;
}

json parse_json_document(const std::string& text, const std::string& source) {
  DocumentBuilder builder(text, source);
  json::sax_parse(text, &builder);
  return std::move(builder.root());
}

namespace {

struct Model {
  // For a sparse plant: a gain with the plant's D and sample time (inputs, outputs, D, h), the
  // model itself in `sparse`.
  StateSpace ss;
  std::string type;  // "state_space", "sparse_state_space", "transfer_function", "gain"
  std::string path;  // "plant" or "controller"
  std::optional<SparseStateSpace> sparse;
};

class Parser {
 public:
  Parser(std::string source, const CaseFileOptions& options)
      : source_(std::move(source)), options_(options) {}

  CaseFile parse(const json& root) const;

 private:
  [[noreturn]] void fail(const std::string& path, const std::string& message) const {
    throw CaseFileError(source_, path, message);
  }

  void check_keys(const json& object, const std::string& path,
                  const std::vector<std::string>& allowed) const {
    for (const auto& item : object.items()) {
      if (std::find(allowed.begin(), allowed.end(), item.key()) == allowed.end()) {
        fail(key_path(path, item.key()), "unknown key (expected one of: " + join(allowed) + ")");
      }
    }
  }
  void require_object(const json& j, const std::string& path) const {
    if (!j.is_object()) fail(path, "expected an object, got " + describe(j));
  }
  const json& required(const json& object, const std::string& path, const std::string& key,
                       const std::string& hint = "") const {
    if (!object.contains(key)) {
      fail(key_path(path, key), "missing required key" + (hint.empty() ? "" : " (" + hint + ")"));
    }
    return object.at(key);
  }

  double number(const json& j, const std::string& path) const {
    if (!j.is_number()) {
      std::string hint;
      if (j.is_string()) {
        const std::string s = j.get<std::string>();
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (!s.empty() && end == s.c_str() + s.size()) {
          hint = std::isfinite(v) ? " (numbers are written without quotes)"
                                  : " (infinite and NaN values are not allowed)";
        }
      }
      fail(path, "expected a number, got " + describe(j) + hint);
    }
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(path, "not finite");
    return v;
  }
  // An entry of a model (matrix, polynomial coefficient): 0 or a magnitude in [1e-100, 1e100],
  // so that the products of entries that form the closed loop stay finite and normal in double.
  double coefficient(const json& j, const std::string& path) const {
    const double v = number(j, path);
    if (v != 0.0 && !(std::abs(v) >= 1e-100 && std::abs(v) <= 1e100)) {
      fail(path, num(v) +
                     " is out of range (expected 0 or a magnitude from 1e-100 to 1e100, so "
                     "that the loop's products stay finite)");
    }
    return v;
  }
  std::int64_t integer(const json& j, const std::string& path) const {
    if (j.is_number_unsigned()) {
      const auto u = j.get<std::uint64_t>();
      if (u > static_cast<std::uint64_t>(INT64_MAX)) fail(path, "integer out of range");
      return static_cast<std::int64_t>(u);
    }
    if (j.is_number_integer()) return j.get<std::int64_t>();
    fail(path, "expected an integer, got " + describe(j));
  }
  std::int64_t integer_at_least(const json& j, const std::string& path, std::int64_t lo,
                                const std::string& what) const {
    const std::int64_t v = integer(j, path);
    if (v < lo) fail(path, std::to_string(v) + " is out of range (expected " + what + ")");
    return v;
  }
  bool boolean(const json& j, const std::string& path) const {
    if (!j.is_boolean()) fail(path, "expected true or false, got " + describe(j));
    return j.get<bool>();
  }
  std::string string(const json& j, const std::string& path) const {
    if (!j.is_string()) fail(path, "expected a string, got " + describe(j));
    return j.get<std::string>();
  }
  // One of `names` (the values of a string enum).
  std::size_t choice(const json& j, const std::string& path, const std::vector<std::string>& names,
                     const std::string& what) const {
    const std::string s = string(j, path);
    const auto it = std::find(names.begin(), names.end(), s);
    if (it == names.end()) {
      fail(path, "unknown " + what + " \"" + s + "\" (expected one of: " + join(names) + ")");
    }
    return static_cast<std::size_t>(it - names.begin());
  }
  double sample_time(const json& j, const std::string& path) const {
    const double h = number(j, path);
    if (h < 0.0)
      fail(path, "negative sample time " + num(h) + " s (expected >= 0; 0 = continuous)");
    // Below 1 ns a discretized plant is the identity to within rounding for any physical model.
    if (h != 0.0 && !(h >= 1e-9 && h <= 1e6)) {
      fail(path, "sample time " + num(h) +
                     " s is out of range (expected 0 = continuous, or 1e-9 "
                     "to 1e6 s)");
    }
    return h;
  }

  // A non-empty array of finite numbers.
  VectorXd vector(const json& j, const std::string& path) const {
    if (!j.is_array()) fail(path, "expected an array of numbers, got " + describe(j));
    if (j.empty()) fail(path, "empty (expected at least one coefficient)");
    VectorXd v(static_cast<Index>(j.size()));
    for (Index i = 0; i < v.size(); ++i)
      v[i] = coefficient(j[static_cast<std::size_t>(i)], index_path(path, i));
    return v;
  }

  // An array of rows. rows/cols < 0: free; otherwise the required size, `why` explains it.
  MatrixXd matrix(const json& j, const std::string& path, Index rows, const std::string& rows_why,
                  Index cols, const std::string& cols_why) const {
    if (!j.is_array()) {
      fail(path, "expected a matrix (an array of rows), got " + describe(j));
    }
    if (j.empty()) fail(path, "empty matrix (expected an array of rows)");
    const Index r = static_cast<Index>(j.size());
    if (rows >= 0 && r != rows) {
      fail(path, count(r, "row") + ", expected " + std::to_string(rows) + " (" + rows_why + ")");
    }
    for (Index i = 0; i < r; ++i) {
      const json& row = j[static_cast<std::size_t>(i)];
      if (!row.is_array()) {
        fail(index_path(path, i),
             "expected a row (an array of numbers), got " + describe(row) +
                 "; write a matrix as an array of rows, e.g. [[1, 2], [3, 4]]");
      }
      if (row.empty()) fail(index_path(path, i), "empty row");
    }
    const Index c = cols >= 0 ? cols : static_cast<Index>(j[0].size());
    for (Index i = 0; i < r; ++i) {
      const Index len = static_cast<Index>(j[static_cast<std::size_t>(i)].size());
      if (len != c) {
        fail(index_path(path, i), "row has " + count(len, "entry") + ", expected " +
                                      std::to_string(c) + " (" +
                                      (cols >= 0 ? cols_why : "as row 0") + ")");
      }
    }
    MatrixXd M(r, c);
    for (Index i = 0; i < r; ++i) {
      for (Index k = 0; k < c; ++k) {
        M(i, k) = coefficient(j[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)],
                              index_path(index_path(path, i), k));
      }
    }
    return M;
  }

  // A sparse matrix as an array of [row, column, value] entries (0-based, each position once).
  SparseMatrixD triplets(const json& j, const std::string& path, Index rows, Index cols,
                         const std::string& rows_what, const std::string& cols_what) const {
    if (!j.is_array()) {
      fail(path, "expected an array of [row, column, value] entries, got " + describe(j));
    }
    std::vector<Eigen::Triplet<double, int>> t;
    t.reserve(j.size());
    std::vector<std::pair<std::pair<Index, Index>, Index>> where;  // position -> entry index
    where.reserve(j.size());
    for (std::size_t k = 0; k < j.size(); ++k) {
      const std::string pk = index_path(path, static_cast<Index>(k));
      const json& e = j[k];
      if (!e.is_array() || e.size() != 3) {
        fail(pk, "expected an entry [row, column, value], got " +
                     (e.is_array() ? std::to_string(e.size()) + " items" : describe(e)));
      }
      const std::int64_t r = integer(e[0], index_path(pk, 0));
      const std::int64_t c = integer(e[1], index_path(pk, 1));
      if (r < 0 || r >= rows) {
        fail(index_path(pk, 0), "row " + std::to_string(r) + " out of range (" +
                                    count(rows, rows_what.substr(0, rows_what.size() - 1)) +
                                    ", rows 0.." + std::to_string(rows - 1) + ")");
      }
      if (c < 0 || c >= cols) {
        fail(index_path(pk, 1), "column " + std::to_string(c) + " out of range (" +
                                    count(cols, cols_what.substr(0, cols_what.size() - 1)) +
                                    ", columns 0.." + std::to_string(cols - 1) + ")");
      }
      const double v = coefficient(e[2], index_path(pk, 2));
      t.emplace_back(static_cast<int>(r), static_cast<int>(c), v);
      where.push_back({{r, c}, static_cast<Index>(k)});
    }
    std::sort(where.begin(), where.end());
    for (std::size_t k = 1; k < where.size(); ++k) {
      if (where[k].first == where[k - 1].first) {
        const Index a = std::min(where[k].second, where[k - 1].second);
        const Index b = std::max(where[k].second, where[k - 1].second);
        fail(index_path(path, b), "duplicate entry (" + std::to_string(where[k].first.first) +
                                      ", " + std::to_string(where[k].first.second) + "), also at " +
                                      index_path(path, a));
      }
    }
    SparseMatrixD M(static_cast<int>(rows), static_cast<int>(cols));
    M.setFromTriplets(t.begin(), t.end());
    return M;
  }

  Model model(const json& j, const std::string& path, bool controller) const;
  std::vector<Index> selection(const json& j, const std::string& path, Index n_items,
                               const std::string& what) const;
  std::vector<std::string> solvers(const json& j, const std::string& path) const;
  // fail(path, prefix + "unknown solver ...") unless `name` is in options_.known_solvers (which
  // must not be empty), saying so when it is a backend this build leaves out.
  void require_known_solver(const std::string& name, const std::string& path,
                            const std::string& prefix) const {
    const auto& known = options_.known_solvers;
    if (std::find(known.begin(), known.end(), name) != known.end()) return;
    const std::string not_built = solver_not_built_reason(name);
    fail(path, prefix +
                   (not_built.empty() ? "unknown solver \"" + name + "\""
                                      : "solver \"" + name + "\": " + not_built) +
                   " (known: " + join(known) + ")");
  }
  VectorXd weights(const json& j, const std::string& path, Index size,
                   const std::string& what) const;
  FragilityOptions fragility(const json& j) const;
  PublishedFigures published_figures(const json& j) const;
  StabilityRadiusOptions stability_radius(const json& j) const;

  std::string source_;
  const CaseFileOptions& options_;
};

Model Parser::model(const json& j, const std::string& path, bool controller) const {
  require_object(j, path);
  std::vector<std::string> types = {"state_space", "transfer_function"};
  if (controller) types.push_back("gain");
  if (!controller) types.push_back("sparse_state_space");
  const std::string type_path = key_path(path, "type");
  if (!j.contains("type")) fail(type_path, "missing required key (one of: " + join(types) + ")");
  const std::string type = types[choice(j.at("type"), type_path, types, "model type")];
  const double h = j.contains("sample_time")
                       ? sample_time(j.at("sample_time"), key_path(path, "sample_time"))
                       : 0.0;
  if (type == "transfer_function") {
    check_keys(j, path, {"type", "num", "den", "sample_time"});
    const VectorXd num = vector(required(j, path, "num"), key_path(path, "num"));
    const VectorXd den = vector(required(j, path, "den"), key_path(path, "den"));
    if (den[0] == 0.0) fail(key_path(path, "den"), "leading coefficient is 0");
    Index lead = 0;  // leading zeros of num are allowed (num padded to the length of den)
    while (lead + 1 < num.size() && num[lead] == 0.0) ++lead;
    const Index num_degree = num.size() - 1 - lead, den_degree = den.size() - 1;
    if (num_degree > den_degree) {
      fail(key_path(path, "num"), "improper transfer function: numerator degree " +
                                      std::to_string(num_degree) + " > denominator degree " +
                                      std::to_string(den_degree));
    }
    const TransferFunction tf(std::vector<double>(num.data() + lead, num.data() + num.size()),
                              std::vector<double>(den.data(), den.data() + den.size()), h);
    return {controllable_companion(tf), type, path, std::nullopt};
  }
  if (type == "sparse_state_space") {
    check_keys(j, path, {"type", "states", "inputs", "outputs", "A", "B", "C", "D", "sample_time"});
    // Limits keep every allocation bounded before any entry is read: the index arrays grow with
    // the states, the dense D with inputs x outputs.
    auto size = [&](const char* key, const char* what, std::int64_t most) {
      const std::string p = key_path(path, key);
      const std::int64_t v = integer_at_least(required(j, path, key, what), p, 1, what);
      if (v > most) {
        fail(p, std::to_string(v) + " is out of range (expected at most " + std::to_string(most) +
                    ")");
      }
      return static_cast<Index>(v);
    };
    const Index n = size("states", ">= 1 states", 10000000);
    const Index m = size("inputs", ">= 1 inputs", 1000);
    const Index p = size("outputs", ">= 1 outputs", 1000);
    const SparseMatrixD A =
        triplets(required(j, path, "A"), key_path(path, "A"), n, n, "states", "states");
    const SparseMatrixD B =
        triplets(required(j, path, "B"), key_path(path, "B"), n, m, "states", "inputs");
    const SparseMatrixD C =
        triplets(required(j, path, "C"), key_path(path, "C"), p, n, "outputs", "states");
    MatrixXd D = MatrixXd::Zero(p, m);
    if (j.contains("D")) {
      D = matrix(j.at("D"), key_path(path, "D"), p, "one per output", m, "one per input");
    }
    Model out{StateSpace::gain(D, h), type, path, std::nullopt};
    out.sparse.emplace(A, B, C, D, h);
    return out;
  }
  if (type == "gain") {
    check_keys(j, path, {"type", "D", "sample_time"});
    const MatrixXd D = matrix(required(j, path, "D"), key_path(path, "D"), -1, "", -1, "");
    return {StateSpace::gain(D, h), type, path, std::nullopt};
  }
  check_keys(j, path, {"type", "A", "B", "C", "D", "sample_time"});
  const std::string A_path = key_path(path, "A");
  const json& jA = required(j, path, "A");
  const Index n = jA.is_array() ? static_cast<Index>(jA.size()) : -1;
  const MatrixXd A = matrix(jA, A_path, -1, "", n, "A is square: " + count(n, "row"));
  const MatrixXd B = matrix(required(j, path, "B"), key_path(path, "B"), n,
                            "one per state: the order of A", -1, "");
  const MatrixXd C = matrix(required(j, path, "C"), key_path(path, "C"), -1, "", n,
                            "one per state: the order of A");
  MatrixXd D = MatrixXd::Zero(C.rows(), B.cols());
  if (j.contains("D")) {
    D = matrix(j.at("D"), key_path(path, "D"), C.rows(), "one per output: the rows of C", B.cols(),
               "one per input: the columns of B");
  }
  return {StateSpace(A, B, C, D, h), type, path, std::nullopt};
}

std::vector<Index> Parser::selection(const json& j, const std::string& path, Index n_items,
                                     const std::string& what) const {
  if (!j.is_array()) fail(path, "expected an array of indices, got " + describe(j));
  if (j.empty()) fail(path, "empty (omit it to use all plant " + what + "s)");
  std::vector<Index> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string p = index_path(path, static_cast<Index>(i));
    const std::int64_t v = integer(j[i], p);
    if (v < 0 || v >= n_items) {
      fail(p, "index " + std::to_string(v) + " out of range (the plant has " +
                  count(n_items, what) + ", indices 0.." + std::to_string(n_items - 1) + ")");
    }
    const auto it = std::find(out.begin(), out.end(), static_cast<Index>(v));
    if (it != out.end()) {
      fail(p, "duplicate index " + std::to_string(v) + " (also at " +
                  index_path(path, it - out.begin()) + ")");
    }
    out.push_back(static_cast<Index>(v));
  }
  return out;
}

std::vector<std::string> Parser::solvers(const json& j, const std::string& path) const {
  if (j.is_string() && j.get<std::string>() == "all") {
    return options_.known_solvers.empty() ? std::vector<std::string>{"all"}
                                          : options_.known_solvers;
  }
  if (!j.is_array()) {
    fail(path, "expected an array of solver names or \"all\", got " + describe(j));
  }
  if (j.empty()) fail(path, "empty (omit it for the default, or give \"all\")");
  std::vector<std::string> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string p = index_path(path, static_cast<Index>(i));
    const std::string name = string(j[i], p);
    if (!options_.known_solvers.empty()) {
      require_known_solver(name, p, "");
    } else {
      const std::size_t colon = name.find(':');
      if (name.empty() || colon == 0 || (colon != std::string::npos && colon + 1 == name.size())) {
        fail(p,
             "malformed solver name \"" + name + "\" (expected \"ipopt\" or \"family:algorithm\")");
      }
    }
    if (std::find(out.begin(), out.end(), name) != out.end()) {
      fail(p, "duplicate solver \"" + name + "\"");
    }
    out.push_back(name);
  }
  return out;
}

// A diagonal weight: an array of `size` positive numbers, or a size x size diagonal matrix.
VectorXd Parser::weights(const json& j, const std::string& path, Index size,
                         const std::string& what) const {
  if (j.is_array() && !j.empty() && j[0].is_array()) {
    const MatrixXd M = matrix(j, path, size, what, size, "a square weight matrix");
    for (Index i = 0; i < size; ++i) {
      for (Index k = 0; k < size; ++k) {
        if (i != k && M(i, k) != 0.0) {
          fail(index_path(index_path(path, i), k),
               "off-diagonal entry " + num(M(i, k)) + "; LQR tuning takes diagonal weights");
        }
      }
      if (!(M(i, i) > 0.0)) {
        fail(index_path(index_path(path, i), i), "weight " + num(M(i, i)) + " is not positive");
      }
    }
    return M.diagonal();
  }
  if (!j.is_array()) {
    fail(path,
         "expected the diagonal (an array of numbers) or a diagonal matrix, got " + describe(j));
  }
  const VectorXd v = vector(j, path);
  if (v.size() != size) {
    fail(path, count(v.size(), "entry") + ", expected " + std::to_string(size) + " (" + what + ")");
  }
  for (Index i = 0; i < size; ++i) {
    if (!(v[i] > 0.0)) fail(index_path(path, i), "weight " + num(v[i]) + " is not positive");
  }
  return v;
}

FragilityOptions Parser::fragility(const json& j) const {
  const std::string path = "fragility";
  FragilityOptions o;
  require_object(j, path);
  check_keys(j, path,
             {"perturbation", "sensitivity_of", "parameter_weighting", "eigenvalue_weighting",
              "user_weights", "max_eigenvector_condition"});
  if (j.contains("perturbation")) {
    o.perturbation = choice(j.at("perturbation"), key_path(path, "perturbation"),
                            {"additive", "multiplicative"}, "perturbation") == 0
                         ? Perturbation::Additive
                         : Perturbation::Multiplicative;
  }
  if (j.contains("sensitivity_of")) {
    o.sensitivity_of = choice(j.at("sensitivity_of"), key_path(path, "sensitivity_of"),
                              {"eigenvalue", "stability_distance"}, "sensitivity") == 0
                           ? SensitivityOf::Eigenvalue
                           : SensitivityOf::StabilityDistance;
  }
  if (j.contains("parameter_weighting")) {
    o.parameter_weighting =
        choice(j.at("parameter_weighting"), key_path(path, "parameter_weighting"),
               {"all", "skip_trivial"}, "parameter weighting") == 0
            ? ParameterWeighting::All
            : ParameterWeighting::SkipTrivial;
  }
  if (j.contains("eigenvalue_weighting")) {
    const std::size_t k =
        choice(j.at("eigenvalue_weighting"), key_path(path, "eigenvalue_weighting"),
               {"unit", "stability_margin", "user"}, "eigenvalue weighting");
    o.eigenvalue_weighting = k == 0   ? EigenvalueWeighting::Unit
                             : k == 1 ? EigenvalueWeighting::StabilityMargin
                                      : EigenvalueWeighting::User;
  }
  const bool user = o.eigenvalue_weighting == EigenvalueWeighting::User;
  if (j.contains("user_weights")) {
    const std::string p = key_path(path, "user_weights");
    if (!user) fail(p, "given, but eigenvalue_weighting is not \"user\"");
    o.user_weights = vector(j.at("user_weights"), p);
    for (Index i = 0; i < o.user_weights.size(); ++i) {
      if (o.user_weights[i] < 0.0) {
        fail(index_path(p, i), "negative weight " + num(o.user_weights[i]));
      }
    }
  } else if (user) {
    fail(key_path(path, "user_weights"),
         "missing required key (eigenvalue_weighting is \"user\": one weight per closed-loop "
         "eigenvalue)");
  }
  if (j.contains("max_eigenvector_condition")) {
    const std::string p = key_path(path, "max_eigenvector_condition");
    o.max_eigenvector_condition = number(j.at("max_eigenvector_condition"), p);
    if (!(o.max_eigenvector_condition >= 1.0)) {
      fail(p, num(o.max_eigenvector_condition) + " is out of range (a condition number, >= 1)");
    }
  }
  return o;
}

PublishedFigures Parser::published_figures(const json& j) const {
  require_object(j, "published");
  check_keys(j, "published", {"source", "figures"});
  PublishedFigures out;
  out.source = string(required(j, "published", "source"), "published.source");
  if (out.source.empty()) fail("published.source", "empty (say who reports the figures)");
  const json& figures = required(j, "published", "figures");
  if (!figures.is_array() || figures.empty()) {
    fail("published.figures", "expected a non-empty array of figures, got " + describe(figures));
  }
  for (std::size_t i = 0; i < figures.size(); ++i) {
    const std::string path = index_path("published.figures", static_cast<Index>(i));
    const json& f = figures[i];
    require_object(f, path);
    check_keys(f, path, {"name", "psi_total", "real_radius"});
    PublishedFigure fig;
    fig.name = string(required(f, path, "name"), key_path(path, "name"));
    if (fig.name.empty()) fail(key_path(path, "name"), "empty");
    if (!f.contains("psi_total") && !f.contains("real_radius")) {
      fail(path, "no figure (give psi_total, real_radius or both)");
    }
    for (const char* key : {"psi_total", "real_radius"}) {
      if (!f.contains(key)) continue;
      const double v = number(f.at(key), key_path(path, key));
      if (!(v > 0.0)) fail(key_path(path, key), num(v) + " is out of range (expected > 0)");
      (std::string(key) == "psi_total" ? fig.psi_total : fig.real_radius) = v;
    }
    out.figures.push_back(std::move(fig));
  }
  return out;
}

StabilityRadiusOptions Parser::stability_radius(const json& j) const {
  const std::string path = "stability_radius";
  StabilityRadiusOptions o;
  require_object(j, path);
  check_keys(j, path,
             {"grid_points", "use_bounds", "refine_fraction", "refine_bits", "certify",
              "certificate_tolerance", "certificate_max_pencil"});
  if (j.contains("grid_points")) {
    o.grid_points = static_cast<int>(
        integer_at_least(j.at("grid_points"), key_path(path, "grid_points"), 10, ">= 10"));
    if (o.grid_points > 1000000) {
      fail(key_path(path, "grid_points"), "out of range (expected at most 1000000)");
    }
  }
  if (j.contains("use_bounds"))
    o.use_bounds = boolean(j.at("use_bounds"), key_path(path, "use_bounds"));
  if (j.contains("refine_fraction")) {
    const std::string p = key_path(path, "refine_fraction");
    o.refine_fraction = number(j.at("refine_fraction"), p);
    if (!(o.refine_fraction >= 0.0 && o.refine_fraction <= 1.0)) {
      fail(p, num(o.refine_fraction) + " is out of range (expected in [0, 1])");
    }
  }
  if (j.contains("refine_bits")) {
    const std::string p = key_path(path, "refine_bits");
    const std::int64_t b = integer(j.at("refine_bits"), p);
    if (b < 8 || b > 52) fail(p, std::to_string(b) + " is out of range (expected in [8, 52])");
    o.refine_bits = static_cast<int>(b);
  }
  if (j.contains("certify")) o.certify = boolean(j.at("certify"), key_path(path, "certify"));
  if (j.contains("certificate_tolerance")) {
    const std::string p = key_path(path, "certificate_tolerance");
    o.certificate_tolerance = number(j.at("certificate_tolerance"), p);
    if (!(o.certificate_tolerance >= 1e-15 && o.certificate_tolerance <= 0.1)) {
      fail(p, num(o.certificate_tolerance) + " is out of range (expected in [1e-15, 0.1])");
    }
  }
  if (j.contains("certificate_max_pencil")) {
    const std::string p = key_path(path, "certificate_max_pencil");
    const std::int64_t d = integer(j.at("certificate_max_pencil"), p);
    if (d < 0 || d > 20000) {
      fail(p, std::to_string(d) + " is out of range (expected in [0, 20000])");
    }
    o.certificate_max_pencil = static_cast<Eigen::Index>(d);
  }
  return o;
}

// The plant with the measured rows of C and D and the actuated columns of B and D.
SparseStateSpace select(const SparseStateSpace& P, const std::vector<Index>& rows,
                        const std::vector<Index>& cols) {
  SparseMatrixD Sr(static_cast<int>(rows.size()), static_cast<int>(P.outputs()));
  SparseMatrixD Sc(static_cast<int>(P.inputs()), static_cast<int>(cols.size()));
  std::vector<Eigen::Triplet<double, int>> tr, tc;
  for (std::size_t i = 0; i < rows.size(); ++i)
    tr.emplace_back(static_cast<int>(i), static_cast<int>(rows[i]), 1.0);
  for (std::size_t k = 0; k < cols.size(); ++k)
    tc.emplace_back(static_cast<int>(cols[k]), static_cast<int>(k), 1.0);
  Sr.setFromTriplets(tr.begin(), tr.end());
  Sc.setFromTriplets(tc.begin(), tc.end());
  const Eigen::ArrayX<Index> r =
      Eigen::Map<const Eigen::ArrayX<Index>>(rows.data(), static_cast<Index>(rows.size()));
  const Eigen::ArrayX<Index> c =
      Eigen::Map<const Eigen::ArrayX<Index>>(cols.data(), static_cast<Index>(cols.size()));
  return SparseStateSpace(P.A(), SparseMatrixD(P.B() * Sc), SparseMatrixD(Sr * P.C()), P.D()(r, c),
                          P.sample_time());
}

bool same_sample_time(double a, double b) {
  return std::abs(a - b) <= 1e-12 * std::max(std::abs(a), std::abs(b));
}

StateSpace negated_output(const StateSpace& s) {
  return StateSpace(s.A(), s.B(), -s.C(), -s.D(), s.sample_time());
}

std::string eigenvalue_text(std::complex<double> z) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g%+.6gj", z.real(), z.imag());
  return buf;
}

CaseFile Parser::parse(const json& root) const {
  if (!root.is_object()) fail("(top level)", "expected a JSON object, got " + describe(root));
  check_keys(root, "",
             {"name", "description", "plant", "controller", "interconnection", "sample_time",
              "discretization", "fragility", "stability_radius", "lqr", "published", "run"});

  // name, description
  const std::string name = string(required(root, "", "name"), "name");
  if (name.empty()) fail("name", "empty (the name is used in output folder names)");
  for (char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) {
      fail("name", "\"" + name + "\" contains '" + std::string(1, c) +
                       "' (allowed: letters, digits, '.', '_', '-'; it names output folders)");
    }
  }
  if (name == "." || name == "..") fail("name", "\"" + name + "\" is not a usable folder name");
  // Output folders are named "<command>-NAME[-objective]" beside hidden temporaries with a time
  // stamp; 100 characters keep them all under the 255 bytes of a file name.
  if (name.size() > 100) {
    fail("name", std::to_string(name.size()) +
                     " characters, expected at most 100 (it names output folders)");
  }
  const std::string description =
      root.contains("description") ? string(root.at("description"), "description") : "";

  std::optional<PublishedFigures> published;
  if (root.contains("published")) published = published_figures(root.at("published"));

  // models
  const Model plant = model(required(root, "", "plant"), "plant", false);
  std::optional<Model> controller;
  if (root.contains("controller")) controller = model(root.at("controller"), "controller", true);

  // interconnection
  int sign = 1;
  std::vector<Index> measured(static_cast<std::size_t>(plant.ss.outputs()));
  std::vector<Index> actuated(static_cast<std::size_t>(plant.ss.inputs()));
  for (std::size_t i = 0; i < measured.size(); ++i) measured[i] = static_cast<Index>(i);
  for (std::size_t i = 0; i < actuated.size(); ++i) actuated[i] = static_cast<Index>(i);
  if (root.contains("interconnection")) {
    const json& ic = root.at("interconnection");
    require_object(ic, "interconnection");
    check_keys(ic, "interconnection", {"feedback_sign", "measured_outputs", "actuated_inputs"});
    if (ic.contains("feedback_sign")) {
      const std::int64_t s = integer(ic.at("feedback_sign"), "interconnection.feedback_sign");
      if (s != 1 && s != -1) {
        fail("interconnection.feedback_sign",
             std::to_string(s) + ", expected -1 (u = -controller(y)) or +1 (u = +controller(y))");
      }
      sign = static_cast<int>(s);
    } else if (controller) {
      fail("interconnection.feedback_sign",
           "missing required key (-1: u = -controller(y), +1: u = +controller(y))");
    }
    if (ic.contains("measured_outputs")) {
      measured = selection(ic.at("measured_outputs"), "interconnection.measured_outputs",
                           plant.ss.outputs(), "output");
    }
    if (ic.contains("actuated_inputs")) {
      actuated = selection(ic.at("actuated_inputs"), "interconnection.actuated_inputs",
                           plant.ss.inputs(), "input");
    }
  } else if (controller) {
    fail("interconnection", "missing required key (it states the feedback_sign)");
  }
  const Eigen::ArrayX<Index> rows =
      Eigen::Map<const Eigen::ArrayX<Index>>(measured.data(), static_cast<Index>(measured.size()));
  const Eigen::ArrayX<Index> cols =
      Eigen::Map<const Eigen::ArrayX<Index>>(actuated.data(), static_cast<Index>(actuated.size()));
  const StateSpace& P = plant.ss;
  StateSpace eff_plant(P.A(), P.B()(Eigen::all, cols), P.C()(rows, Eigen::all), P.D()(rows, cols),
                       P.sample_time());
  std::optional<SparseStateSpace> eff_sparse;
  if (plant.sparse) eff_sparse = select(*plant.sparse, measured, actuated);
  std::optional<StateSpace> eff_controller;
  if (controller) {
    const StateSpace& K = controller->ss;
    for (Index i = 0; i < eff_plant.D().rows(); ++i) {
      for (Index k = 0; k < eff_plant.D().cols(); ++k) {
        if (eff_plant.D()(i, k) == 0.0) continue;
        if (plant.type == "transfer_function") {
          fail("plant.num",
               "the closed loop needs a strictly proper plant, but the numerator degree equals the "
               "denominator degree (D = " +
                   num(eff_plant.D()(i, k)) + ")");
        }
        fail(index_path(index_path("plant.D", rows[i]), cols[k]),
             num(eff_plant.D()(i, k)) +
                 ", but the closed loop needs a strictly proper plant (D = 0 on the connected "
                 "outputs and inputs)");
      }
    }
    if (K.inputs() != eff_plant.outputs()) {
      fail("controller", count(K.inputs(), "input") + ", expected " +
                             std::to_string(eff_plant.outputs()) +
                             " (one per measured plant output, interconnection.measured_outputs)");
    }
    if (K.outputs() != eff_plant.inputs()) {
      fail("controller", count(K.outputs(), "output") + ", expected " +
                             std::to_string(eff_plant.inputs()) +
                             " (one per actuated plant input, interconnection.actuated_inputs)");
    }
    eff_controller = sign < 0 ? negated_output(K) : K;
  }

  // sample time and discretization
  double h =
      root.contains("sample_time") ? sample_time(root.at("sample_time"), "sample_time") : 0.0;
  Discretization plant_method = Discretization::ZeroOrderHold;
  Discretization controller_method = Discretization::Tustin;
  if (root.contains("discretization")) {
    const json& d = root.at("discretization");
    require_object(d, "discretization");
    check_keys(d, "discretization", {"plant", "controller"});
    const std::vector<std::string> methods = {"zoh", "tustin"};
    if (d.contains("plant")) {
      plant_method = choice(d.at("plant"), "discretization.plant", methods, "method") == 0
                         ? Discretization::ZeroOrderHold
                         : Discretization::Tustin;
    }
    if (d.contains("controller")) {
      controller_method =
          choice(d.at("controller"), "discretization.controller", methods, "method") == 0
              ? Discretization::ZeroOrderHold
              : Discretization::Tustin;
    }
  }
  std::optional<StateSpace> continuous_plant, continuous_controller;
  const double hp = P.sample_time();
  if (eff_sparse && h > 0.0 && !eff_sparse->is_discrete()) {
    fail("plant.sample_time",
         "a sparse_state_space plant is not discretized (sample_time is " + num(h) +
             " s); give the plant discrete with that sample time, or leave sample_time out for a "
             "continuous loop");
  }
  if (h > 0.0) {
    auto sampled = [&](const StateSpace& s, const std::string& path, Discretization method,
                       std::optional<StateSpace>& continuous) -> StateSpace {
      if (s.is_discrete()) {
        if (!same_sample_time(s.sample_time(), h)) {
          fail(key_path(path, "sample_time"),
               num(s.sample_time()) + " s differs from sample_time " + num(h) +
                   " s (a discrete model must have the case's sample time; give it continuous to "
                   "have it discretized)");
        }
        return StateSpace(s.A(), s.B(), s.C(), s.D(), h);
      }
      continuous = s;
      try {
        return discretize(s, h, method);
      } catch (const std::exception& e) {
        fail(key_path("discretization", path), case_name_of(method) + " discretization at " +
                                                   num(h) + " s failed: " + discretize_failure(e));
      }
    };
    eff_plant = sampled(eff_plant, "plant", plant_method, continuous_plant);
    if (eff_controller && !eff_plant.D().isZero(0.0)) {
      fail("discretization.plant",
           "tustin gives the sampled plant a direct feedthrough (D != 0), but the closed loop "
           "needs a strictly proper plant; use zoh");
    }
    if (eff_controller) {
      eff_controller =
          sampled(*eff_controller, "controller", controller_method, continuous_controller);
    }
  } else if (eff_controller && !same_sample_time(hp, eff_controller->sample_time())) {
    const double hc = eff_controller->sample_time();
    if (hc == 0.0) {
      fail("controller.sample_time",
           "continuous controller with a discrete plant (sample time " + num(hp) +
               " s); give sample_time to have it discretized, or a discrete controller");
    }
    if (hp == 0.0) {
      fail("controller.sample_time",
           "discrete controller (" + num(hc) +
               " s) with a continuous plant; give sample_time to have the plant discretized");
    }
    fail("controller.sample_time", num(hc) + " s, but the plant's is " + num(hp) + " s");
  } else {
    h = hp;
  }

  // fragility, stability radius
  FragilityOptions frag;
  if (root.contains("fragility")) frag = fragility(root.at("fragility"));
  if (eff_sparse && frag.eigenvalue_weighting == EigenvalueWeighting::User) {
    fail("fragility.eigenvalue_weighting",
         "user weights cannot be used with a sparse_state_space plant (its Psi_total is a partial "
         "sum over the eigenvalues found nearest the stability boundary, not known in advance)");
  }
  std::optional<ClosedLoop> loop;
  if (eff_controller && !eff_sparse) loop = form_closed_loop(eff_plant, *eff_controller);
  if (eff_controller && eff_sparse) (void)form_sparse_closed_loop(*eff_sparse, *eff_controller);
  if (frag.eigenvalue_weighting == EigenvalueWeighting::User && loop) {
    const Index order = loop->plant_order + loop->controller_order;
    if (frag.user_weights.size() != order) {
      fail("fragility.user_weights",
           count(frag.user_weights.size(), "weight") + ", expected " + std::to_string(order) +
               " (one per closed-loop eigenvalue: plant order " +
               std::to_string(loop->plant_order) + " + controller order " +
               std::to_string(loop->controller_order) + ")");
    }
  }
  std::optional<StabilityRadiusOptions> radius;
  if (root.contains("stability_radius")) radius = stability_radius(root.at("stability_radius"));

  // lqr
  std::optional<CaseLqrWeights> lqr;
  if (root.contains("lqr") && eff_sparse) {
    fail("lqr", "not available with a sparse_state_space plant (LQR tuning needs a dense plant)");
  }
  if (root.contains("lqr")) {
    const json& l = root.at("lqr");
    require_object(l, "lqr");
    check_keys(l, "lqr", {"Q", "R", "x0"});
    CaseLqrWeights w;
    const Index n = eff_plant.order(), m = eff_plant.inputs();
    w.q = weights(required(l, "lqr", "Q"), "lqr.Q", n, "one per plant state");
    w.r = weights(required(l, "lqr", "R"), "lqr.R", m, "one per actuated plant input");
    const json& jx = required(l, "lqr", "x0");
    w.x0 = vector(jx, "lqr.x0");
    if (w.x0.size() != n) {
      fail("lqr.x0", count(w.x0.size(), "entry") + ", expected " + std::to_string(n) +
                         " (one per plant state)");
    }
    if (w.x0.norm() == 0.0) {
      fail("lqr.x0", "all zero (the cost constraint needs a nonzero initial state)");
    }
    lqr = w;
  }

  // run
  std::vector<CaseTask> tasks;
  struct PendingTask {
    std::size_t index;  // into tasks
    std::size_t run;    // into "run"
    const ProblemKind* kind;
  };
  std::vector<PendingTask> posed;
  if (root.contains("run")) {
    const json& run = root.at("run");
    if (!run.is_array()) fail("run", "expected an array of tasks, got " + describe(run));
    for (std::size_t t = 0; t < run.size(); ++t) {
      const std::string path = index_path("run", static_cast<Index>(t));
      const json& task = run[t];
      require_object(task, path);
      std::vector<std::string> kinds = {"analyze", "realize", "lqr_tuning"};
      for (const std::string& k : problem_kind_names()) kinds.push_back(k);
      const std::string task_path = key_path(path, "task");
      if (!task.contains("task")) {
        fail(task_path, "missing required key (one of: " + join(kinds) + ")");
      }
      const std::size_t kind = choice(task.at("task"), task_path, kinds, "task");
      auto starts = [&](const json& j, int& out) {
        if (j.contains("starts")) {
          const std::int64_t s =
              integer_at_least(j.at("starts"), key_path(path, "starts"), 0, ">= 0 random starts");
          if (s > 100000) fail(key_path(path, "starts"), "out of range (expected at most 100000)");
          out = static_cast<int>(s);
        }
      };
      auto seed = [&](const json& j, unsigned& out) {
        if (j.contains("seed")) {
          const std::string p = key_path(path, "seed");
          const std::int64_t s = integer(j.at("seed"), p);
          if (s < 0 || s > 4294967295LL) {
            fail(p, std::to_string(s) + " is out of range (expected in [0, 4294967295])");
          }
          out = static_cast<unsigned>(s);
        }
      };
      auto real_in = [&](const json& j, const std::string& key, double& out, auto ok,
                         const std::string& range) {
        if (!j.contains(key)) return;
        const std::string p = key_path(path, key);
        out = number(j.at(key), p);
        if (!ok(out)) fail(p, num(out) + " is out of range (expected " + range + ")");
      };
      auto need_controller = [&](const std::string& what) {
        if (!eff_controller) fail(task_path, what + " needs a controller (the file has none)");
      };
      if (kind >= 3) {
        // A registered kind: its keys now, its problems once the rest of the file is read.
        const ProblemKind* registered = find_problem_kind(kinds[kind]);
        std::vector<std::string> allowed{"task"};
        allowed.insert(allowed.end(), registered->keys.begin(), registered->keys.end());
        check_keys(task, path, allowed);
        posed.push_back({tasks.size(), t, registered});
        tasks.emplace_back(PosedTask{registered->task, {}});
      } else if (kind == 0) {
        check_keys(task, path, {"task"});
        need_controller("analyze");
        tasks.emplace_back(AnalyzeTask{});
      } else if (kind == 1) {
        check_keys(task, path,
                   {"task", "objectives", "solvers", "starts", "seed", "mix_weight", "l2_scaling",
                    "max_condition", "variable_bound", "tolerance"});
        RealizeTask r;
        r.objectives = {RealizationObjective::Psi};
        r.solvers = {default_solver()};
        r.options.random_starts = 2;
        if (task.contains("objectives")) {
          const std::string p = key_path(path, "objectives");
          const json& jo = task.at("objectives");
          if (!jo.is_array()) fail(p, "expected an array of objective names, got " + describe(jo));
          if (jo.empty()) fail(p, "empty (omit it for the default [\"psi\"])");
          r.objectives.clear();
          for (std::size_t i = 0; i < jo.size(); ++i) {
            const std::string pi = index_path(p, static_cast<Index>(i));
            static const std::vector<std::string> names{"psi", "rs", "mix", "l2", "noise"};
            const RealizationObjective o =
                parse_realization_objective(names[choice(jo[i], pi, names, "objective")]);
            if (std::find(r.objectives.begin(), r.objectives.end(), o) != r.objectives.end()) {
              fail(pi, "duplicate objective \"" + jo[i].get<std::string>() + "\"");
            }
            r.objectives.push_back(o);
          }
        }
        if (task.contains("solvers"))
          r.solvers = solvers(task.at("solvers"), key_path(path, "solvers"));
        starts(task, r.options.random_starts);
        seed(task, r.options.random_seed);
        real_in(
            task, "mix_weight", r.options.mix_weight, [](double v) { return v >= 0.0 && v <= 1.0; },
            "in [0, 1]");
        if (task.contains("l2_scaling")) {
          r.options.l2_scaling = boolean(task.at("l2_scaling"), key_path(path, "l2_scaling"));
        }
        real_in(
            task, "max_condition", r.options.max_condition,
            [](double v) { return v == 0.0 || v > 1.0; }, "> 1, or 0 = no bound");
        real_in(
            task, "variable_bound", r.options.variable_bound, [](double v) { return v >= 0.0; },
            ">= 0, 0 = unbounded");
        real_in(
            task, "tolerance", r.tolerance, [](double v) { return v > 0.0; }, "> 0");
        r.options.objective = r.objectives.front();
        r.options.fragility = frag;
        if (radius) r.options.radius = *radius;
        need_controller("realize");
        if (frag.parameter_weighting == ParameterWeighting::SkipTrivial) {
          fail("fragility.parameter_weighting",
               "skip_trivial cannot be used with a realize task: the 0/+-1 mask is that of the "
               "starting realization and does not move with T, so the searched value would not "
               "be Psi_total of the result (use all)");
        }
        // Whether the loop lets the search run (a dynamic controller, a stable loop) is checked by
        // the commands that run it (require_runnable_tasks), not here: the other commands study
        // the loop, unstable or not.
        tasks.emplace_back(std::move(r));
      } else {
        check_keys(task, path,
                   {"task", "objective", "solvers", "starts", "seed", "log_range", "sigma_min",
                    "decay_fraction", "cost_margin"});
        LqrTuningTask q;
        q.solvers = options_.known_solvers.empty() ? std::vector<std::string>{"all"}
                                                   : options_.known_solvers;
        if (task.contains("objective")) {
          q.options.objective = choice(task.at("objective"), key_path(path, "objective"),
                                       {"psi", "rs"}, "objective") == 0
                                    ? LqrTuningObjective::Psi
                                    : LqrTuningObjective::RealRadius;
        }
        if (task.contains("solvers"))
          q.solvers = solvers(task.at("solvers"), key_path(path, "solvers"));
        starts(task, q.options.random_starts);
        seed(task, q.options.random_seed);
        real_in(
            task, "log_range", q.options.log_range, [](double v) { return v > 0.0; }, "> 0");
        real_in(
            task, "sigma_min", q.options.sigma_min, [](double v) { return v > 0.0; },
            "> 0 1/s; omit it to derive it from decay_fraction");
        real_in(
            task, "decay_fraction", q.options.decay_fraction,
            [](double v) { return v > 0.0 && v <= 1.0; }, "in (0, 1]");
        real_in(
            task, "cost_margin", q.options.cost_margin, [](double v) { return v >= 0.0; }, ">= 0");
        q.options.fragility = frag;
        if (radius) q.options.radius = *radius;
        if (!lqr) fail(task_path, "lqr_tuning needs the lqr section (Q, R, x0)");
        if (eff_sparse) {
          fail(task_path,
               "lqr_tuning needs a dense plant (plant.type is sparse_state_space: the Riccati "
               "solution is dense)");
        }
        if (frag.eigenvalue_weighting == EigenvalueWeighting::User) {
          fail(task_path,
               "lqr_tuning does not take user eigenvalue weights (fragility.eigenvalue_weighting)");
        }
        if (P.is_discrete()) {
          fail(task_path,
               "lqr_tuning needs a continuous plant (plant.sample_time is " + num(hp) + " s)");
        }
        const StateSpace& cont = continuous_plant ? *continuous_plant : eff_plant;
        try {
          const LqrWeightTuning check(cont, lqr->q, lqr->r, lqr->x0, q.options);
        } catch (const std::exception& e) {
          fail(task_path, std::string("the nominal LQR design fails: ") + e.what());
        }
        tasks.emplace_back(std::move(q));
      }
    }
  }

  CaseFile out{.source = source_,
               .name = name,
               .description = description,
               .plant = eff_sparse && eff_sparse->order() <= options_.dense_plant_limit
                            ? eff_sparse->to_dense()
                            : eff_plant,
               .sparse_plant = eff_sparse,
               .controller = eff_controller,
               .continuous_plant = continuous_plant,
               .continuous_controller = continuous_controller,
               .sample_time = h,
               .plant_discretization = plant_method,
               .controller_discretization = controller_method,
               .feedback_sign = sign,
               .measured_outputs = measured,
               .actuated_inputs = actuated,
               .fragility = frag,
               .stability_radius = radius,
               .lqr = lqr,
               .published = published,
               .tasks = {},
               .dense_plant_limit = options_.dense_plant_limit};
  // The registered kinds' tasks see the whole file but its tasks.
  for (const PendingTask& p : posed) {
    const std::string path = index_path("run", static_cast<Index>(p.run));
    const TaskInput input{
        .task = root.at("run")[p.run],
        .path = path,
        .source = source_,
        .case_file = out,
        .solvers = [&](const std::string& key, const std::vector<std::string>& fallback) {
          const json& task = root.at("run")[p.run];
          return task.contains(key) ? solvers(task.at(key), key_path(path, key)) : fallback;
        }};
    std::vector<std::shared_ptr<const PosedProblem>> problems;
    try {
      problems = p.kind->parse(input);
    } catch (const CaseFileError&) {
      throw;
    } catch (const std::exception& e) {
      fail(path, p.kind->task + ": " + e.what());
    }
    if (problems.empty()) fail(path, p.kind->task + ": the task poses no problem");
    for (const auto& problem : problems) {
      if (!problem || problem->solvers().empty()) {
        fail(path, p.kind->task + ": a posed problem without solvers");
      }
      if (!options_.known_solvers.empty()) {
        for (const std::string& name : problem->solvers()) {
          require_known_solver(name, path, p.kind->task + ": ");
        }
      }
    }
    std::get<PosedTask>(tasks[p.index]).problems = std::move(problems);
  }
  out.tasks = std::move(tasks);
  return out;
}

}  // namespace

CaseFile parse_case_json(const std::string& text, const std::string& source_name,
                         const CaseFileOptions& options) {
  const json root = parse_json_document(text, source_name);
  try {
    return Parser(source_name, options).parse(root);
  } catch (const CaseFileError&) {
    throw;
  } catch (const std::exception& e) {
    // A kernel check that the parser did not anticipate: still one line naming the file.
    throw CaseFileError(source_name, "", e.what());
  }
}

CaseFile parse_case_file(const std::string& path, const CaseFileOptions& options) {
  // The type and size are checked before anything is read: parsing costs about 11 bytes of
  // memory and 0.1 us per byte of text (a 228 MB file of 10^7 sparse entries: 2.4 GB, 22 s).
  std::string text;
  try {
    text = read_input_file(path, kMaxCaseFileBytes, "", "a case file");
  } catch (const InputFileError& e) {
    throw CaseFileError(path, "", e.reason());
  }
  return parse_case_json(text, path, options);
}

void require_runnable_tasks(const CaseFile& c) {
  for (std::size_t i = 0; i < c.tasks.size(); ++i) {
    if (!std::holds_alternative<RealizeTask>(c.tasks[i]) || !c.controller) continue;
    const std::string path = index_path("run", static_cast<Index>(i)) + ".task";
    if (c.controller->order() == 0) {
      throw CaseFileError(c.source, path,
                          "realize needs a dynamic controller (this one is a static gain)");
    }
    if (c.sparse_plant) continue;  // the search checks a sparse loop (its spectrum is the cost)
    const ClosedLoop loop = form_closed_loop(c.plant, *c.controller);
    const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(loop.A_cl(), false).eigenvalues();
    for (Index k = 0; k < ev.size(); ++k) {
      if (!is_stable_eigenvalue(ev[k], loop.sample_time)) {
        throw CaseFileError(c.source, path,
                            "realize needs a stable closed loop, but it has the eigenvalue " +
                                eigenvalue_text(ev[k]) + " (check interconnection.feedback_sign)");
      }
    }
  }
}

const StateSpace& dense_case_plant(const CaseFile& c, const std::string& who) {
  if (c.sparse_plant && c.plant.order() != c.sparse_plant->order()) {
    throw CaseFileError(c.source, "plant",
                        std::to_string(c.sparse_plant->order()) +
                            " states in sparse_state_space form; " + who +
                            " needs the dense plant, which is kept only up to " +
                            std::to_string(c.dense_plant_limit) + " states");
  }
  return c.plant;
}

double study_sample_time(const CaseFile& c, std::optional<double> h, double fallback,
                         const std::string& option) {
  if (c.sample_time > 0.0) {
    if (h && *h != c.sample_time) {
      throw InvalidArgument(option + ": does not apply to a discrete case file (its sample_time, " +
                            std::to_string(c.sample_time) + " s, is the loop's)");
    }
    return c.sample_time;
  }
  return h.value_or(fallback);
}

std::string study_sample_time_field(const CaseFile& c, const std::string& option) {
  return c.sample_time > 0.0 ? c.source + ": sample_time" : option;
}

std::pair<StateSpace, StateSpace> case_models_at(const CaseFile& c, double h) {
  if (!c.controller) throw InvalidArgument(c.source + ": the case defines no controller");
  if (!(h >= 0.0) || !std::isfinite(h)) {
    throw InvalidArgument("--h: sample time " + num(h) + " s, expected >= 0");
  }
  if (same_sample_time(h, c.sample_time)) {
    return {dense_case_plant(c, "this study"), *c.controller};
  }
  const auto [plant, controller] = case_models_as_given(c, "this study");
  auto at = [&](const StateSpace& s, Discretization method, const char* what) {
    if (s.is_discrete()) {
      throw InvalidArgument(c.source + ": " + what + ": discrete (" + num(s.sample_time()) +
                            " s), cannot be studied at --h " + num(h) + " s");
    }
    if (h == 0.0) return s;
    try {
      return discretize(s, h, method);
    } catch (const std::exception& e) {
      throw InvalidArgument(c.source + ": " + what + ": its " + case_name_of(method) +
                            " discretization at --h " + num(h) +
                            " s failed: " + discretize_failure(e));
    }
  };
  return {at(plant, c.plant_discretization, "plant"),
          at(controller, c.controller_discretization, "controller")};
}

std::pair<StateSpace, StateSpace> case_models_as_given(const CaseFile& c, const std::string& who) {
  if (!c.controller) throw InvalidArgument(who + ": case " + c.name + " has no controller");
  const StateSpace& plant = dense_case_plant(c, who);
  return {c.continuous_plant.value_or(plant), c.continuous_controller.value_or(*c.controller)};
}

}  // namespace keel
