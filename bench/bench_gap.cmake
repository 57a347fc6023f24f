add_executable(bench_gap bench_gap.cpp)
target_link_libraries(bench_gap PRIVATE sprung_geometry sprung_engine TBB::tbb sprung_warnings)
target_compile_definitions(bench_gap PRIVATE SPRUNG_SOURCE_DIR="${SPRUNG_SOURCE_DIR}")
