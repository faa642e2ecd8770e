// keel's Python module, part 1: models (StateSpace, TransferFunction), interconnections and the
// closed loop, the standard realizations, discretization and the Riccati solvers.
#include <cmath>
#include <string>
#include <vector>

#include <pybind11/complex.h>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "base/error.hpp"
#include "python/bindings.hpp"
#include "synthesis/closed_loop.hpp"
#include "synthesis/conversions.hpp"
#include "synthesis/discretize.hpp"
#include "synthesis/realization.hpp"
#include "synthesis/riccati.hpp"
#include "synthesis/state_space.hpp"
#include "synthesis/transfer_function.hpp"

namespace keel::python {

namespace {

std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// A real scalar argument (a Python or numpy int or float, not bool or complex), refused naming
// `field` otherwise.
double real_number(const py::handle& value, const std::string& field) {
  if (py::isinstance<py::float_>(value) || py::isinstance<py::int_>(value)) {
    if (!py::isinstance<py::bool_>(value)) return value.cast<double>();
  }
  const py::object np = py::module_::import("numpy");
  if (py::isinstance(value, np.attr("integer")) || py::isinstance(value, np.attr("floating"))) {
    return value.cast<double>();
  }
  throw InvalidArgument(field + ": expected a real number, got " +
                        std::string(py::str(py::type::handle_of(value).attr("__name__"))));
}

// A StateSpace from numpy arrays; D absent = zeros (outputs of C x inputs of B).
StateSpace make_state_space(const py::handle& A, const py::handle& B, const py::handle& C,
                            const py::handle& D, const py::handle& dt_value) {
  const double dt = real_number(dt_value, "dt");
  const Eigen::MatrixXd a = to_matrix(A, "A"), b = to_matrix(B, "B"), c = to_matrix(C, "C");
  if (a.rows() != a.cols()) {
    throw InvalidArgument("A: " + std::to_string(a.rows()) + " x " + std::to_string(a.cols()) +
                          ", expected a square matrix");
  }
  if (b.rows() != a.rows()) {
    throw InvalidArgument("B: " + std::to_string(b.rows()) + " rows, expected " +
                          std::to_string(a.rows()) + " (one per state)");
  }
  if (c.cols() != a.rows()) {
    throw InvalidArgument("C: " + std::to_string(c.cols()) + " columns, expected " +
                          std::to_string(a.rows()) + " (one per state)");
  }
  const Eigen::MatrixXd d =
      D.is_none() ? Eigen::MatrixXd::Zero(c.rows(), b.cols()) : to_matrix(D, "D");
  if (d.rows() != c.rows() || d.cols() != b.cols()) {
    throw InvalidArgument("D: " + std::to_string(d.rows()) + " x " + std::to_string(d.cols()) +
                          ", expected " + std::to_string(c.rows()) + " x " +
                          std::to_string(b.cols()) + " (outputs x inputs)");
  }
  if (!(dt >= 0.0) || !std::isfinite(dt)) {
    throw InvalidArgument("dt: " + std::to_string(dt) + ", expected 0 (continuous) or > 0 s");
  }
  return StateSpace(a, b, c, d, dt);
}

Discretization method_of(const std::string& name) {
  if (name == "zoh") return Discretization::ZeroOrderHold;
  if (name == "tustin") return Discretization::Tustin;
  throw InvalidArgument("method: unknown method \"" + name + "\" (expected one of: zoh, tustin)");
}

py::dict riccati_dict(const RiccatiSolution& s) {
  py::dict d;
  d["P"] = s.P;
  d["K"] = s.K;
  d["closed_loop_eigenvalues"] = s.closed_loop_eigenvalues;
  d["relative_residual"] = s.relative_residual;
  d["condition_u11"] = s.condition_u11;
  return d;
}

Eigen::MatrixXd optional_matrix(const py::handle& h, const std::string& field) {
  return h.is_none() ? Eigen::MatrixXd() : to_matrix(h, field);
}

}  // namespace

namespace {

// `value` as a float64 array, refused naming `field` unless its entries are real numbers (bool,
// integer or float dtype): a complex array would lose its imaginary part in the cast, a string
// or object array has no numbers.
py::array_t<double, py::array::forcecast> real_array(const py::handle& value,
                                                     const std::string& field) {
  const std::string type = py::str(py::type::handle_of(value).attr("__name__"));
  if (value.is_none()) throw InvalidArgument(field + ": expected a numeric array, got None");
  py::array raw;
  try {
    raw = py::array::ensure(value);
  } catch (const py::error_already_set&) {
  }
  if (!raw) {
    PyErr_Clear();
    throw InvalidArgument(field + ": expected a numeric array, got " + type);
  }
  const char kind = raw.dtype().kind();
  if (kind == 'c') {
    throw InvalidArgument(field + ": complex entries (" + type + " of dtype " +
                          std::string(py::str(raw.dtype())) +
                          "), expected real numbers (keel's models are real)");
  }
  if (kind != 'f' && kind != 'i' && kind != 'u' && kind != 'b') {
    throw InvalidArgument(field + ": expected a numeric array, got " + type + " of dtype " +
                          std::string(py::str(raw.dtype())));
  }
  return py::array_t<double, py::array::forcecast>::ensure(raw);
}

}  // namespace

Eigen::MatrixXd to_matrix(const py::handle& value, const std::string& field, bool allow_vector,
                          bool allow_infinite) {
  const py::array_t<double, py::array::forcecast> a = real_array(value, field);
  if (a.ndim() != 2 && !(allow_vector && a.ndim() == 1)) {
    throw InvalidArgument(field + ": expected a 2-D array" +
                          (allow_vector ? std::string(" or a 1-D one") : std::string()) +
                          ", got shape " + shape_of(a));
  }
  const py::ssize_t rows = a.shape(0), cols = a.ndim() == 2 ? a.shape(1) : 1;
  Eigen::MatrixXd M(rows, cols);
  for (py::ssize_t i = 0; i < rows; ++i) {
    for (py::ssize_t j = 0; j < cols; ++j) {
      const double v = a.ndim() == 2 ? a.at(i, j) : a.at(i);
      if (std::isnan(v) || (!allow_infinite && std::isinf(v))) {
        throw InvalidArgument(field + "[" + std::to_string(i) +
                              (a.ndim() == 2 ? ", " + std::to_string(j) : std::string()) + "] is " +
                              (std::isnan(v) ? "NaN" : "infinite"));
      }
      M(i, j) = v;
    }
  }
  return M;
}

Eigen::VectorXd to_vector(const py::handle& value, const std::string& field) {
  const py::array_t<double, py::array::forcecast> a = real_array(value, field);
  if (a.ndim() != 1) {
    throw InvalidArgument(field + ": expected a 1-D array, got shape " + shape_of(a));
  }
  return to_matrix(value, field, true).col(0);
}

void bind_lti(py::module_& m) {
  py::class_<StateSpace>(m, "StateSpace",
                         "x' = A x + B u, y = C x + D u (dt = 0), or x[k+1] = A x[k] + B u[k] "
                         "(dt > 0 s). Arrays are read-only views of keel's matrices.")
      .def(py::init(&make_state_space), py::arg("A"), py::arg("B"), py::arg("C"),
           py::arg("D") = py::none(), py::arg("dt") = 0)
      .def_property_readonly("A", &StateSpace::A, py::return_value_policy::reference_internal)
      .def_property_readonly("B", &StateSpace::B, py::return_value_policy::reference_internal)
      .def_property_readonly("C", &StateSpace::C, py::return_value_policy::reference_internal)
      .def_property_readonly("D", &StateSpace::D, py::return_value_policy::reference_internal)
      .def_property_readonly("dt", &StateSpace::sample_time, "sample time, s (0 = continuous)")
      .def_property_readonly("nstates", &StateSpace::order)
      .def_property_readonly("ninputs", &StateSpace::inputs)
      .def_property_readonly("noutputs", &StateSpace::outputs)
      .def("poles", &StateSpace::poles, "eigenvalues of A")
      .def("__call__", &StateSpace::evaluate, py::arg("s"),
           "the frequency response C (sI - A)^-1 B + D at the complex point s (z when dt > 0)")
      .def("__repr__", [](const StateSpace& s) {
        return "<keel.StateSpace: " + std::to_string(s.order()) + " states, " +
               std::to_string(s.inputs()) + " inputs, " + std::to_string(s.outputs()) +
               " outputs, dt = " + std::to_string(s.sample_time()) + ">";
      });

  py::class_<TransferFunction>(m, "TransferFunction",
                               "SISO num(s)/den(s), coefficients in descending powers")
      .def(py::init([](const py::handle& num, const py::handle& den, double dt) {
             const Eigen::VectorXd n = to_vector(num, "num"), d = to_vector(den, "den");
             return TransferFunction(std::vector<double>(n.data(), n.data() + n.size()),
                                     std::vector<double>(d.data(), d.data() + d.size()), dt);
           }),
           py::arg("num"), py::arg("den"), py::arg("dt") = 0.0)
      .def_property_readonly("num",
                             [](const TransferFunction& t) { return t.num().coefficients(); })
      .def_property_readonly("den",
                             [](const TransferFunction& t) { return t.den().coefficients(); })
      .def_property_readonly("dt", &TransferFunction::sample_time)
      .def("poles", &TransferFunction::poles)
      .def("zeros", &TransferFunction::zeros)
      .def("__call__", &TransferFunction::evaluate, py::arg("s"));

  m.def("ss", &controllable_companion, py::arg("tf"),
        "a transfer function's controllable companion form (keel's transfer-function form)");
  m.def("controllable_companion", &controllable_companion, py::arg("tf"));
  m.def("observable_companion", &observable_companion, py::arg("tf"));
  m.def("tf", &to_transfer_function, py::arg("sys"), "SISO state space to transfer function");
  m.def(
      "c2d",
      [](const StateSpace& sys, double h, const std::string& method) {
        return discretize(sys, h, method_of(method));
      },
      py::arg("sys"), py::arg("h"), py::arg("method") = "zoh",
      "discretization at h seconds: 'zoh' or 'tustin'");
  m.def(
      "feedback",
      [](const StateSpace& a, const StateSpace& b, int sign) { return feedback(a, b, sign); },
      py::arg("sys1"), py::arg("sys2"), py::arg("sign") = -1,
      "sys1 with sys2 in its feedback path, u1 = r + sign * y2 (python-control's sign)");
  m.def(
      "similarity_transform",
      [](const StateSpace& sys, const py::handle& T) {
        return similarity_transform(sys, to_matrix(T, "T"));
      },
      py::arg("sys"), py::arg("T"), "(T^-1 A T, T^-1 B, C T, D)");

  py::class_<ClosedLoop>(
      m, "ClosedLoop",
      "plant and controller in keel's loop, u = +controller(y): A_cl = M0 + M1 X "
      "M2 with X = [D_c C_c; B_c A_c]")
      .def_readonly("M0", &ClosedLoop::M0)
      .def_readonly("M1", &ClosedLoop::M1)
      .def_readonly("M2", &ClosedLoop::M2)
      .def_readonly("X", &ClosedLoop::X)
      .def_readonly("plant_order", &ClosedLoop::plant_order)
      .def_readonly("controller_order", &ClosedLoop::controller_order)
      .def_readonly("dt", &ClosedLoop::sample_time)
      .def_property_readonly("A_cl", [](const ClosedLoop& l) { return l.A_cl(); })
      .def("poles", [](const ClosedLoop& l) { return Eigen::MatrixXd(l.A_cl()).eigenvalues(); });
  m.def("closed_loop", &form_closed_loop, py::arg("plant"), py::arg("controller"),
        "keel's closed loop: the controller's output added to the plant input (u = +K(s) y); "
        "a controller designed for u = -K(s) y enters with its C and D negated");

  py::class_<TransformedRealization>(m, "Realization", "a realization and its similarity T")
      .def_readonly("system", &TransformedRealization::system)
      .def_readonly("T", &TransformedRealization::T)
      .def_readonly("structure_residual", &TransformedRealization::structure_residual);
  m.def(
      "modal_form", [](const StateSpace& s) { return modal_form(s); }, py::arg("sys"),
      "real modal (Jordan) form, unscaled");
  m.def("normalized_modal_form", &normalized_modal_form, py::arg("sys"));
  m.def("balanced_realization", &balanced_realization, py::arg("sys"),
        "balanced stable part (normalized modal for the rest)");
  m.def(
      "schur_form", [](const StateSpace& s) { return schur_form(s); }, py::arg("sys"),
      "ordered real Schur form");

  // care and dare, lqr and dlqr: one binding each way, the solver passed in.
  using Riccati = RiccatiSolution (*)(
      const Eigen::Ref<const Eigen::MatrixXd>&, const Eigen::Ref<const Eigen::MatrixXd>&,
      const Eigen::Ref<const Eigen::MatrixXd>&, const Eigen::Ref<const Eigen::MatrixXd>&,
      const Eigen::Ref<const Eigen::MatrixXd>&, const RiccatiOptions&);
  auto riccati = [&m](const char* name, Riccati solve, const char* doc) {
    m.def(
        name,
        [solve](const py::handle& A, const py::handle& B, const py::handle& Q, const py::handle& R,
                const py::handle& S) {
          return riccati_dict(solve(to_matrix(A, "A"), to_matrix(B, "B"), to_matrix(Q, "Q"),
                                    to_matrix(R, "R"), optional_matrix(S, "S"), {}));
        },
        py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"), py::arg("S") = py::none(), doc);
  };
  riccati("care", &solve_care,
          "stabilizing CARE solution: {'P', 'K', 'closed_loop_eigenvalues', 'relative_residual', "
          "'condition_u11'}");
  riccati("dare", &solve_dare, "stabilizing DARE solution, the same keys as care");
  using Lqr = RiccatiSolution (*)(const StateSpace&, const Eigen::Ref<const Eigen::MatrixXd>&,
                                  const Eigen::Ref<const Eigen::MatrixXd>&,
                                  const Eigen::Ref<const Eigen::MatrixXd>&, const RiccatiOptions&);
  auto lqr_binding = [&m](const char* name, Lqr design, const char* doc) {
    m.def(
        name,
        [design](const StateSpace& sys, const py::handle& Q, const py::handle& R) {
          const RiccatiSolution s =
              design(sys, to_matrix(Q, "Q"), to_matrix(R, "R"), Eigen::MatrixXd(), {});
          return py::make_tuple(s.K, s.P, s.closed_loop_eigenvalues);
        },
        py::arg("sys"), py::arg("Q"), py::arg("R"), doc);
  };
  lqr_binding("lqr", &lqr,
              "continuous LQR: (K, P, eigenvalues of A - B K), as python-control's lqr");
  lqr_binding("dlqr", &dlqr, "discrete LQR: (K, P, eigenvalues)");
}

}  // namespace keel::python
