# Tests of the optim module. The geometry tests are registered by
# geometry_tests.cmake (owned by the geometry work) when present.
file(GLOB SPRUNG_OPTIM_TEST_SOURCES CONFIGURE_DEPENDS
     "${CMAKE_CURRENT_SOURCE_DIR}/test_problem*.cpp"
     "${CMAKE_CURRENT_SOURCE_DIR}/test_ipopt*.cpp"
     "${CMAKE_CURRENT_SOURCE_DIR}/test_nlopt*.cpp"
     "${CMAKE_CURRENT_SOURCE_DIR}/test_pareto*.cpp"
     "${CMAKE_CURRENT_SOURCE_DIR}/test_checkpoint*.cpp")
if(SPRUNG_OPTIM_TEST_SOURCES)
  sprung_add_test(NAME optim_tests SOURCES ${SPRUNG_OPTIM_TEST_SOURCES} LIBS sprung_optim)
endif()

if(SPRUNG_WITH_GEOMETRY AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/geometry_tests.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/geometry_tests.cmake)
endif()
