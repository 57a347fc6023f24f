find_package(GTest REQUIRED CONFIG)
include(GoogleTest)

# One precompiled header for the test executables: GoogleTest, the Eigen
# modules sprung's public headers include and the standard headers most tests
# use. Parsing them is most of a test file's compile time (test_equilibrium.cpp
# at -O3: 8.6 s CPU without, 4.7 s with; bench/README.md, "CI time"); built
# once here and reused by every test target that links a sprung library.
# Third-party and standard headers only, so that sprung's own headers are still
# compiled (and warned about) as written in each test file.
option(SPRUNG_TEST_PCH "Precompile the headers common to the test executables" ON)
if(SPRUNG_TEST_PCH)
  add_library(sprung_test_pch OBJECT test_pch.cpp)
  target_link_libraries(sprung_test_pch PRIVATE GTest::gtest Eigen3::Eigen sprung_warnings)
  target_precompile_headers(sprung_test_pch PRIVATE
    <gtest/gtest.h> <Eigen/Core> <Eigen/Geometry> <Eigen/Cholesky>
    <algorithm> <cmath> <filesystem> <fstream> <functional> <numbers> <sstream> <string> <vector>)
  # ccache caches compiles that use a GCC precompiled header only with these
  # (ccache manual, "Precompiled headers"); without them every test file would
  # be a cache miss for a developer or a CI runner that keeps its cache.
  if(CMAKE_CXX_COMPILER_LAUNCHER MATCHES "ccache")
    set(SPRUNG_TEST_PCH_LAUNCHER ${CMAKE_COMMAND} -E env
        "CCACHE_SLOPPINESS=pch_defines,time_macros" ${CMAKE_CXX_COMPILER_LAUNCHER})
    set_target_properties(sprung_test_pch PROPERTIES CXX_COMPILER_LAUNCHER "${SPRUNG_TEST_PCH_LAUNCHER}")
    target_compile_options(sprung_test_pch PRIVATE -fpch-preprocess)
  endif()
endif()

# sprung_add_test(NAME name SOURCES a.cpp b.cpp LIBS lib... [LABELS fast|slow])
function(sprung_add_test)
  cmake_parse_arguments(T "" "NAME" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main sprung_warnings)
  # The shared precompiled header needs Eigen's include path: test targets
  # that link a sprung library and have several files reuse it (43 of the 54
  # test files). Not the one-file targets: they gain the least, and through
  # the PCH GCC 12 no longer silences its false -Warray-bounds inside
  # std::string's operator+ (test_optimize.cpp), which -Werror would stop.
  list(LENGTH T_SOURCES _n_sources)
  if(SPRUNG_TEST_PCH AND _n_sources GREATER 1 AND T_LIBS MATCHES "sprung_")
    target_precompile_headers(${T_NAME} REUSE_FROM sprung_test_pch)
    if(SPRUNG_TEST_PCH_LAUNCHER)
      set_target_properties(${T_NAME} PROPERTIES CXX_COMPILER_LAUNCHER "${SPRUNG_TEST_PCH_LAUNCHER}")
      target_compile_options(${T_NAME} PRIVATE -fpch-preprocess)
    endif()
  endif()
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
