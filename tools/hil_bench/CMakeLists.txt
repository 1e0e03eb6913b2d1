# hil_bench: one scenario runner for the in-process SIL, joint_sil over SocketCAN and a real board
# (docs/HIL_BENCH.md). The library holds the scenario parser, runner, checks and reports for tests.
find_package(CLI11 REQUIRED)
add_library(tjc_hil_bench STATIC scenario.cpp runner.cpp checks.cpp report.cpp)
target_include_directories(tjc_hil_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# tjc_joint_transports: the transports, and TJC_HAVE_SOCKETCAN where SocketCAN is built.
target_link_libraries(tjc_hil_bench PUBLIC tjc_joint_transports PRIVATE tjc_warnings)

# The commit the reports name, refreshed at every build (build_info.cmake rewrites the header only
# when it changes).
set(tjc_hil_bench_info ${CMAKE_CURRENT_BINARY_DIR}/generated/hil_bench_build_info.hpp)
add_custom_target(hil_bench_build_info
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${tjc_hil_bench_info}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_info.cmake
  BYPRODUCTS ${tjc_hil_bench_info}
  COMMENT "hil_bench: the source commit"
  VERBATIM)

add_executable(hil_bench main.cpp)
add_dependencies(hil_bench hil_bench_build_info)
target_include_directories(hil_bench PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(hil_bench PRIVATE tjc_hil_bench tjc_can_log CLI11::CLI11 tjc_warnings)
# Plots with Debian's matplotlib (the interpreter CMake finds may be another one).
target_compile_definitions(hil_bench PRIVATE
  TJC_PYTHON="/usr/bin/python3"
  TJC_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_run.py")
