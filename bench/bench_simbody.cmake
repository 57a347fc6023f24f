# Issue 8: the household pump unit in Simbody (cross-check and speed comparison).
# Built only when Simbody's CMake config is found.
find_package(Simbody CONFIG QUIET)
if(Simbody_FOUND)
  add_executable(bench_simbody simbody_bench.cpp)
  target_link_libraries(bench_simbody PRIVATE sprung_engine SimTKsimbody SimTKmath SimTKcommon)
  target_include_directories(bench_simbody SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
  target_compile_definitions(bench_simbody PRIVATE SPRUNG_SOURCE_DIR="${SPRUNG_SOURCE_DIR}")
  add_test(NAME simbody_crosscheck COMMAND bench_simbody --check)
  set_tests_properties(simbody_crosscheck PROPERTIES LABELS slow TIMEOUT 600)
endif()
