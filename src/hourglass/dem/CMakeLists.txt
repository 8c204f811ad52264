# The dem module.
hourglass_module(dem DEPENDS hourglass_io hourglass_core)
