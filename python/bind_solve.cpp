// keel's Python module, part 3: Python-defined problems (keel.Problem) on the solver backends,
// keel.solve and keel.solver_names.
#include <memory>
#include <string>
#include <vector>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "base/error.hpp"
#include "python/bindings.hpp"
#include "python/interruptible.hpp"
#include "solvers/registry.hpp"
#include "solvers/solver.hpp"

namespace keel::python {

namespace {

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

}  // namespace

void bind_solve(py::module_& m) {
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
}

}  // namespace keel::python
