// keel's Python module, part 2: fragility (Psi_total and its gradient in T, eigenvalue
// sensitivities, the stability radii, the FWL margin, the bounds over all realizations), case
// files and the studies on them, the realization search, Python-defined problems on the solver
// backends, and the benchmark runner.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <pybind11/complex.h>
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <nlohmann/json.hpp>

#include "base/error.hpp"
#include "base/interrupt.hpp"
#include "benchmarks/bench_reference.hpp"
#include "benchmarks/bench_report.hpp"
#include "benchmarks/bench_riccati.hpp"
#include "benchmarks/bench_scaling.hpp"
#include "benchmarks/bench_suite.hpp"
#include "benchmarks/embedded_data.hpp"
#include "problems/case_file.hpp"
#include "problems/lqr_tuning.hpp"
#include "problems/realization_search.hpp"
#include "python/bindings.hpp"
#include "solvers/registry.hpp"
#include "studies/case_run.hpp"
#include "studies/finite_precision.hpp"
#include "studies/realize.hpp"
#include "studies/report.hpp"
#include "studies/stability_analysis.hpp"
#include "studies/tune.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/fragility.hpp"
#include "synthesis/realization_bounds.hpp"
#include "synthesis/stability_radius.hpp"

namespace keel::python {

using json = nlohmann::json;

namespace {

// FragilityOptions from keyword arguments spelled as in case files.
FragilityOptions fragility_options(const std::string& perturbation,
                                   const std::string& sensitivity_of,
                                   const std::string& parameter_weighting,
                                   const std::string& eigenvalue_weighting,
                                   const py::handle& user_weights) {
  auto pick = [](const std::string& field, const std::string& v,
                 const std::vector<std::string>& names) {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == v) return i;
    }
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    throw InvalidArgument(field + ": unknown value \"" + v + "\" (expected one of: " + list + ")");
  };
  FragilityOptions o;
  o.perturbation = pick("perturbation", perturbation, {"additive", "multiplicative"}) == 0
                       ? Perturbation::Additive
                       : Perturbation::Multiplicative;
  o.sensitivity_of =
      pick("sensitivity_of", sensitivity_of, {"eigenvalue", "stability_distance"}) == 0
          ? SensitivityOf::Eigenvalue
          : SensitivityOf::StabilityDistance;
  o.parameter_weighting =
      pick("parameter_weighting", parameter_weighting, {"all", "skip_trivial"}) == 0
          ? ParameterWeighting::All
          : ParameterWeighting::SkipTrivial;
  const std::size_t w =
      pick("eigenvalue_weighting", eigenvalue_weighting, {"unit", "stability_margin", "user"});
  o.eigenvalue_weighting = w == 0   ? EigenvalueWeighting::Unit
                           : w == 1 ? EigenvalueWeighting::StabilityMargin
                                    : EigenvalueWeighting::User;
  if (o.eigenvalue_weighting == EigenvalueWeighting::User) {
    if (user_weights.is_none()) {
      throw InvalidArgument("user_weights: required with eigenvalue_weighting=\"user\"");
    }
    o.user_weights = to_vector(user_weights, "user_weights");
  } else if (!user_weights.is_none()) {
    throw InvalidArgument("user_weights: only with eigenvalue_weighting=\"user\"");
  }
  return o;
}

// The keyword arguments of fragility_options, appended to a binding.
#define KEEL_FRAGILITY_ARGS                                                         \
  py::arg("perturbation") = "additive", py::arg("sensitivity_of") = "eigenvalue",   \
  py::arg("parameter_weighting") = "all", py::arg("eigenvalue_weighting") = "unit", \
  py::arg("user_weights") = py::none()

RealizationObjective objective_of(const std::string& name) {
  return parse_realization_objective(name);
}

// One interruptible call (run_interruptible): the flag the computation polls and the Python
// exception that stopped it (a KeyboardInterrupt from Ctrl-C, one raised in a callback, or a
// ValueError for a callback's malformed value), raised again when the call returns.
class Interruption {
 public:
  std::atomic<bool>& flag() { return flag_; }
  // With the GIL: keeps the current Python error (clearing it) and raises the flag.
  void keep_python_error() {
    if (!error_) error_.emplace();  // py::error_already_set fetches and clears the error
    PyErr_Clear();
    flag_.store(true);
  }
  // With the GIL: a ValueError with `message`, kept as above.
  void keep_value_error(const std::string& message) {
    PyErr_SetString(PyExc_ValueError, message.c_str());
    keep_python_error();
  }
  bool has_error() const { return error_.has_value(); }
  // With the GIL: raises the kept error (as a C++ exception pybind11 turns back into it).
  [[noreturn]] void raise() {
    py::error_already_set e = std::move(*error_);
    error_.reset();
    throw e;
  }

