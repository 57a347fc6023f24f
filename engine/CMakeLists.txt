# sprung_engine: the simulator library. Depends on Eigen, SUNDIALS and the
# case-file parser (toml++) only.
file(GLOB_RECURSE SPRUNG_ENGINE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(sprung_engine STATIC ${SPRUNG_ENGINE_SOURCES})
target_include_directories(sprung_engine PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                         PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(sprung_engine
  PUBLIC Eigen3::Eigen
  PRIVATE tomlplusplus::tomlplusplus SUNDIALS::cvodes_shared SUNDIALS::arkode_shared
          SUNDIALS::nvecserial_shared SUNDIALS::sunlinsoldense_shared
          SUNDIALS::sunmatrixdense_shared sprung_warnings)
set_target_properties(sprung_engine PROPERTIES POSITION_INDEPENDENT_CODE ON)
