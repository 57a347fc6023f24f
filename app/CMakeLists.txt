# Application layer: the report toolkit and the `sprung` executable.
add_subdirectory(report)

add_executable(sprung
  src/main.cpp
  src/cmd_simulate.cpp
  src/cmd_sweep.cpp
  src/report_sweep.cpp
  src/cmd_gap.cpp
  src/report_gap.cpp
  src/cmd_bench.cpp
  src/report_compare.cpp
  src/cmd_calibrate.cpp
  src/cmd_diagnose.cpp
  src/report_diagnose.cpp
  src/cmd_optimize.cpp
  src/report_optimize.cpp)
target_include_directories(sprung PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(sprung PRIVATE sprung_engine sprung_doe sprung_optim sprung_geometry sprung_validate sprung_study sprung_report CLI11::CLI11
                      nlohmann_json::nlohmann_json TBB::tbb sprung_warnings)
