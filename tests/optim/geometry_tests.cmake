# Tests of sprung::geometry (meshes, gap, envelope, mesh generator).
sprung_add_test(NAME geometry_tests
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_geometry_mesh.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/test_geometry_gap.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/test_geometry_envelope.cpp
  LIBS sprung_geometry TBB::tbb
  LABELS fast)
