# pybind11 module `hourglass._core` built next to the pure-Python package. `pip install .` drives
# this same file through setup.py (with Python3_EXECUTABLE set to pip's interpreter).
if(EXISTS /usr/bin/python3 AND NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Debian interpreter that sees python3-* packages")
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
file(GLOB HOURGLASS_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# The package version is the CMake project's (one source of truth): in the module and in
# hourglass/_version.py beside it.
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/hourglass_version.py.in ${PROJECT_BINARY_DIR}/python/hourglass/_version.py @ONLY)
if(HOURGLASS_PY_SOURCES)
  # NO_EXTRAS: no link-time optimisation for a thin binding layer (it only warned about serial
  # LTRANS jobs and bought nothing: the engine is in the static libraries).
  pybind11_add_module(_core NO_EXTRAS ${HOURGLASS_PY_SOURCES})
  # The bindings need the analysis and CG engines only (not the DEM simulator).
  target_link_libraries(_core PRIVATE hourglass_analysis hourglass_cg hourglass_io hourglass_core)
  target_compile_definitions(_core PRIVATE HOURGLASS_VERSION="${PROJECT_VERSION}")
  set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/hourglass)
  # Copy the pure-Python files beside the compiled module so one PYTHONPATH entry serves both; on
  # every build, so an edited script never runs stale from the build tree.
  add_custom_target(hourglass_python_files ALL
    COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/hourglass ${PROJECT_BINARY_DIR}/python/hourglass
    COMMENT "Copying the hourglass Python package into the build tree")
  add_dependencies(_core hourglass_python_files)
endif()
