# The live dashboard (docs/DASHBOARD.md): an HTTP server with server-sent events (Debian's
# cpp-httplib) and the page it serves (assets/, drawn with uPlot from npm: package-lock.json here,
# installed into node_modules/ by scripts/bootstrap.sh).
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
set(TJC_UPLOT_DIR ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/uplot/dist
    CACHE PATH "uPlot's dist/ that the dashboard serves (npm: tools/dashboard/package-lock.json)")
set(uplot_files ${TJC_UPLOT_DIR}/uPlot.iife.min.js ${TJC_UPLOT_DIR}/uPlot.min.css)
foreach(f IN LISTS uplot_files)
  if(NOT EXISTS ${f})
    message(FATAL_ERROR "${f} missing: run scripts/bootstrap.sh (npm ci in tools/dashboard)")
  endif()
endforeach()
file(GLOB dashboard_assets CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/assets/*)
list(APPEND dashboard_assets ${uplot_files})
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
  TJC_DASHBOARD_BUILD_ASSETS="${TJC_DASHBOARD_ASSETS_DIR}")
install(DIRECTORY assets/ DESTINATION share/tjc/dashboard)
install(FILES ${uplot_files} DESTINATION share/tjc/dashboard)
