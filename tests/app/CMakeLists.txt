add_executable(test_app joint_test.cpp spsc_queue_test.cpp)
target_link_libraries(test_app PRIVATE tjc_app GTest::gtest_main tjc_warnings)
gtest_discover_tests(test_app TEST_PREFIX "app." PROPERTIES LABELS app)
