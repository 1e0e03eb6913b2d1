cmake_minimum_required(VERSION 3.25)
project(tjc
  VERSION 0.1.0
  DESCRIPTION "Torque-sensing robot joint controller: PD -> PI torque loop + disturbance observer"
  LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)  # -std=c++20, not gnu++20: bit-identical float results with the MCU
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(cmake/ProjectOptions.cmake)

# The firmware subset (HAL interfaces, control core, protocol, application) builds everywhere;
# host-only parts (simulator, tools, tests, benchmarks) only when not cross compiling.
add_subdirectory(hal)
add_subdirectory(firmware)

if(NOT CMAKE_CROSSCOMPILING)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim_hal/CMakeLists.txt)
    add_subdirectory(sim_hal)
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tools/CMakeLists.txt)
    add_subdirectory(tools)
  endif()
  include(cmake/Install.cmake)
  if(TJC_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
  if(TJC_BUILD_BENCHMARKS)
    add_subdirectory(bench)
  endif()
  if(TJC_BUILD_FUZZERS)
    enable_testing()
    add_subdirectory(fuzz)
  endif()
endif()
