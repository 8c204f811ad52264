# The cg module.
hourglass_module(cg DEPENDS hourglass_io hourglass_core)
