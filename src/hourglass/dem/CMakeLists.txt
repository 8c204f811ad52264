# The dem module.
hourglass_module(dem DEPENDS hourglass_io hourglass_core)
# errno is never read: let sqrt be an instruction, so the contact loop can run in SIMD lanes.
target_compile_options(hourglass_dem PRIVATE -fno-math-errno)
