# Host tools. Each folder is one program (and its library, where tests need its parts). Libraries
# other tools use come first; then every other subfolder with a CMakeLists.txt.
set(tools_first common joint_sil joint_client)
include(commission/calibration.cmake)
file(GLOB tool_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT tool_dirs)
list(REMOVE_ITEM tool_dirs ${tools_first})
foreach(tool IN LISTS tools_first tool_dirs)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tool}/CMakeLists.txt)
    add_subdirectory(${tool})
  endif()
endforeach()
