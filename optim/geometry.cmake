# sprung_geometry: meshes, movement envelope and minimum gap (namespace
# sprung::geometry). CGAL is private and confined to two translation units
# (src/geometry/cgal_pmp.cpp, src/geometry/cgal_wrap.cpp); public headers hold
# plain Eigen/std types only.
find_package(CGAL CONFIG REQUIRED)

set(SPRUNG_GEOMETRY_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/mesh_io.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/mesh_check.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/distance.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/distance_field.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/gap.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/envelope.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/export.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/meshgen.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/shell_model.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/cgal_pmp.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/cgal_wrap.cpp)
add_library(sprung_geometry STATIC ${SPRUNG_GEOMETRY_SOURCES})
target_include_directories(sprung_geometry PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                           PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src/geometry")
target_link_libraries(sprung_geometry
  PUBLIC sprung_engine Eigen3::Eigen
  PRIVATE CGAL::CGAL TBB::tbb sprung_warnings)
set_target_properties(sprung_geometry PROPERTIES POSITION_INDEPENDENT_CODE ON)
# CGAL translation units: no extra warnings from CGAL's own headers.
set_source_files_properties(
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/cgal_pmp.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/cgal_wrap.cpp
  PROPERTIES COMPILE_OPTIONS "-Wno-pedantic")

add_executable(sprung_meshgen ${CMAKE_CURRENT_SOURCE_DIR}/src/geometry/meshgen_main.cpp)
target_link_libraries(sprung_meshgen PRIVATE sprung_geometry sprung_warnings)
