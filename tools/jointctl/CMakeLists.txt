# jointctl: the host library's command-line face (docs/JOINTCTL.md).
find_package(CLI11 REQUIRED)
add_executable(jointctl main.cpp cmd_calibrate.cpp cmd_commission.cpp)
target_include_directories(jointctl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# tjc_can_log (tools/can_replay): the candump-format writer of `record` and `--record`.
target_link_libraries(jointctl PRIVATE tjc_joint_client tjc_sil tjc_can_log tjc_calibration
                      tjc_commission CLI11::CLI11 tjc_warnings)
if(TARGET tjc::socketcan)
  target_compile_definitions(jointctl PRIVATE TJC_HAVE_SOCKETCAN=1)
  target_link_libraries(jointctl PRIVATE tjc::socketcan)
endif()
