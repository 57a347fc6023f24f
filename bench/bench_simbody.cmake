# Issue 8: the household pump unit in Simbody (cross-check and speed comparison,
# bench/README.md). Built only when Simbody's CMake config is found.
find_package(Simbody CONFIG QUIET)
if(Simbody_FOUND)
  # Simbody 3.7's headers do not compile as C++20 (ambiguous reversed operator==
  # on its index types): the Simbody model is a C++17 object library, the driver
  # (which uses sprung's C++20 headers) talks to it through plain std types.
  add_library(sprung_simbody_model OBJECT simbody_model.cpp)
  # The packaged Simbody 3.7 crashes (State copy) when its headers are compiled
  # with NDEBUG while the library was not: keep NDEBUG off for this file.
  set_target_properties(sprung_simbody_model PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON)
  target_compile_options(sprung_simbody_model PRIVATE -UNDEBUG)
  target_link_libraries(sprung_simbody_model PRIVATE SimTKsimbody SimTKmath SimTKcommon sprung_warnings)
  add_executable(bench_simbody simbody_bench.cpp $<TARGET_OBJECTS:sprung_simbody_model>)
  # SimTKmath exports its own bundled (old) SUNDIALS N_Vector functions: list
  # SUNDIALS ahead of Simbody so that sprung's CVODES/ARKODE calls bind to the
  # real SUNDIALS 6 (Simbody's Runge-Kutta integrators do not use N_Vector;
  # its CPodes integrator is therefore not used here).
  target_link_libraries(bench_simbody PRIVATE sprung_engine SUNDIALS::nvecserial_shared
                        SUNDIALS::cvodes_shared SUNDIALS::arkode_shared
                        SimTKsimbody SimTKmath SimTKcommon sprung_warnings)
  target_link_options(bench_simbody PRIVATE "LINKER:--no-as-needed")
  target_compile_definitions(bench_simbody PRIVATE SPRUNG_SOURCE_DIR="${SPRUNG_SOURCE_DIR}")
  # About 4 s (sprung dp5 1e-9 + Simbody RKM 1e-8, sampled at 20 kHz).
  add_test(NAME simbody_crosscheck COMMAND bench_simbody --check)
  set_tests_properties(simbody_crosscheck PROPERTIES LABELS fast TIMEOUT 300)
endif()
