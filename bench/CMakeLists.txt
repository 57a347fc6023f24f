# Benchmarks: programs that print their figures (never timed tests).
add_executable(bench_engine bench_engine.cpp)
target_link_libraries(bench_engine PRIVATE sprung_engine sprung_warnings)
target_compile_definitions(bench_engine PRIVATE SPRUNG_SOURCE_DIR="${SPRUNG_SOURCE_DIR}")

foreach(extra bench_gap bench_doe bench_simbody)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${extra}.cmake")
    include("${CMAKE_CURRENT_SOURCE_DIR}/${extra}.cmake")
  endif()
endforeach()
