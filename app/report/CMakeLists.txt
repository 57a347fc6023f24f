# sprung_report: plots (gnuplot -> SVG), self-contained HTML reports, CSV/XLSX
# tables, crash-safe streaming CSV and JSON output.
file(GLOB SPRUNG_REPORT_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(sprung_report STATIC ${SPRUNG_REPORT_SOURCES})
target_include_directories(sprung_report PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                                         PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
# nlohmann/json_fwd.hpp appears in json_output.h (header-only, hence PUBLIC).
target_link_libraries(sprung_report
  PUBLIC sprung_engine nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::XLSXWRITER Threads::Threads sprung_warnings)
set_target_properties(sprung_report PROPERTIES POSITION_INDEPENDENT_CODE ON)
