add_executable(test_app joint_test.cpp spsc_queue_test.cpp can_endpoint_test.cpp
               bus_off_recovery_test.cpp param_store_flow_test.cpp)
target_link_libraries(test_app PRIVATE tjc_app tjc_virtual_can tjc_sim_hal GTest::gtest_main
                                       tjc_warnings)
gtest_discover_tests(test_app TEST_PREFIX "app." PROPERTIES LABELS app)
