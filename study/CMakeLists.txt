# sprung_study: a case and its keys turned into runs, between the modules and
# the command line (engine <- doe, optim, validate <- study <- app). The study
# run of a sweep (CaseStudy: key assignments, simulation, gap responses of a
# case with meshes), the shell-and-suspension optimisation problem of
# `sprung optimize` (engine + shell + optim::Problem), the calibration keys
# of `calibrate`/`diagnose` (a factor sheet or a key list) and the calibration
# of `calibrate` (validate's fit over them).
add_library(sprung_study STATIC
  src/study.cpp
  src/gap_eval.cpp
  src/optimize_problem.cpp
  src/calibration_keys.cpp
  src/case_gap.cpp
  src/sweep_design.cpp
  src/optimize_run.cpp
  src/diagnose_run.cpp)
target_include_directories(sprung_study PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                        PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
# Public headers use doe (factors.h), geometry (meshes, shell), optim (Problem)
# and validate (the fit of a calibration).
target_link_libraries(sprung_study
  PUBLIC sprung_engine sprung_doe sprung_optim sprung_geometry sprung_validate
  PRIVATE TBB::tbb sprung_warnings)
set_target_properties(sprung_study PROPERTIES POSITION_INDEPENDENT_CODE ON)
