# HAL interfaces (concepts only: zero cost on target, easy to fake in tests).
add_library(tjc_hal_interface INTERFACE)
target_include_directories(tjc_hal_interface INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Host-side backends (not part of the firmware image).
if(NOT CMAKE_CROSSCOMPILING AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/virtual_can/CMakeLists.txt)
  add_subdirectory(virtual_can)
endif()
