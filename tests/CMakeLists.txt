find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per layer; each folder registers its own.
foreach(part control protocol hal sim_hal app tools busload)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

# The firmware subset must keep compiling for the MCU: build it with the cross toolchain.
find_program(TJC_ARM_GXX arm-none-eabi-g++)
if(TJC_ARM_GXX)
  add_test(NAME firmware_cross_build_m4f
    COMMAND ${CMAKE_COMMAND} --workflow --preset cross-m4f
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(firmware_cross_build_m4f PROPERTIES LABELS cross TIMEOUT 600)
endif()
