# The parameter store: record format, the simulated flash's rules, load/save, corruption,
# migration, and the exhaustive power-loss test (every step of every save, every cut effect).
add_executable(test_storage
  record_format_test.cpp
  sim_flash_test.cpp
  param_store_test.cpp
  power_loss_test.cpp)
target_link_libraries(test_storage PRIVATE tjc_storage tjc_sim_hal tjc_protocol GTest::gtest_main
                                           tjc_warnings)
gtest_discover_tests(test_storage TEST_PREFIX "storage." PROPERTIES LABELS storage)
