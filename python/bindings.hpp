// Shared pieces of keel's Python module (python/module.cpp): numpy conversions that name the
// field they read, the JSON-to-Python conversion of the study reports, and the binding functions
// of each unit.
#pragma once

#include <string>

#include <pybind11/pybind11.h>

#include <nlohmann/json_fwd.hpp>

#include "synthesis/eigen.hpp"

namespace keel::python {

namespace py = pybind11;

/// A 2-D float array (anything numpy.asarray takes) as a matrix. InvalidArgument (ValueError in
/// Python) naming `field` for a non-numeric input, a shape other than 2-D (1-D when
/// allow_vector, read as a column), or a NaN or (unless allow_infinite: bounds) infinite entry
/// ("B[1, 0] is NaN").
Eigen::MatrixXd to_matrix(const py::handle& value, const std::string& field,
                          bool allow_vector = false, bool allow_infinite = false);

/// A 1-D float array as a vector, with the same checks.
Eigen::VectorXd to_vector(const py::handle& value, const std::string& field);

/// A study report (nlohmann JSON) as Python dicts, lists, floats, ints, strings, None.
py::object to_python(const nlohmann::json& j);

void bind_lti(py::module_& m);      // python/bind_lti.cpp
void bind_studies(py::module_& m);  // python/bind_studies.cpp
void bind_solve(py::module_& m);    // python/bind_solve.cpp

}  // namespace keel::python
