# sprung_validate: measurement import, signal processing, spectra, metrics,
# alignment, residual localisation, noise estimation, a test-bench emulator,
# the virtual bench and the fits of calibrate/diagnose (fit.h: a case simulated
# as the bench records it, Jacobian columns in parallel with TBB).
# Depends on sprung_engine only (case files, simulation, errors.h, csv.h, Eigen).
file(GLOB_RECURSE SPRUNG_VALIDATE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(sprung_validate STATIC ${SPRUNG_VALIDATE_SOURCES})
target_include_directories(sprung_validate PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                           PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(sprung_validate PUBLIC sprung_engine PRIVATE TBB::tbb sprung_warnings)
set_target_properties(sprung_validate PROPERTIES POSITION_INDEPENDENT_CODE ON)
