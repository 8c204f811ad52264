# One GoogleTest executable per module: tests/<module>/test_*.cpp -> test_<module>.
include(GoogleTest)
# A module's tests link only that module (and what it depends on); the apps tests drive the
# built `hourglass` command and get its path as HOURGLASS_BINARY.
foreach(module core io dem gpu cg analysis apps)
  file(GLOB module_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/test_*.cpp)
  # Tests that need a CUDA device: their own executable, CTest label `gpu` (without one they run the same checks in host emulation).
  list(FILTER module_tests EXCLUDE REGEX "_cuda\\.cpp$")
  if(module_tests)
    add_executable(test_${module} ${module_tests})
    if(module STREQUAL "apps")
      target_link_libraries(test_${module} PRIVATE hourglass hourglass_warnings GTest::gtest_main)
      target_compile_definitions(test_${module} PRIVATE HOURGLASS_BINARY="$<TARGET_FILE:hourglass_cli>"
                                 HOURGLASS_CUDA_BUILT=$<BOOL:${HOURGLASS_WITH_CUDA}>)
      add_dependencies(test_${module} hourglass_cli)
    else()
      target_link_libraries(test_${module} PRIVATE hourglass_${module} hourglass_warnings GTest::gtest_main)
    endif()
    target_compile_definitions(test_${module} PRIVATE HOURGLASS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                               HOURGLASS_VERSION="${PROJECT_VERSION}")
    gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS ${module})
  endif()
endforeach()

# The contact models' orientation test checks the engine's arithmetic, which is compiled without
# fused multiply-adds (dem/CMakeLists.txt): a fused a * b + c is not symmetric in its two products.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/dem/test_contact_models.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

if(TARGET test_gpu)
  add_executable(test_gpu_cuda ${CMAKE_CURRENT_SOURCE_DIR}/gpu/test_device_engine_cuda.cpp)
  target_link_libraries(test_gpu_cuda PRIVATE hourglass_gpu hourglass_warnings GTest::gtest_main)
  gtest_discover_tests(test_gpu_cuda DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS gpu)
endif()

# A short silo run to a checkpoint, and with HOURGLASS_COMPARE_BUILD (another build folder, e.g. the
# native one from a portable build: scripts/test.sh) a test that both builds' checkpoints of the
# same run are the same bits (label dem).
add_executable(dem_flavour_run dem/flavour/dem_flavour_run.cpp)
target_link_libraries(dem_flavour_run PRIVATE hourglass_dem hourglass_warnings)
set(HOURGLASS_COMPARE_BUILD "" CACHE PATH "Build folder whose dem_flavour_run this build's must match bit for bit")
if(HOURGLASS_COMPARE_BUILD)
  add_test(NAME dem_same_bits_as_other_build
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/dem/flavour/compare_builds.py
                   $<TARGET_FILE:dem_flavour_run> ${HOURGLASS_COMPARE_BUILD}/tests/dem_flavour_run)
  set_tests_properties(dem_same_bits_as_other_build PROPERTIES LABELS dem TIMEOUT 600)
endif()

# The Python layer's tests run through pytest on Debian's interpreter.
if(HOURGLASS_BUILD_PYTHON)
  add_test(NAME python_tests
           COMMAND /usr/bin/python3 -m pytest -q ${PROJECT_SOURCE_DIR}/python/tests)
  set_tests_properties(python_tests PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python:${PROJECT_SOURCE_DIR}/python;HOURGLASS_BINARY=$<TARGET_FILE:hourglass_cli>"
    TIMEOUT 600)
endif()

# The package installed by pip into a fresh venv, its docs example and notebooks run there
# (issue 23). Label "package" (ctest -L package / -LE package); part of the normal suite. CMake
# builds _core beside the project's build folder, kept between runs (ccache reuses the objects).
if(HOURGLASS_BUILD_PYTHON)
  add_test(NAME python_package
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/package/check_install.py ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR}-package)
  set_tests_properties(python_package PROPERTIES LABELS package TIMEOUT 900)
endif()

# The domain decomposition's tests: one executable (its own main: MPI_Init, output from rank 0)
# run under mpirun on 1, 2 and 3 ranks (oversubscribed on a 2-core machine), label `domain`.
if(TARGET hourglass_domain)
  file(GLOB domain_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/domain/test_*.cpp)
  add_executable(test_domain ${domain_tests} ${CMAKE_CURRENT_SOURCE_DIR}/domain/mpi_test_main.cpp)
  target_link_libraries(test_domain PRIVATE hourglass_domain hourglass_warnings GTest::gtest)
  target_compile_definitions(test_domain PRIVATE HOURGLASS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  foreach(np 1 2 3)
    add_test(NAME domain_np${np}
             COMMAND ${MPIEXEC_EXECUTABLE} --oversubscribe ${MPIEXEC_NUMPROC_FLAG} ${np} $<TARGET_FILE:test_domain>)
    set_tests_properties(domain_np${np} PROPERTIES LABELS domain TIMEOUT 900 PROCESSORS ${np}
                         ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMP_WAIT_POLICY=passive")
  endforeach()
endif()
# `hourglass run` under mpirun on 1, 2 and 3 ranks and alone: the same checkpoint bits.
if(TARGET hourglass_domain AND HOURGLASS_BUILD_PYTHON)
  add_test(NAME domain_run_checkpoints
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/domain/run_checkpoints.py $<TARGET_FILE:hourglass_cli>
                   ${MPIEXEC_EXECUTABLE} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/domain_run_checkpoints)
  set_tests_properties(domain_run_checkpoints PROPERTIES LABELS domain TIMEOUT 1500 PROCESSORS 2)
endif()
