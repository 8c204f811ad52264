#pragma once
#include <pybind11/pybind11.h>

#include "hourglass/core/snapshot.hpp"

namespace hourglass::python {
void bind_analysis(pybind11::module_& m);  // analysis.cpp
void bind_cg(pybind11::module_& m);        // cg.cpp
void bind_io(pybind11::module_& m);        // io.cpp
// A snapshot dict as hourglass.read_snapshot() returns it, shapes and dtypes checked (cg.cpp).
Snapshot snapshot_of(const pybind11::dict& d);
}  // namespace hourglass::python
