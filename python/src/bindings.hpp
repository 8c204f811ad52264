#pragma once
#include <pybind11/pybind11.h>

namespace hourglass::python {
void bind_analysis(pybind11::module_& m);  // analysis.cpp
void bind_cg(pybind11::module_& m);        // cg.cpp
}  // namespace hourglass::python
