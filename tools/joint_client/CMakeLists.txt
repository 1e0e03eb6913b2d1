# The host library that speaks the joint protocol (jointctl, hil_bench, the Python package and
# tests use it).
find_package(tomlplusplus REQUIRED)
add_library(tjc_joint_client STATIC joint_client.cpp param_toml.cpp)
target_include_directories(tjc_joint_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tjc_joint_client PUBLIC tjc_protocol tjc_hal_interface
                      PRIVATE tjc_app tomlplusplus::tomlplusplus tjc_warnings)

# The transports the host library talks through (sil_transport.hpp, socketcan_transport.hpp) and
# the candump recorder (recording_bus.hpp): header-only, shared by jointctl and the Python module.
add_library(tjc_joint_transports INTERFACE)
target_link_libraries(tjc_joint_transports INTERFACE tjc_joint_client tjc_sil tjc_can_log)
if(TARGET tjc::socketcan)
  target_compile_definitions(tjc_joint_transports INTERFACE TJC_HAVE_SOCKETCAN=1)
  target_link_libraries(tjc_joint_transports INTERFACE tjc::socketcan)
endif()
