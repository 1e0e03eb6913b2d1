add_executable(test_commission identify_test.cpp loop_model_test.cpp tune_test.cpp)
target_link_libraries(test_commission PRIVATE tjc_commission GTest::gtest_main tjc_warnings)
gtest_discover_tests(test_commission TEST_PREFIX "commission." PROPERTIES LABELS "commission;tools")

# The command line: refusals and a bad model say why and write nothing.
add_test(NAME commission.cli_commission_over_can_refused
  COMMAND jointctl --can vcan0 commission --report ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(commission.cli_commission_over_can_refused PROPERTIES LABELS "commission;cli"
  PASS_REGULAR_EXPRESSION "in-process SIL \\(--sil 1\\) only")
add_test(NAME commission.cli_tune_rejects_bad_model
  COMMAND jointctl tune --model ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_model.toml --dry-run)
set_tests_properties(commission.cli_tune_rejects_bad_model PROPERTIES LABELS "commission;cli"
  PASS_REGULAR_EXPRESSION "bad_model.toml: model.period_s|model\\.[a-z_]+\\.value")
add_test(NAME commission.cli_tune_bad_bandwidth
  COMMAND jointctl tune --model ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_model.toml --bandwidth nan)
set_tests_properties(commission.cli_tune_bad_bandwidth PROPERTIES LABELS "commission;cli"
  WILL_FAIL ON)
add_test(NAME commission.cli_commission_report_dir_missing
  COMMAND jointctl --sil 1 commission --report ${CMAKE_CURRENT_BINARY_DIR}/does-not-exist)
set_tests_properties(commission.cli_commission_report_dir_missing PROPERTIES
  LABELS "commission;cli" PASS_REGULAR_EXPRESSION "not a directory")
