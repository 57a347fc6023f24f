# Benchmarks: programs that print their figures (never timed tests).
add_executable(bench_engine bench_engine.cpp)
target_link_libraries(bench_engine PRIVATE sprung_engine sprung_warnings)
target_compile_definitions(bench_engine PRIVATE SPRUNG_SOURCE_DIR="${SPRUNG_SOURCE_DIR}")

foreach(extra bench_gap bench_doe bench_simbody)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${extra}.cmake")
    include("${CMAKE_CURRENT_SOURCE_DIR}/${extra}.cmake")
  endif()
endforeach()

# Blind scorecard of `sprung diagnose` (issue 14): runs the built `sprung`
# binary (synth, diagnose) as a user would and prints the confusion table.
add_executable(diag_scorecard diag_scorecard.cpp)
find_package(Threads REQUIRED)
target_link_libraries(diag_scorecard PRIVATE sprung_validate sprung_engine CLI11::CLI11
                      nlohmann_json::nlohmann_json Threads::Threads sprung_warnings)
target_compile_definitions(diag_scorecard PRIVATE SPRUNG_SOURCE_DIR="${SPRUNG_SOURCE_DIR}"
                           SPRUNG_CLI="$<TARGET_FILE:sprung>")
add_dependencies(diag_scorecard sprung)
