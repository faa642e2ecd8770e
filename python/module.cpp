// keel's Python module `keel._keel` (docs/python.md): the library's models, fragility measures,
// case files, studies, realization search, solver backends and benchmark runner, called from
// Python with numpy arrays. python/keel/__init__.py is the public face; keel's errors become
// ValueError (bad input: keel::InvalidArgument, with keel's one-line message) and
// keel.NumericalError (keel::NumericalError).
#include <pybind11/pybind11.h>

#include "base/error.hpp"
#include "base/interrupt.hpp"
#include "python/bindings.hpp"

PYBIND11_MODULE(_keel, m) {
  namespace py = pybind11;
  m.doc() = "keel: non-fragile controller synthesis (the C++ library behind `import keel`)";
  static py::exception<keel::NumericalError> numerical(m, "NumericalError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const keel::InvalidArgument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const keel::NumericalError& e) {
      numerical(e.what());
    } catch (const keel::Interrupted&) {  // a stop without a kept Python error: as Ctrl-C
      PyErr_SetNone(PyExc_KeyboardInterrupt);
    }
  });
  keel::python::bind_lti(m);
  keel::python::bind_studies(m);
  keel::python::bind_solve(m);
}
