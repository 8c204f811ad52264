# The io module.
hourglass_module(io DEPENDS hourglass_core)
# The creator version written into every H5MD file.
target_compile_definitions(hourglass_io PRIVATE HOURGLASS_VERSION="${PROJECT_VERSION}")
