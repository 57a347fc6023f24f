# Tests of sprung_doe. The XLSX reader tests write workbooks with libxlsxwriter.
sprung_add_test(NAME doe_tests
  SOURCES test_factors.cpp test_samplers.cpp test_sensitivity.cpp
          test_runner.cpp test_design.cpp
  LIBS sprung_doe PkgConfig::XLSXWRITER
  LABELS fast)

# MPI: a sweep of an analytic function under mpirun -np 2, compared with the
# serial table.
if(MPI_C_FOUND AND TARGET sprung_doe)
  add_executable(doe_mpi_check mpi_runner_main.cpp)
  target_link_libraries(doe_mpi_check PRIVATE sprung_doe MPI::MPI_C sprung_warnings)
  target_compile_definitions(doe_mpi_check PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
  if(MPIEXEC_EXECUTABLE)
    add_test(NAME doe_mpi_np2
             COMMAND ${MPIEXEC_EXECUTABLE} -np 2 --allow-run-as-root --oversubscribe
                     $<TARGET_FILE:doe_mpi_check> "${CMAKE_CURRENT_BINARY_DIR}/mpi_np2")
    set_tests_properties(doe_mpi_np2 PROPERTIES LABELS "fast" TIMEOUT 120)
    if(SPRUNG_SANITIZE)
      # OpenMPI's dlopen'ed MCA components leak at MPI_Finalize (frames in
      # libmpi and "<unknown module>", none in sprung): leak checking off for
      # this one test; address and UB errors are still fatal.
      set_tests_properties(doe_mpi_np2 PROPERTIES ENVIRONMENT
        "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
    endif()
  endif()
endif()
