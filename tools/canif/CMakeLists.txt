# canif: bring-up of a SocketCAN interface (bit rate, sample point, restart-ms, up/down) through
# libsocketcan, and a report of its state and error counters. Host only.
if(NOT TARGET tjc_socketcan)
  return()
endif()
find_package(CLI11 REQUIRED)
add_executable(canif main.cpp)
target_link_libraries(canif PRIVATE tjc_socketcan tjc_tool_common CLI11::CLI11 tjc_warnings)
