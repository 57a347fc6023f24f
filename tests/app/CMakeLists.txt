file(GLOB REPORT_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
sprung_add_test(NAME report_tests SOURCES ${REPORT_TEST_SOURCES}
                LIBS sprung_report nlohmann_json::nlohmann_json)
