# What every host tool shares for hostile input (docs/JOINTCTL.md, "Exit status"): the exit
# codes, checked output files, input-file and number checks, helpers spawned with an argv.
find_package(CLI11 REQUIRED)
add_library(tjc_tool_common STATIC src/files.cpp src/numbers.cpp src/spawn.cpp)
target_include_directories(tjc_tool_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tjc_tool_common PUBLIC CLI11::CLI11 PRIVATE tjc_warnings)
