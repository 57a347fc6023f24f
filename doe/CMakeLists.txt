# sprung_doe: factors and factor sheets, samplers, sensitivity analysis and the
# sweep runner (threads, resumable streaming table, shards, MPI).
# Generic over the simulator: the runner takes an evaluation callback.
add_library(sprung_doe STATIC
  src/delimited_line.cpp
  src/sheet_reader.cpp
  src/xlsx_reader.cpp
  src/factors.cpp
  src/shortest_number.cpp
  src/sobol.cpp
  src/samplers.cpp
  src/design.cpp
  src/sensitivity.cpp
  src/results_table.cpp
  src/runner.cpp
  src/runner_mpi.cpp)
target_include_directories(sprung_doe PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                      PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
# sprung_engine only for errors.h, atomic_file.h and units.h (ParseUnit).
target_link_libraries(sprung_doe
  PUBLIC sprung_engine
  PRIVATE TBB::tbb libzip::zip pugixml::pugixml Threads::Threads sprung_warnings)
set_target_properties(sprung_doe PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(MPI_C_FOUND)
  target_link_libraries(sprung_doe PRIVATE MPI::MPI_C)
  # C API only from C++ (no OpenMPI/MPICH C++ bindings, which need libmpi_cxx).
  target_compile_definitions(sprung_doe PRIVATE SPRUNG_HAVE_MPI OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
endif()
