# The cg module.
hourglass_module(cg DEPENDS hourglass_io hourglass_core)
target_compile_options(hourglass_cg PRIVATE -fno-math-errno)  # sqrt and floor in vectorised loops
