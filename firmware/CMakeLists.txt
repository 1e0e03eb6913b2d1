# The firmware subset: everything here also builds with arm-none-eabi-g++ -fno-exceptions -fno-rtti.
add_subdirectory(control)
foreach(part protocol storage boot app targets)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
