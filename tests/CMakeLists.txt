find_package(GTest REQUIRED CONFIG)
include(GoogleTest)

# sprung_add_test(NAME name SOURCES a.cpp b.cpp LIBS lib... [LABELS fast|slow])
function(sprung_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main sprung_warnings)
  target_compile_definitions(${T_NAME} PRIVATE
    SPRUNG_SOURCE_DIR="${SPRUNG_SOURCE_DIR}"
    SPRUNG_SHARED_DIR="${SPRUNG_SHARED_DIR}"
    SPRUNG_TEST_DATA_DIR="${SPRUNG_SOURCE_DIR}/tests/data")
  if(NOT T_LABELS)
    set(T_LABELS fast)
  endif()
  gtest_discover_tests(${T_NAME} PROPERTIES LABELS "${T_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

foreach(module engine ${SPRUNG_MODULES})
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()

# Fuzz entry points (libFuzzer targets with SPRUNG_FUZZ=ON; their regression
# driver always), when every reader's module is built.
if(TARGET sprung_validate AND TARGET sprung_doe AND TARGET sprung_geometry)
  add_subdirectory(fuzz)
endif()
