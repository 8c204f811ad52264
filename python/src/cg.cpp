// Coarse-graining bindings: filled in once the cg/ public API lands.
#include "bindings.hpp"

namespace hourglass::python {
void bind_cg(pybind11::module_& m) { m.attr("HAS_CG") = false; }
}  // namespace hourglass::python
