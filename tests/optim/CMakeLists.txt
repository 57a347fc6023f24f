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

# SIGKILL at random points during an optimisation, then resume (issue 9).
add_executable(optim_kill_driver kill_driver_main.cpp)
target_link_libraries(optim_kill_driver PRIVATE sprung_optim sprung_engine sprung_warnings)
sprung_add_test(NAME optim_kill_tests SOURCES test_kill_resume.cpp LIBS sprung_optim)
target_compile_definitions(optim_kill_tests PRIVATE SPRUNG_KILL_DRIVER="$<TARGET_FILE:optim_kill_driver>")
add_dependencies(optim_kill_tests optim_kill_driver)

# Parametric shell: size, gradients and the smooth gap against the exact mesh gap.
if(TARGET sprung_geometry)
  file(GLOB SPRUNG_SHELL_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_shell*.cpp")
  sprung_add_test(NAME shell_tests SOURCES ${SPRUNG_SHELL_TEST_SOURCES} LIBS sprung_geometry)
endif()
