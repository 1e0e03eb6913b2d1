# The host library that speaks the joint protocol (jointctl, hil_bench and tests use it).
add_library(tjc_joint_client STATIC joint_client.cpp)
target_include_directories(tjc_joint_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tjc_joint_client PUBLIC tjc_protocol tjc_hal_interface PRIVATE tjc_app tjc_warnings)
