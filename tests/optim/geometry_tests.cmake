# Tests of sprung::geometry (meshes, gap, envelope, mesh generator).
sprung_add_test(NAME geometry_tests
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_geometry_mesh.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/test_geometry_gap.cpp
          ${CMAKE_CURRENT_SOURCE_DIR}/test_geometry_envelope.cpp
  LIBS sprung_geometry TBB::tbb
  LABELS fast)

# The household case itself: simulated event and committed meshes, fast path
# against brute force (about 10 s).
sprung_add_test(NAME household_gap_tests
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_household_gap.cpp
  LIBS sprung_geometry sprung_engine
  LABELS slow)
