# sprung_validate: measurement import, signal processing, spectra, metrics,
# alignment, residual localisation, noise estimation and a test-bench emulator.
# Depends on sprung_engine only (errors.h, csv.h, atomic_file.h, Eigen).
file(GLOB_RECURSE SPRUNG_VALIDATE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(sprung_validate STATIC ${SPRUNG_VALIDATE_SOURCES})
target_include_directories(sprung_validate PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                           PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(sprung_validate PUBLIC sprung_engine PRIVATE sprung_warnings)
set_target_properties(sprung_validate PROPERTIES POSITION_INDEPENDENT_CODE ON)
