add_executable(test_joint_client joint_client_test.cpp param_toml_test.cpp)
target_link_libraries(test_joint_client PRIVATE tjc_joint_client tjc_sil GTest::gtest_main tjc_warnings)
gtest_discover_tests(test_joint_client TEST_PREFIX "joint_client." PROPERTIES LABELS "tools;sil")
