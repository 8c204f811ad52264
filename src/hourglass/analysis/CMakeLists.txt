# The analysis module.
hourglass_module(analysis DEPENDS hourglass_cg hourglass_io hourglass_core)
