# jointctl calibrate's arithmetic (tools/jointctl/cmd_calibrate.cpp), a library of its own so that
# tests/commission can test it. Included from tools/CMakeLists.txt: the rest of tools/commission
# (identify, tune, commission) has its own CMakeLists.txt.
add_library(tjc_calibration STATIC ${CMAKE_CURRENT_LIST_DIR}/calibration.cpp)
target_include_directories(tjc_calibration PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_compile_features(tjc_calibration PUBLIC cxx_std_20)
target_link_libraries(tjc_calibration PRIVATE tjc_warnings)
