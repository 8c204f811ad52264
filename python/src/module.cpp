// hourglass._core: the C++ analysis (and, where built, coarse-graining) library on numpy arrays.
// Functions take and return plain arrays and dicts so a notebook needs nothing else.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "hourglass/core/error.hpp"

namespace py = pybind11;

PYBIND11_MODULE(_core, m) {
  m.doc() = "hourglass C++ core: analysis of silo-discharge runs (and coarse-graining) on numpy arrays";
  m.attr("__version__") = HOURGLASS_VERSION;
  // Errors meant for the user surface as Python exceptions with the same message.
  // Translators run last-registered first, so the base class goes first.
  auto& error = py::register_exception<hourglass::Error>(m, "Error", PyExc_RuntimeError);
  py::register_exception<hourglass::ConfigError>(m, "ConfigError", error.ptr());
  py::register_exception<hourglass::IoError>(m, "IoError", error.ptr());
  hourglass::python::bind_analysis(m);
  hourglass::python::bind_cg(m);
  hourglass::python::bind_io(m);
}
