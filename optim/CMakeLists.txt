# sprung_optim: optimisation problem layer (problem concept, Ipopt and NLopt
# adapters, checkpoint/resume, Pareto tools). Ipopt, NLopt and TBB are private.
# The CGAL envelope/gap code (sprung_geometry) is defined in geometry.cmake,
# owned by the geometry work; it is included below when present.

pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# Two configs are called NLopt on Debian (C and C++ libraries); either one
# provides the C library, which is all we use (nlopt.h).
find_package(NLopt CONFIG REQUIRED)
if(TARGET NLopt::nlopt)
  set(SPRUNG_NLOPT_TARGET NLopt::nlopt)
elseif(TARGET NLopt::nlopt_cxx)
  set(SPRUNG_NLOPT_TARGET NLopt::nlopt_cxx)
else()
  message(FATAL_ERROR "NLopt config found but neither NLopt::nlopt nor NLopt::nlopt_cxx is defined")
endif()

file(GLOB SPRUNG_OPTIM_SOURCES CONFIGURE_DEPENDS
     "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp"
     "${CMAKE_CURRENT_SOURCE_DIR}/src/problem/*.cpp")
add_library(sprung_optim STATIC ${SPRUNG_OPTIM_SOURCES})
target_include_directories(sprung_optim PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                        PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(sprung_optim
  PUBLIC sprung_engine
  PRIVATE PkgConfig::IPOPT ${SPRUNG_NLOPT_TARGET} TBB::tbb nlohmann_json::nlohmann_json
          sprung_warnings)
set_target_properties(sprung_optim PROPERTIES POSITION_INDEPENDENT_CODE ON)

# SPRUNG_WITH_GEOMETRY=OFF skips the geometry part (e.g. to build the
# optimisation layer alone while geometry sources are being written).
option(SPRUNG_WITH_GEOMETRY "Build sprung_geometry (CGAL envelope/gap) from optim/geometry.cmake" ON)
if(SPRUNG_WITH_GEOMETRY AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/geometry.cmake)
  include(${CMAKE_CURRENT_SOURCE_DIR}/geometry.cmake)
endif()
