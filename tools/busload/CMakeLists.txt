find_package(CLI11 REQUIRED)

# The bus-load calculator: a library (tests use it) and the busload command-line tool.
add_library(tjc_busload STATIC bus_load.cpp)
target_include_directories(tjc_busload PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tjc_busload PUBLIC tjc_protocol PRIVATE tjc_hal_interface tjc_warnings)

add_executable(busload main.cpp)
target_link_libraries(busload PRIVATE tjc_busload tjc_tool_common CLI11::CLI11 tjc_warnings)
