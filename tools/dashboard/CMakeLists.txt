# The live dashboard (docs/DASHBOARD.md): an HTTP server with server-sent events (Debian's
# cpp-httplib) and the page it serves (assets/, drawn with Debian's libjs-chart.js at run time).
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Threads REQUIRED)
find_package(tomlplusplus REQUIRED)
add_library(tjc_dashboard STATIC dashboard_server.cpp)
target_include_directories(tjc_dashboard PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tjc_dashboard PUBLIC tjc_joint_client PRIVATE PkgConfig::HTTPLIB
                      tomlplusplus::tomlplusplus Threads::Threads tjc_warnings)

# The page's files: a copy in the build tree (what the build's jointctl serves) and in the install
# tree (share/tjc/dashboard, found next to an installed bin/jointctl).
set(TJC_DASHBOARD_ASSETS_DIR ${CMAKE_BINARY_DIR}/share/tjc/dashboard
    CACHE INTERNAL "the dashboard page's files in the build tree")
set(TJC_CHART_JS /usr/share/javascript/chart.js/chart.min.js
    CACHE FILEPATH "Chart.js that the dashboard serves (Debian package libjs-chart.js)")
file(GLOB dashboard_assets CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/assets/*)
set(copied)
foreach(asset IN LISTS dashboard_assets)
  get_filename_component(name ${asset} NAME)
  add_custom_command(OUTPUT ${TJC_DASHBOARD_ASSETS_DIR}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${asset}
                             ${TJC_DASHBOARD_ASSETS_DIR}/${name}
                     DEPENDS ${asset})
  list(APPEND copied ${TJC_DASHBOARD_ASSETS_DIR}/${name})
endforeach()
add_custom_target(tjc_dashboard_assets ALL DEPENDS ${copied})
add_dependencies(tjc_dashboard tjc_dashboard_assets)
target_compile_definitions(tjc_dashboard INTERFACE
  TJC_DASHBOARD_BUILD_ASSETS="${TJC_DASHBOARD_ASSETS_DIR}" TJC_CHART_JS="${TJC_CHART_JS}")
install(DIRECTORY assets/ DESTINATION share/tjc/dashboard)
