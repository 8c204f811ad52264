cmake_minimum_required(VERSION 3.25)
project(hourglass VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HOURGLASS_NATIVE "Tune for the build machine's CPU (-march=native)" ON)
option(HOURGLASS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HOURGLASS_BUILD_PYTHON "Build the pybind11 module" ON)
option(HOURGLASS_BUILD_BENCH "Build the benchmarks" ON)
option(HOURGLASS_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; scripts/fuzz.sh)" OFF)

find_package(OpenMP REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(fmt REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

# The fuzz build instruments everything it compiles (coverage for libFuzzer, ASan, UBSan with
# every report fatal); the targets themselves link libFuzzer's main (fuzz/CMakeLists.txt).
if(HOURGLASS_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "HOURGLASS_BUILD_FUZZ needs clang: configure with CC=clang CXX=clang++ (scripts/fuzz.sh does)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  # The instrumentation keeps some `omp simd` loops from vectorising; that is not the code's fault.
  add_compile_options(-Wno-pass-failed)
  add_link_options(-fsanitize=address,undefined)
endif()

add_library(hourglass_warnings INTERFACE)
target_compile_options(hourglass_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

# Settings every module library shares.
add_library(hourglass_base INTERFACE)
target_include_directories(hourglass_base INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(hourglass_base SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(hourglass_base INTERFACE OpenMP::OpenMP_CXX ${HDF5_C_LIBRARIES} fmt::fmt PkgConfig::TOMLPP)
target_compile_definitions(hourglass_base INTERFACE TOML_EXCEPTIONS=1)
if(HOURGLASS_NATIVE)
  target_compile_options(hourglass_base INTERFACE -march=native)
endif()

# One static library per module (hourglass_<module>), each owning its source list, so a module
# builds and tests without the ones that depend on it:  core <- io <- dem ;  core, io <- cg <- analysis.
function(hourglass_module name)
  cmake_parse_arguments(M "" "" "DEPENDS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  add_library(hourglass_${name} STATIC ${sources})
  target_link_libraries(hourglass_${name} PUBLIC hourglass_base ${M_DEPENDS} PRIVATE hourglass_warnings)
endfunction()
add_subdirectory(src/hourglass/core)
add_subdirectory(src/hourglass/io)
add_subdirectory(src/hourglass/dem)
add_subdirectory(src/hourglass/cg)
add_subdirectory(src/hourglass/analysis)
# Everything, for the command-line front end and the Python module.
add_library(hourglass INTERFACE)
target_link_libraries(hourglass INTERFACE hourglass_analysis hourglass_cg hourglass_dem hourglass_io hourglass_core)

add_subdirectory(apps)

if(HOURGLASS_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(HOURGLASS_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(HOURGLASS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(HOURGLASS_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
