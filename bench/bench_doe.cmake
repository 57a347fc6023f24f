add_executable(doe_bench doe_bench.cpp)
target_link_libraries(doe_bench PRIVATE sprung_doe sprung_warnings)