 private:
  std::atomic<bool> flag_{false};
  std::optional<py::error_already_set> error_;
};

// f() without the GIL, stoppable. On Python's main thread f runs in a helper thread (with this
// call's interrupt flag, base/interrupt.hpp) while this thread checks for signals every 20 ms
// (PyErr_CheckSignals, which runs Python's handlers: Ctrl-C's KeyboardInterrupt); a signal's
// exception raises the flag, the library stops at its next evaluation, and the exception is
// raised here. On another thread (where Python runs no signal handlers) f runs in place, still
// stoppable by `stop` (a callback's error). Either way an error kept in `stop` is raised when f
// returns, whatever f returned.
template <class F>
auto run_interruptible(Interruption& stop, F&& f) {
  using R = decltype(f());
  std::optional<R> result;
  std::exception_ptr failure;
  auto body = [&] {
    const InterruptScope scope(&stop.flag());
    try {
      result.emplace(f());
    } catch (...) {
      failure = std::current_exception();
    }
  };
  const bool main_thread =
      PyThread_get_thread_ident() ==
      py::module_::import("threading").attr("main_thread")().attr("ident").cast<unsigned long>();
  {
    py::gil_scoped_release release;
    if (!main_thread) {
      body();
    } else {
      std::mutex m;
      std::condition_variable cv;
      bool done = false;
      std::thread worker([&] {
        {
          // A Python thread state for the helper thread, kept for the whole call: the callbacks
          // of a Python-defined problem take the GIL with it (otherwise each would create and
          // delete one: 25 us instead of 1-2 us a callback).
          const py::gil_scoped_acquire thread_state;
          const py::gil_scoped_release run_without_gil;
          body();
        }
        const std::lock_guard<std::mutex> lock(m);
        done = true;
        cv.notify_all();
      });
      std::unique_lock<std::mutex> lock(m);
      while (!cv.wait_for(lock, std::chrono::milliseconds(20), [&] { return done; })) {
        lock.unlock();
        {
          py::gil_scoped_acquire gil;
          if (!stop.flag().load() && PyErr_CheckSignals() != 0) stop.keep_python_error();
        }
        lock.lock();
      }
      lock.unlock();
      worker.join();
    }
  }
  if (stop.has_error()) stop.raise();
  if (failure) std::rethrow_exception(failure);
  return std::move(*result);
}

