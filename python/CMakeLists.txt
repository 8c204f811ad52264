# pybind11 module `hourglass._core` built next to the pure-Python package.
if(EXISTS /usr/bin/python3 AND NOT Python3_EXECUTABLE)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Debian interpreter that sees python3-* packages")
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
find_package(pybind11 CONFIG REQUIRED)
file(GLOB HOURGLASS_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(HOURGLASS_PY_SOURCES)
  # NO_EXTRAS: no link-time optimisation for a thin binding layer (it only warned about serial
  # LTRANS jobs and bought nothing: the engine is in the static libraries).
  pybind11_add_module(_core NO_EXTRAS ${HOURGLASS_PY_SOURCES})
  target_link_libraries(_core PRIVATE hourglass)
  set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/hourglass)
  # Copy the pure-Python files beside the compiled module so one PYTHONPATH entry serves both; on
  # every build, so an edited script never runs stale from the build tree.
  add_custom_target(hourglass_python_files ALL
    COMMAND ${CMAKE_COMMAND} -E copy_directory ${CMAKE_CURRENT_SOURCE_DIR}/hourglass ${PROJECT_BINARY_DIR}/python/hourglass
    COMMENT "Copying the hourglass Python package into the build tree")
  add_dependencies(_core hourglass_python_files)
endif()
