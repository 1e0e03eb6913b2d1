# What every host tool shares for hostile input (docs/JOINTCTL.md, "Exit status"): the exit
# codes, checked output files, input-file and number checks, helpers spawned with an argv.
find_package(CLI11 REQUIRED)
add_library(tjc_tool_common STATIC src/files.cpp src/numbers.cpp src/spawn.cpp
                                   src/shipped_files.cpp)
target_include_directories(tjc_tool_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tjc_tool_common PUBLIC CLI11::CLI11 PRIVATE tjc_warnings)
# Where an installed tool finds its plot scripts (cmake/Install.cmake), from its bin folder.
include(GNUInstallDirs)
file(RELATIVE_PATH tjc_plot_dir_from_bin /prefix/${CMAKE_INSTALL_BINDIR}
     /prefix/${CMAKE_INSTALL_DATADIR}/tjc/plot)
target_compile_definitions(tjc_tool_common PRIVATE TJC_SHIPPED_PLOT_DIR="${tjc_plot_dir_from_bin}")