// The shape of a numpy array, "(2, 2)".
std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// A Python object with the Problem protocol (python/keel/__init__.py, keel.Problem) as a
// keel::Problem. Every call takes the GIL (the solve runs without it). A Python exception in a
// callback becomes a C++ one (the solve ends "failed" with its message), except a
// KeyboardInterrupt or another BaseException that is not an Exception (SystemExit), which stops
// the solve and is raised again by keel.solve; so is a ValueError for a value of the wrong shape
// or type (a gradient that is not n numbers, a complex objective), which the solve never uses.
class PythonProblem final : public Problem {
 public:
  PythonProblem(py::object obj, Interruption& stop) : obj_(std::move(obj)), stop_(stop) {
    name_ = py::str(obj_.attr("name")());
    n_ = count_of("dimension");
    if (n_ < 1) throw InvalidArgument("dimension: " + std::to_string(n_) + ", expected >= 1");
    m_ = count_of("constraint_count");
    if (m_ < 0) {
      throw InvalidArgument("constraint_count: " + std::to_string(m_) + ", expected >= 0");
    }
    caps_.gradient = py::bool_(obj_.attr("has_gradient")());
    caps_.constraint_jacobian = py::bool_(obj_.attr("has_jacobian")());
    lower_ = vector_or(obj_.attr("lower_bounds")(), n_, -INFINITY, "lower_bounds");
    upper_ = vector_or(obj_.attr("upper_bounds")(), n_, INFINITY, "upper_bounds");
    if (m_ > 0) {
      clower_ = vector_or(obj_.attr("constraint_lower_bounds")(), m_, -INFINITY,
                          "constraint_lower_bounds");
      cupper_ = vector_or(obj_.attr("constraint_upper_bounds")(), m_, INFINITY,
                          "constraint_upper_bounds");
    }
    for (const py::handle& s : obj_.attr("starting_points")()) {
      if (!py::isinstance<py::sequence>(s) || py::isinstance<py::str>(s) || py::len(s) != 2) {
        throw InvalidArgument("starting_points: expected (name, x) pairs");
      }
      const py::sequence t = py::reinterpret_borrow<py::sequence>(s);
      starts_.push_back({py::str(t[0]), to_vector(t[1], "starting_points")});
      if (starts_.back().x.size() != n_) {
        throw InvalidArgument("starting_points: a start of size " +
                              std::to_string(starts_.back().x.size()) + ", expected " +
                              std::to_string(n_));
      }
    }
    if (starts_.empty()) throw InvalidArgument("starting_points: none");
  }
  std::string name() const override { return name_; }
  Eigen::Index dimension() const override { return n_; }
  Eigen::VectorXd lower_bounds() const override { return lower_; }
  Eigen::VectorXd upper_bounds() const override { return upper_; }
  std::vector<StartingPoint> starting_points() const override { return starts_; }
  double objective(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return call("objective", x, 0, 0)(0, 0);
  }
  Eigen::VectorXd gradient(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return call("gradient", x, n_, 0).col(0);
  }
  Eigen::Index constraint_count() const override { return m_; }
  Eigen::VectorXd constraint_lower_bounds() const override { return clower_; }
  Eigen::VectorXd constraint_upper_bounds() const override { return cupper_; }
  Eigen::VectorXd constraints(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return call("constraints", x, m_, 0).col(0);
  }
  Eigen::MatrixXd constraint_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x) const override {
    return call("jacobian", x, m_, n_);
  }
  ProblemCapabilities capabilities() const override { return caps_; }

 private:
  // An integer from a method (dimension, constraint_count), refused naming it otherwise.
  Eigen::Index count_of(const char* method) const {
    const py::object v = obj_.attr(method)();
    if (py::isinstance<py::bool_>(v) || !py::hasattr(v, "__index__")) {
      throw InvalidArgument(std::string(method) + ": returned " +
                            std::string(py::str(py::type::handle_of(v).attr("__name__"))) +
                            ", expected an integer");
    }
    return py::int_(v).cast<Eigen::Index>();
  }

  // What a callback returns, as a rows x cols matrix: rows = cols = 0 a real number (or a
  // 1-element array), cols = 0 a vector of `rows` entries (shape (rows,), or (rows, 1) / (1,
  // rows)), else a (rows, cols) array. Real entries only; NaN/Inf pass to the solver's monitor
  // (a failed solve). A value of another shape or type stops the solve with a ValueError.
  Eigen::MatrixXd call(const char* method, const Eigen::Ref<const Eigen::VectorXd>& x,
                       Eigen::Index rows, Eigen::Index cols) const {
    py::gil_scoped_acquire gil;
    if (stop_.has_error()) throw std::runtime_error("stopped");
    py::object r;
    try {
      r = obj_.attr(method)(Eigen::VectorXd(x));
    } catch (py::error_already_set& e) {
      if (!e.matches(PyExc_Exception)) {  // KeyboardInterrupt, SystemExit: stop and raise it
        e.restore();
        stop_.keep_python_error();
        throw std::runtime_error(std::string(method) + " interrupted");
      }
      const std::string what = e.what();
      throw std::runtime_error(std::string(method) + ": " + what);
    }
    const std::string expected =
        rows == 0 && cols == 0
            ? "a real number"
            : (cols == 0 ? "shape (" + std::to_string(rows) + ",), one entry per " +
                               (std::string(method) == "gradient" ? "variable" : "constraint")
                         : "shape (" + std::to_string(rows) + ", " + std::to_string(cols) +
                               "), constraints x variables");
    auto refuse = [&](const std::string& got) -> Eigen::MatrixXd {
      stop_.keep_value_error(std::string(method) + ": returned " + got + ", expected " + expected);
      throw std::runtime_error(std::string(method) + ": malformed value");
    };
    py::array a;
    try {
      a = py::array::ensure(r);
    } catch (py::error_already_set&) {
    }
    if (!a || r.is_none()) {
      PyErr_Clear();
      return refuse(std::string(py::str(py::type::handle_of(r).attr("__name__"))));
    }
    const char kind = a.dtype().kind();
    if (kind == 'c') return refuse("a complex value");
    if (kind != 'f' && kind != 'i' && kind != 'u') {
      return refuse(std::string(py::str(py::type::handle_of(r).attr("__name__"))) + " of dtype " +
                    std::string(py::str(a.dtype())));
    }
    const py::ssize_t size = a.size();
    bool fits;
    if (rows == 0 && cols == 0) {
      fits = size == 1 && a.ndim() <= 1;
    } else if (cols == 0) {
      fits = size == rows &&
             (a.ndim() == 1 || (a.ndim() == 2 && (a.shape(0) == 1 || a.shape(1) == 1)));
    } else {
      fits = a.ndim() == 2 && a.shape(0) == rows && a.shape(1) == cols;
    }
    if (!fits) return refuse("shape " + shape_text(a));
    const auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
    const Eigen::Index out_rows = rows == 0 ? 1 : rows, out_cols = cols == 0 ? 1 : cols;
    Eigen::MatrixXd M(out_rows, out_cols);
    const double* p = d.data();
    if (cols == 0) {
      for (Eigen::Index i = 0; i < out_rows; ++i) M(i, 0) = p[i];  // any 1-row/1-col layout
    } else {
      const auto v = d.unchecked<2>();
      for (Eigen::Index i = 0; i < rows; ++i) {
        for (Eigen::Index j = 0; j < cols; ++j) M(i, j) = v(i, j);
      }
    }
    return M;
  }
  static Eigen::VectorXd vector_or(const py::object& v, Eigen::Index n, double fill,
                                   const std::string& field) {
    if (v.is_none()) return Eigen::VectorXd::Constant(n, fill);
    Eigen::VectorXd out = to_matrix(v, field, true, true).col(0);
    if (out.size() != n) {
      throw InvalidArgument(field + ": " + std::to_string(out.size()) + " entries, expected " +
                            std::to_string(n));
    }
    return out;
  }

  py::object obj_;
  Interruption& stop_;
  std::string name_;
  Eigen::Index n_ = 0, m_ = 0;
  ProblemCapabilities caps_;
  Eigen::VectorXd lower_, upper_, clower_, cupper_;
  std::vector<StartingPoint> starts_;
};

