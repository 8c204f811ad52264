# The io module.
hourglass_module(io DEPENDS hourglass_core)
# The creator version written into every H5MD file.
target_compile_definitions(hourglass_io PRIVATE HOURGLASS_VERSION="${PROJECT_VERSION}")
# zlib: gzip-compressed text inputs (LIGGGHTS/LAMMPS dumps, tracking CSV), io/text_lines.cpp.
find_package(ZLIB REQUIRED)
target_link_libraries(hourglass_io PRIVATE ZLIB::ZLIB)
