# The core module.
hourglass_module(core)
# Provenance of the build: the project version and the git commit at configure time (a new commit
# shows after the next cmake configure; "unknown" outside a git checkout).
execute_process(COMMAND git rev-parse HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE HOURGLASS_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE git_status ERROR_QUIET)
if(NOT git_status EQUAL 0 OR HOURGLASS_GIT_COMMIT STREQUAL "")
  set(HOURGLASS_GIT_COMMIT "unknown")
endif()
configure_file(build_info.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp @ONLY)
target_sources(hourglass_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/build_info.cpp)
