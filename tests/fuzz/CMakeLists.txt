# libFuzzer targets for every reader a user feeds (issue 9). Built only with
#   cmake -S . -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 \
#         -DSPRUNG_FUZZ=ON -DSPRUNG_SANITIZE=ON -DSPRUNG_BUILD_BENCH=OFF
#   cmake --build build-fuzz --target fuzz_all
#   tests/fuzz/run.sh build-fuzz 60        # 60 s per target
# Inputs that crashed once are kept in tests/fuzz/regressions/<target>/ and run
# by the normal test suite (fuzz_regressions) through the same entry points.
set(SPRUNG_FUZZ_TARGETS fuzz_units fuzz_csv fuzz_case fuzz_measurement fuzz_factor_sheet fuzz_mesh)
set(_libs_fuzz_units sprung_engine)
set(_libs_fuzz_csv sprung_engine)
set(_libs_fuzz_case sprung_engine)
set(_libs_fuzz_measurement sprung_validate)
set(_libs_fuzz_factor_sheet sprung_doe)
set(_libs_fuzz_mesh sprung_geometry)

if(SPRUNG_FUZZ)
  add_custom_target(fuzz_all)
  foreach(t ${SPRUNG_FUZZ_TARGETS})
    add_executable(${t} ${t}.cpp)
    target_link_libraries(${t} PRIVATE ${_libs_${t}})
    target_compile_definitions(${t} PRIVATE SPRUNG_SOURCE_DIR="${SPRUNG_SOURCE_DIR}")
    target_compile_options(${t} PRIVATE -fsanitize=fuzzer)
    target_link_options(${t} PRIVATE -fsanitize=fuzzer)
    add_dependencies(fuzz_all ${t})
  endforeach()
endif()

# Regression driver: the same entry points over the kept inputs (and the
# shipped cases as a smoke corpus), in the ordinary build.
add_executable(fuzz_regressions regression_main.cpp
  fuzz_units.cpp fuzz_csv.cpp fuzz_case.cpp fuzz_measurement.cpp fuzz_factor_sheet.cpp fuzz_mesh.cpp)
target_compile_definitions(fuzz_regressions PRIVATE SPRUNG_FUZZ_REGRESSION
  SPRUNG_SOURCE_DIR="${SPRUNG_SOURCE_DIR}")
target_link_libraries(fuzz_regressions PRIVATE sprung_engine sprung_validate sprung_doe sprung_geometry)
add_test(NAME fuzz_regressions COMMAND fuzz_regressions)
set_tests_properties(fuzz_regressions PROPERTIES LABELS fast)
