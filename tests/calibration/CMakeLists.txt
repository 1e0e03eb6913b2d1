# jointctl calibrate's arithmetic (tools/commission/calibration.*): rest, zeros, directions.
add_executable(test_calibration calibration_test.cpp)
target_link_libraries(test_calibration PRIVATE tjc_calibration GTest::gtest_main tjc_warnings)
gtest_discover_tests(test_calibration TEST_PREFIX "calibration." PROPERTIES LABELS "tools")
