# HAL interfaces (concepts only: zero cost on target, easy to fake in tests).
add_library(tjc_hal_interface INTERFACE)
target_include_directories(tjc_hal_interface INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# Backends. Host-side ones (virtual bus, SocketCAN) are not part of the firmware image; the MCU
# drivers (stm32f4) build for the target and, against register fakes, on the host for tests.
set(hal_host_backends virtual_can socketcan)
set(hal_mcu_backends stm32f4)
set(hal_backends ${hal_mcu_backends})
if(NOT CMAKE_CROSSCOMPILING)
  list(APPEND hal_backends ${hal_host_backends})
endif()
foreach(backend IN LISTS hal_backends)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${backend}/CMakeLists.txt)
    add_subdirectory(${backend})
  endif()
endforeach()
