# The host side of a firmware update over CAN (issue 20): the updater jointctl update runs, over
# any client::HostBus (SocketCAN, the SIL bus, the tests' virtual bus).
add_library(tjc_update STATIC updater.cpp)
target_include_directories(tjc_update PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tjc_update PUBLIC tjc_boot tjc_joint_client tjc_protocol PRIVATE tjc_storage
                                        tjc_warnings)
