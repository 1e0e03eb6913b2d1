find_package(GTest REQUIRED)
include(GoogleTest)
include(${PROJECT_SOURCE_DIR}/cmake/VmTest.cmake)  # tjc_add_vm_test: SocketCAN tests in a VM

# One test executable per layer or tool; each folder registers its own (every subfolder with a
# CMakeLists.txt, so a new part needs no edit here).
file(GLOB test_parts LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT test_parts)
foreach(part IN LISTS test_parts)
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
