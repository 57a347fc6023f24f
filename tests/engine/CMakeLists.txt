file(GLOB ENGINE_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
sprung_add_test(NAME engine_tests SOURCES ${ENGINE_TEST_SOURCES}
                LIBS sprung_engine tomlplusplus::tomlplusplus)
target_include_directories(engine_tests PRIVATE "${SPRUNG_SOURCE_DIR}/engine/src")
