# libFuzzer targets over the readers of untrusted input (HOURGLASS_BUILD_FUZZ, clang only).
# scripts/fuzz.sh builds them into build-fuzz/ and runs each on its corpus in fuzz/corpus/<name>/.
function(hourglass_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} hourglass_warnings)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
endfunction()

hourglass_fuzzer(fuzz_config hourglass)
target_sources(fuzz_config PRIVATE ${PROJECT_SOURCE_DIR}/apps/deck_overrides.cpp)
hourglass_fuzzer(fuzz_liggghts_dump hourglass_io)
hourglass_fuzzer(fuzz_tracking_csv hourglass_io)
hourglass_fuzzer(fuzz_snapshot_file hourglass_io)
hourglass_fuzzer(fuzz_checkpoint hourglass_dem)
target_compile_definitions(fuzz_checkpoint PRIVATE HOURGLASS_FUZZ_DECK="${CMAKE_CURRENT_SOURCE_DIR}/small_silo.toml")
