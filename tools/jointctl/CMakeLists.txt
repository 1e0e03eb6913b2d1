# jointctl: the host library's command-line face (docs/JOINTCTL.md).
find_package(CLI11 REQUIRED)
add_executable(jointctl main.cpp cmd_params_toml.cpp cmd_dashboard.cpp cmd_calibrate.cpp
                        cmd_commission.cpp cmd_identify.cpp cmd_update.cpp)
target_include_directories(jointctl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# tjc_joint_transports: the SIL and SocketCAN transports and the candump-format recorder of
# `record` and `--record`.
target_link_libraries(jointctl PRIVATE tjc_joint_transports tjc_dashboard tjc_calibration
                      tjc_commission tjc_update CLI11::CLI11 tjc_warnings)
# The identification report's plots (cmd_identify.cpp): one plotter process, spawned with an argv.
target_compile_definitions(jointctl PRIVATE
  TJC_IDENTIFY_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/tools/plot/plot_identify.py")
