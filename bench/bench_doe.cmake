# doe_bench: sampler/runner figures and the household sweep benchmark (issue 5).
# The household part evaluates runs exactly as `sprung sweep` does, through the
# app's CaseStudy (app/src/study.cpp, gap_eval.cpp compiled in).
add_executable(doe_bench doe_bench.cpp ${SPRUNG_SOURCE_DIR}/app/src/study.cpp
                         ${SPRUNG_SOURCE_DIR}/app/src/gap_eval.cpp)
target_include_directories(doe_bench PRIVATE ${SPRUNG_SOURCE_DIR}/app/src)
target_link_libraries(doe_bench PRIVATE sprung_doe sprung_engine sprung_geometry sprung_warnings)
target_compile_definitions(doe_bench PRIVATE SPRUNG_SOURCE_DIR="${SPRUNG_SOURCE_DIR}")
