find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)

# Commissioning math (identification fits, loop design, SIL verification): a host library that
# jointctl, hil_bench and the benchmark share. Nothing here runs in the tick.
add_library(tjc_commission STATIC
  src/experiment.cpp src/identify.cpp src/loop_model.cpp src/tune.cpp src/commission.cpp src/report.cpp
  src/raw_stream.cpp)
target_include_directories(tjc_commission PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tjc_commission PUBLIC tjc_sil tjc_tool_common Eigen3::Eigen
                      tomlplusplus::tomlplusplus PRIVATE tjc_warnings)