// f() with the GIL released (it must not touch Python objects): the long computations.
template <class F>
auto without_gil(F&& f) {
  py::gil_scoped_release release;
  return f();
}

// The fields RealStabilityRadius and ComplexStabilityRadius share.
template <class Radius>
py::dict radius_dict(const Radius& r) {
  py::dict d;
  d["radius"] = r.radius;
  d["frequency"] = r.frequency;
  d["certified"] = r.certified;
  d["note"] = r.not_certified_reason;
  return d;
}

// Median seconds of `repeats` runs of f (for scripts/python-overhead.py), without the GIL.
template <class F>
double median_seconds(int repeats, F&& f) {
  return without_gil([&] {
    std::vector<double> t;
    for (int r = 0; r < std::max(repeats, 1); ++r) {
      const auto a = std::chrono::steady_clock::now();
      f();
      t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
    }
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  });
}

py::dict result_dict(const SolverResult& r) {
  py::dict d;
  d["solver"] = r.solver;
  d["status"] = to_string(r.status);
  d["raw_status"] = r.raw_status;
  d["message"] = r.message;
  d["x"] = r.x;
  d["objective"] = r.objective;
  d["constraint_values"] = r.constraint_values;
  d["max_constraint_violation"] = r.max_constraint_violation;
  d["iterations"] = r.iterations;
  d["objective_evaluations"] = r.objective_evaluations;
  d["gradient_evaluations"] = r.gradient_evaluations;
  d["wall_time_s"] = r.wall_time_seconds;
  d["history"] = r.history;
  return d;
}

CaseFile case_from(const py::handle& source) {
  CaseFileOptions o;
  o.known_solvers = solver_names();
  // A Python error of the conversion (json.dumps of a complex entry, os.fspath of a number) as
  // a ValueError naming the argument.
  auto convert = [](const char* module, const char* function, const py::handle& value) {
    try {
      return std::string(py::str(py::module_::import(module).attr(function)(value)));
    } catch (py::error_already_set& e) {
      if (!e.matches(PyExc_Exception)) throw;
      throw InvalidArgument("case: " + std::string(py::str(e.value())) +
                            " (expected a case file's path, a built-in name or a dict of its "
                            "keys with JSON values)");
    }
  };
  if (py::isinstance<py::dict>(source)) {
    return parse_case_json(convert("json", "dumps", source), "(dict)", o);
  }
  const std::string path = convert("os", "fspath", source);
  if (path == "uh60" || path == "uh60-deg" || path == "quadrotor") return bench::builtin_case(path);
  return parse_case_file(path, o);
}

}  // namespace

