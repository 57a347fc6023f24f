file(GLOB REPORT_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_report*.cpp")
sprung_add_test(NAME report_tests SOURCES ${REPORT_TEST_SOURCES}
                LIBS sprung_report nlohmann_json::nlohmann_json)

# End-to-end tests of the `sprung` command (exit codes, files, resume, determinism).
sprung_add_test(NAME cli_tests SOURCES test_cli.cpp LIBS sprung_engine LABELS slow)
target_compile_definitions(cli_tests PRIVATE SPRUNG_CLI="$<TARGET_FILE:sprung>")
add_dependencies(cli_tests sprung)
