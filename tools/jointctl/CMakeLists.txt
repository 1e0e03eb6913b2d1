# jointctl: the host library's command-line face (docs/JOINTCTL.md).
find_package(CLI11 REQUIRED)
add_executable(jointctl main.cpp)
target_include_directories(jointctl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(jointctl PRIVATE tjc_joint_client tjc_sil CLI11::CLI11 tjc_warnings)
if(TARGET tjc::socketcan)
  target_compile_definitions(jointctl PRIVATE TJC_HAVE_SOCKETCAN=1)
  target_link_libraries(jointctl PRIVATE tjc::socketcan)
endif()
