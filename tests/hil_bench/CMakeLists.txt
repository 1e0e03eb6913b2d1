add_executable(test_hil_bench scenario_test.cpp checks_test.cpp runner_test.cpp)
target_link_libraries(test_hil_bench PRIVATE tjc_hil_bench GTest::gtest_main tjc_warnings)
target_compile_definitions(test_hil_bench PRIVATE
  TJC_SCENARIOS="${PROJECT_SOURCE_DIR}/tools/hil_bench/scenarios")
gtest_discover_tests(test_hil_bench TEST_PREFIX "hil_bench." PROPERTIES LABELS "tools;sil")

