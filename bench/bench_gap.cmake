add_executable(bench_gap bench_gap.cpp)
target_link_libraries(bench_gap PRIVATE sprung_geometry TBB::tbb sprung_warnings)
