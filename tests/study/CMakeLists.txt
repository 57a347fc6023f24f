# Tests of the study library: key addressing through every front end
# (study run, factor and design sheets, optimisation variables, calibration keys).
file(GLOB STUDY_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
sprung_add_test(NAME study_tests SOURCES ${STUDY_TEST_SOURCES} LIBS sprung_study)
