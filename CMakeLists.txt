cmake_minimum_required(VERSION 3.25)
project(sprung VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Virtual prototyping of hermetic compressor suspensions")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SPRUNG_BUILD_TESTS "Build the test suite" ON)
option(SPRUNG_BUILD_BENCH "Build the benchmarks" ON)
option(SPRUNG_WITH_MPI "Build MPI support for distributed sweeps" ON)
option(SPRUNG_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(SPRUNG_FUZZ "Build the libFuzzer targets (clang only), see tests/fuzz/CMakeLists.txt" OFF)

if(SPRUNG_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Common warnings for our own targets (not for third-party headers).
add_library(sprung_warnings INTERFACE)
target_compile_options(sprung_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)

# --- Third-party packages (Debian 12), see .ci/setup -------------------------
find_package(Eigen3 3.4 REQUIRED CONFIG)   # CONFIG: CGAL's module would shadow it
find_package(SUNDIALS 6.4 REQUIRED CONFIG)
find_package(tomlplusplus REQUIRED CONFIG)
find_package(nlohmann_json REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(TBB REQUIRED CONFIG)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(XLSXWRITER REQUIRED IMPORTED_TARGET xlsxwriter)
find_package(libzip REQUIRED CONFIG)
find_package(pugixml REQUIRED CONFIG)
if(SPRUNG_WITH_MPI)
  find_package(MPI COMPONENTS C)
endif()

set(SPRUNG_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared" CACHE PATH "shared/ folder with spec/")
set(SPRUNG_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")

# --- Modules: engine <- doe, optim, validate <- study <- app; tests last -------
set(SPRUNG_MODULES "doe;optim;validate;study;app" CACHE STRING
    "Modules to build besides engine (a development aid; the default builds all)")
# app needs study: a build folder configured before study existed has the old
# list in its cache; insert study before app there.
if("app" IN_LIST SPRUNG_MODULES AND NOT "study" IN_LIST SPRUNG_MODULES)
  list(FIND SPRUNG_MODULES "app" _sprung_app_index)
  list(INSERT SPRUNG_MODULES ${_sprung_app_index} "study")
endif()
add_subdirectory(engine)
foreach(module ${SPRUNG_MODULES})
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()

if(SPRUNG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SPRUNG_BUILD_BENCH AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()
