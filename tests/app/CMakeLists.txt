file(GLOB REPORT_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_report*.cpp")
sprung_add_test(NAME report_tests SOURCES ${REPORT_TEST_SOURCES}
                LIBS sprung_report nlohmann_json::nlohmann_json)

# End-to-end tests of the `sprung` command (exit codes, files, resume, determinism).
sprung_add_test(NAME cli_tests SOURCES test_cli.cpp LIBS sprung_engine LABELS slow)
target_compile_definitions(cli_tests PRIVATE SPRUNG_CLI="$<TARGET_FILE:sprung>")
add_dependencies(cli_tests sprung)

# The same sweep command under mpirun (dedicated master + 2 workers) writes the
# same table, byte for byte, as the serial run.
if(SPRUNG_WITH_MPI AND MPI_C_FOUND AND MPIEXEC_EXECUTABLE)
  set(_sw "$<TARGET_FILE:sprung> sweep ${SPRUNG_SOURCE_DIR}/cases/compact-3spring --factors ${SPRUNG_SOURCE_DIR}/tests/data/cli/factors_compact.csv -n 8 --seed 4 --no-report -q")
  add_test(NAME cli_sweep_mpi_equals_serial
           COMMAND bash -c "set -e; d=$(mktemp -d); ${_sw} -j 1 -o $d/serial; ${MPIEXEC_EXECUTABLE} -np 3 --allow-run-as-root --oversubscribe ${_sw} -o $d/mpi; cmp $d/serial/results.csv $d/mpi/results.csv; rm -rf $d")
  set_tests_properties(cli_sweep_mpi_equals_serial PROPERTIES LABELS slow TIMEOUT 300)
endif()

# The bad-input catalogue: every file refused with exit code 2 and one line.
sprung_add_test(NAME bad_input_tests SOURCES test_bad_inputs.cpp LIBS sprung_engine LABELS slow)
target_compile_definitions(bad_input_tests PRIVATE SPRUNG_CLI="$<TARGET_FILE:sprung>")
add_dependencies(bad_input_tests sprung)

# `sprung optimize` / `sprung pareto`: the optimisation problem (sprung_study)
# against a brute-force grid, failed evaluations, CLI end to end, resume.
if(TARGET sprung_study)
  sprung_add_test(NAME optimize_tests SOURCES test_optimize.cpp
                  LIBS sprung_study sprung_optim sprung_geometry nlohmann_json::nlohmann_json)
  target_compile_definitions(optimize_tests PRIVATE SPRUNG_CLI="$<TARGET_FILE:sprung>")
  add_dependencies(optimize_tests sprung)
endif()

# Hidden-effect tests of `sprung diagnose` (synthetic bench data with an effect
# switched on; the case without it) and the null case over five seeds.
sprung_add_test(NAME hidden_effect_tests SOURCES test_hidden_effects.cpp
                LIBS nlohmann_json::nlohmann_json LABELS slow)
target_compile_definitions(hidden_effect_tests PRIVATE SPRUNG_CLI="$<TARGET_FILE:sprung>")
add_dependencies(hidden_effect_tests sprung)

# Key addressing end to end (issue 19): calibrate the tube stiffness on a synth
# file; every front end names the nearest keys for a misspelt one.
sprung_add_test(NAME key_addressing_tests SOURCES test_key_addressing.cpp
                LIBS nlohmann_json::nlohmann_json LABELS slow)
target_compile_definitions(key_addressing_tests PRIVATE SPRUNG_CLI="$<TARGET_FILE:sprung>")
add_dependencies(key_addressing_tests sprung)

# Bench files as they come (partial records, holes) through compare,
# calibrate and diagnose.
sprung_add_test(NAME bench_record_tests SOURCES test_bench_records.cpp
                LIBS nlohmann_json::nlohmann_json LABELS slow)
target_compile_definitions(bench_record_tests PRIVATE SPRUNG_CLI="$<TARGET_FILE:sprung>")
add_dependencies(bench_record_tests sprung)

# The diagnosis scorecard's hardest cases (bench/diag_scorecard): null data
# with encoder speed, a form mismatch, a large sensor offset; default options.
sprung_add_test(NAME scorecard_case_tests SOURCES test_scorecard_cases.cpp
                LIBS nlohmann_json::nlohmann_json LABELS slow)
target_compile_definitions(scorecard_case_tests PRIVATE SPRUNG_CLI="$<TARGET_FILE:sprung>")
add_dependencies(scorecard_case_tests sprung)
