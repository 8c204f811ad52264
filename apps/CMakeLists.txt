# The `hourglass` command: one source file per subcommand.
file(GLOB HOURGLASS_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(hourglass_cli ${HOURGLASS_APP_SOURCES})
set_target_properties(hourglass_cli PROPERTIES OUTPUT_NAME hourglass RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(hourglass_cli PRIVATE hourglass hourglass_warnings CLI11::CLI11)
