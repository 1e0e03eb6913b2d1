add_executable(test_commission identify_test.cpp loop_model_test.cpp tune_test.cpp)
target_link_libraries(test_commission PRIVATE tjc_commission GTest::gtest_main tjc_warnings)
gtest_discover_tests(test_commission TEST_PREFIX "commission." PROPERTIES LABELS "commission;tools")
