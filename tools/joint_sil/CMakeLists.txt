find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)

# The SIL's configuration, scenarios, runner and metrics: a library so tests can use them.
add_library(tjc_sil STATIC sil_config.cpp scenarios.cpp sil_runner.cpp metrics.cpp)
target_include_directories(tjc_sil PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tjc_sil PUBLIC tjc_app tjc_storage tjc_boot tjc_sim_hal tjc_virtual_can tomlplusplus::tomlplusplus
                      tjc_tool_common
                      PRIVATE tjc_warnings)

add_executable(joint_sil main.cpp)
target_link_libraries(joint_sil PRIVATE tjc_sil CLI11::CLI11 tjc_warnings)
target_compile_definitions(joint_sil PRIVATE
  TJC_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/tools/plot/plot_sil.py")

# --can: the SIL as joint boards on a SocketCAN interface.
if(TARGET tjc::socketcan)
  target_sources(joint_sil PRIVATE can_boards.cpp)
  target_compile_definitions(joint_sil PRIVATE TJC_HAVE_SOCKETCAN=1)
  target_link_libraries(joint_sil PRIVATE tjc::socketcan)
endif()
