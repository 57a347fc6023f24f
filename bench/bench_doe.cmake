# doe_bench: sampler/runner figures and the household sweep benchmark (issue 5).
# The household part evaluates runs exactly as `sprung sweep` does, through
# sprung::study::CaseStudy (study/).
add_executable(doe_bench doe_bench.cpp)
target_link_libraries(doe_bench PRIVATE sprung_study sprung_doe sprung_engine sprung_geometry TBB::tbb
                                        sprung_warnings)
target_compile_definitions(doe_bench PRIVATE SPRUNG_SOURCE_DIR="${SPRUNG_SOURCE_DIR}")