py::object to_python(const json& j) {
  switch (j.type()) {
    case json::value_t::null:
      return py::none();
    case json::value_t::boolean:
      return py::bool_(j.get<bool>());
    case json::value_t::number_integer:
      return py::int_(j.get<long long>());
    case json::value_t::number_unsigned:
      return py::int_(j.get<unsigned long long>());
    case json::value_t::number_float:
      return py::float_(j.get<double>());
    case json::value_t::string:
      return py::str(j.get<std::string>());
    case json::value_t::array: {
      py::list l;
      for (const json& v : j) l.append(to_python(v));
      return std::move(l);
    }
    case json::value_t::object: {
      py::dict d;
      for (const auto& [k, v] : j.items()) d[py::str(k)] = to_python(v);
      return std::move(d);
    }
    default:
      throw InvalidArgument("to_python: unsupported JSON value");
  }
}

void bind_studies(py::module_& m) {
  // ---- fragility of a loop
  m.def(
      "psi_total",
      [](const ClosedLoop& loop, const std::string& p, const std::string& s, const std::string& w,
         const std::string& e,
         const py::handle& uw) { return psi_total(loop, fragility_options(p, s, w, e, uw)); },
      py::arg("loop"), KEEL_FRAGILITY_ARGS,
      "Psi_total, the weighted closed-loop eigenvalue sensitivity to the controller parameters X "
      "(+inf when undefined)");
  m.def(
      "eigenvalue_sensitivities",
      [](const ClosedLoop& loop) {
        const EigenSensitivities s = closed_loop_eigen_sensitivity(loop);
        py::dict d;
        d["eigenvalues"] = s.eigenvalues;
        d["a"] = s.a;
        d["b"] = s.b;
        d["eigenvector_condition"] = s.eigenvector_condition;
        d["well_defined"] = s.well_defined;
        return d;
      },
      py::arg("loop"),
      "d lambda_k / d X = a_k b_k^T: {'eigenvalues', 'a', 'b', 'eigenvector_condition', "
      "'well_defined'}");
  py::class_<PsiOfTransform>(m, "PsiOfT",
                             "Psi_total(T) of the loop with the controller in coordinates T")
      .def(py::init([](const ClosedLoop& loop, const std::string& p, const std::string& s,
                       const std::string& w, const std::string& e, const py::handle& uw) {
             return PsiOfTransform(loop, fragility_options(p, s, w, e, uw));
           }),
           py::arg("loop"), KEEL_FRAGILITY_ARGS)
      .def(
          "value",
          [](const PsiOfTransform& f, const py::handle& T) { return f.value(to_matrix(T, "T")); },
          py::arg("T"))
      .def(
          "value_and_gradient",
          [](const PsiOfTransform& f, const py::handle& T) {
            Eigen::MatrixXd g;
            const double v = f.value_and_gradient(to_matrix(T, "T"), g);
            return py::make_tuple(v, g);
          },
          py::arg("T"), "(Psi_total(T), d Psi_total / d T)");
  m.def(
      "real_stability_radius",
      [](const ClosedLoop& loop) {
        const RealStabilityRadius r = without_gil([&] { return real_stability_radius(loop); });
        py::dict d = radius_dict(r);
        d["destabilizing_perturbation"] = r.destabilizing_perturbation;
        return d;
      },
      py::arg("loop"),
      "r_R: {'radius', 'frequency' (rad/s), 'certified', 'note', 'destabilizing_perturbation' "
      "(a real Delta of X, ||Delta||_2 = r_R)}");
  m.def(
      "complex_stability_radius",
      [](const ClosedLoop& loop) {
        return radius_dict(without_gil([&] { return complex_stability_radius(loop); }));
      },
      py::arg("loop"), "r_C: {'radius', 'frequency', 'certified', 'note'}");
  m.def(
      "fwl_margin",
      [](const ClosedLoop& loop, const std::string& p) {
        FragilityOptions o = fragility_options(p, "eigenvalue", "all", "unit", py::none());
        const FwlStability f = fwl_stability_measure(loop, o);
        return py::make_tuple(f.mu, f.bits);
      },
      py::arg("loop"), py::arg("perturbation") = "additive",
      "(mu, bits): the first-order max-norm FWL margin and the word length it implies");
  m.def(
      "realization_bounds",
      [](const ClosedLoop& loop) {
        const PsiLowerBound p = psi_lower_bound(loop);
        const RadiusUpperBound r = real_radius_upper_bound(loop);
        py::dict d;
        d["psi_lower_bound"] = p.valid ? py::object(py::float_(p.value)) : py::object(py::none());
        d["psi_note"] = p.reason;
        d["real_radius_upper_bound"] =
            r.valid ? py::object(py::float_(r.value)) : py::object(py::none());
        d["real_radius_note"] = r.reason;
        return d;
      },
      py::arg("loop"), "Psi_total and r_R bounds over every realization of the controller");

  // ---- solvers and Python-defined problems
  m.def("solver_names", &solver_names, "registered solver names");
  m.def(
      "_solve",
      [](const py::object& problem, const std::string& solver, const py::handle& x0,
         double tolerance, int max_iterations, double time_limit) {
        const std::unique_ptr<Solver> s = make_solver(solver);
        Interruption stop;
        const PythonProblem p(problem, stop);
        const Eigen::VectorXd start =
            x0.is_none() ? p.starting_points().front().x : to_vector(x0, "x0");
        if (start.size() != p.dimension()) {
          throw InvalidArgument("x0: " + std::to_string(start.size()) + " entries, expected " +
                                std::to_string(p.dimension()));
        }
        SolverOptions o;
        o.tolerance = tolerance;
        o.max_iterations = max_iterations;
        o.time_limit = time_limit;
        return result_dict(run_interruptible(stop, [&] { return s->solve(p, start, o); }));
      },
      py::arg("problem"), py::arg("solver"), py::arg("x0") = py::none(),
      py::arg("tolerance") = 1e-8, py::arg("max_iterations") = 1000, py::arg("time_limit") = 0.0);

  // ---- the realization search
  py::class_<RealizationSearch>(
      m, "RealizationSearch", "similarity transforms T of the controller, min Psi_total or max r_R")
      .def(py::init([](const StateSpace& plant, const StateSpace& controller,
                       const std::string& objective, int starts, unsigned seed,
                       const std::string& p, const std::string& s, const std::string& w,
                       const std::string& e, const py::handle& uw) {
             RealizationSearchOptions o;
             o.objective = objective_of(objective);
             o.random_starts = starts;
             o.random_seed = seed;
             o.fragility = fragility_options(p, s, w, e, uw);
             return RealizationSearch(plant, controller, o);
           }),
           py::arg("plant"), py::arg("controller"), py::arg("objective") = "psi",
           py::arg("starts") = 2, py::arg("seed") = 1u, KEEL_FRAGILITY_ARGS)
      .def(
          "solve",
          [](const RealizationSearch& search, const std::string& solver, double tolerance,
             const std::string& name, const StateSpace& controller) {
            const std::unique_ptr<Solver> s = make_solver(solver);
            Interruption stop;
            return to_python(run_interruptible(stop, [&] {
              return studies::realize(
                  name, search, *s, studies::realization_solver_options(solver, search, tolerance),
                  studies::case_controller_forms(controller));
            }));
          },
          py::arg("solver"), py::arg("tolerance"), py::arg("name"), py::arg("controller"));

  // ---- case files and the studies on them
  py::class_<CaseFile>(m, "CaseFile", "a validated case file (docs/case-format.md)")
      .def_readonly("name", &CaseFile::name)
      .def_readonly("source", &CaseFile::source)
      .def_readonly("description", &CaseFile::description)
      .def_readonly("plant", &CaseFile::plant)
      .def_readonly("controller", &CaseFile::controller)
      .def_readonly("dt", &CaseFile::sample_time)
      .def_property_readonly("sparse",
                             [](const CaseFile& c) { return c.sparse_plant.has_value(); });
  m.def("load_case", &case_from, py::arg("source"),
        "a case file from a path, a dict with the file's keys, or a built-in name (uh60, "
        "uh60-deg, quadrotor)");
  m.def(
      "_analyze",
      [](const CaseFile& c, std::optional<double> h, const std::string& h_field) {
        const studies::AnalyzeOptions o = studies::analyze_options(c, h, h_field);
        Interruption stop;
        const json a = run_interruptible(stop, [&] { return studies::analyze_case(c, o); });
        return py::make_tuple(to_python(a), a.dump(2), studies::analyze_case_markdown(a));
      },
      py::arg("case"), py::arg("h"), py::arg("h_field") = "h");
  m.def(
      "_realize_case",
      [](const CaseFile& c) {
        Interruption stop;
        return to_python(run_interruptible(stop, [&] { return studies::realize_case(c); }));
      },
      py::arg("case"));
  m.def(
      "_write_report",
      [](const std::string& dir, const std::map<std::string, std::string>& files) {
        studies::check_report_target(dir, "out");
        const studies::ReportLock lock(dir);
        studies::write_files_atomically(dir, files);
      },
      py::arg("dir"), py::arg("files"),
      "writes a report folder as keel does (refuses one it did not write)");

  m.def(
      "_check_report_target", [](const std::string& dir) { studies::check_report_target(dir); },
      py::arg("dir"),
      "refuses a report folder keel may not write (before the work, as the keel command does)");
  m.def(
      "_finite_precision",
      [](const CaseFile& c, std::optional<double> h, const std::string& solver) {
        const double hs = study_sample_time(c, h, 0.01, "h");
        Interruption stop;
        return to_python(
            run_interruptible(stop, [&] { return studies::case_finite_precision(c, hs, solver); }));
      },
      py::arg("case"), py::arg("h"), py::arg("solver"));
  m.def(
      "_tune_lqr",
      [](const StateSpace& plant, const py::handle& q, const py::handle& r, const py::handle& x0,
         const std::string& objective, const std::vector<std::string>& solvers, int starts,
         double cost_margin) {
        LqrTuningOptions o;
        o.objective = parse_lqr_tuning_objective(objective);
        o.random_starts = starts;
        o.cost_margin = cost_margin;
        const LqrWeightTuning problem(plant, to_vector(q, "q"), to_vector(r, "r"),
                                      to_vector(x0, "x0"), o);
        for (const std::string& name : solvers) solver_info(name);  // unknown names: ValueError
        Interruption stop;
        return to_python(run_interruptible(
            stop, [&] { return studies::lqr_tuning_report("python", problem, solvers, {}); }));
      },
      py::arg("plant"), py::arg("q"), py::arg("r"), py::arg("x0"), py::arg("objective"),
      py::arg("solvers"), py::arg("starts"), py::arg("cost_margin"));

  m.def(
      "_stability_analysis",
      [](const CaseFile& c, std::optional<double> h) {
        const studies::StabilityLoop loop = studies::case_stability_loop(c);
        studies::StabilityAnalysisOptions o;
        o.sample_time = study_sample_time(c, h, 0.01, "h");
        if (loop.plant.is_discrete()) o.sample_time = 0.0;  // its own loop, alone
        Interruption stop;
        return to_python(
            run_interruptible(stop, [&] { return studies::stability_analysis(loop, o); }));
      },
      py::arg("case"), py::arg("h"));

  // ---- the same calls timed in C++, for scripts/python-overhead.py (medians of `repeats` batches)
  m.def(
      "_time_psi_total",
      [](const ClosedLoop& loop, int calls, int repeats) {
        double sink = 0.0;
        const double t = median_seconds(repeats, [&] {
          for (int i = 0; i < calls; ++i) sink += psi_total(loop);
        });
        if (!(sink > 0.0)) throw NumericalError("psi_total: not positive");
        return t / calls;
      },
      py::arg("loop"), py::arg("calls"), py::arg("repeats"),
      "median seconds per psi_total call, timed in C++ (scripts/python-overhead.py)");
  m.def(
      "_time_realize",
      [](const StateSpace& plant, const StateSpace& controller, const std::string& solver,
         int starts, int repeats) {
        bool accepted = true;
        const double t = median_seconds(repeats, [&] {
          RealizationSearchOptions o;
          o.random_starts = starts;
          const RealizationSearch search(plant, controller, o);
          const std::unique_ptr<Solver> s = make_solver(solver);
          const json report = studies::realize(
              "python", search, *s, studies::realization_solver_options(solver, search, 1e-10),
              studies::case_controller_forms(controller));
          accepted = accepted && !report["best"].is_null();
        });
        if (!accepted) throw NumericalError("realize: no accepted run");
        return t;
      },
      py::arg("plant"), py::arg("controller"), py::arg("solver"), py::arg("starts"),
      py::arg("repeats"),
      "median seconds of the whole realization search, timed in C++ (scripts/python-overhead.py)");

  // ---- benchmarks
  m.def(
      "_bench",
      [](const std::string& suite_or_file, int jobs, const std::string& out_dir,
         const std::optional<std::vector<Eigen::Index>>& sizes, std::optional<int> repetitions,
         std::optional<int> grid_points) {
        if (jobs < 1) throw InvalidArgument("jobs: " + std::to_string(jobs) + ", expected >= 1");
        if (repetitions && *repetitions < 1) {
          throw InvalidArgument("repetitions: " + std::to_string(*repetitions) + ", expected >= 1");
        }
        if (grid_points && *grid_points < 100) {
          throw InvalidArgument("grid_points: " + std::to_string(*grid_points) +
                                ", expected >= 100");
        }
        for (const Eigen::Index n : sizes.value_or(std::vector<Eigen::Index>{})) {
          if (n < 1) throw InvalidArgument("sizes: " + std::to_string(n) + ", expected >= 1");
        }
        if (sizes && sizes->empty()) throw InvalidArgument("sizes: empty, expected orders >= 1");
        const bool file =
            suite_or_file.find('/') != std::string::npos ||
            (suite_or_file.size() > 5 && suite_or_file.substr(suite_or_file.size() - 5) == ".json");
        const bool scaling = !file && bench::suite_has_scaling(suite_or_file);
        const bool reference = !file && bench::suite_has_reference(suite_or_file);
        if (sizes && !scaling && !reference) {
          throw InvalidArgument("sizes: only for the large and reference suites");
        }
        if (grid_points && !reference) {
          throw InvalidArgument("grid_points: only for the reference suite");
        }
        // The report folder checked and locked before the work, as `keel bench` does.
        std::optional<studies::ReportLock> lock;
        if (!out_dir.empty()) {
          studies::check_report_target(out_dir, "out");
          lock.emplace(out_dir);
        }
        Interruption stop;
        const json results = run_interruptible(stop, [&] {
          const std::vector<bench::BenchCase> cases =
              file ? bench::case_file_cases(suite_or_file) : bench::suite_cases(suite_or_file);
          bench::BenchRunOptions o;
          o.jobs = jobs;
          o.suite = file ? cases.front().name : suite_or_file;
          o.stop = &stop.flag();  // no new entry after Ctrl-C; the running ones stop too
          o.repetitions = repetitions.value_or(1);
          json r = bench::run_bench(cases, o);
          // The parts of a suite beside its solver entries, as `keel bench` runs them: the
          // CAREX/DAREX equations, the large suite's scaling, keel against SLICOT.
          std::map<std::string, std::string> files = bench::bench_report_files(r);
          if (!file && bench::suite_has_riccati(suite_or_file)) {
            r["riccati"] = bench::riccati_benchmark(repetitions.value_or(5));
            if (!out_dir.empty()) {
              files["report.md"] += bench::riccati_markdown(r["riccati"]);
              files["riccati.csv"] = bench::riccati_csv(r["riccati"]);
            }
          }
          throw_if_interrupted();
          if (scaling) {
            bench::ScalingOptions so;
            if (sizes) so.sizes = *sizes;
            so.repetitions = repetitions.value_or(so.repetitions);
            r["scaling"] = bench::scaling_benchmark(so);
            if (!out_dir.empty())
              files["report.md"] += bench::scaling_markdown(r["scaling"], files);
          }
          if (reference) {
            bench::ReferenceOptions ro;
            if (sizes) ro.sizes = *sizes;
            ro.repetitions = repetitions.value_or(ro.repetitions);
            ro.grid_points = grid_points.value_or(ro.grid_points);
            r["reference"] = bench::reference_benchmark(ro);
            if (!out_dir.empty()) {
              files["report.md"] += bench::reference_markdown(r["reference"], files);
              files["reference.csv"] = bench::reference_csv(r["reference"]);
            }
          }
          throw_if_interrupted();
          if (!out_dir.empty()) studies::write_files_atomically(out_dir, files);
          return r;
        });
        return to_python(results);
      },
      py::arg("suite"), py::arg("jobs") = 1, py::arg("out") = "", py::arg("sizes") = py::none(),
      py::arg("repetitions") = py::none(), py::arg("grid_points") = py::none());
}

}  // namespace keel::python
