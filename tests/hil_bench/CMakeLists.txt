add_executable(test_hil_bench scenario_test.cpp checks_test.cpp runner_test.cpp)
target_link_libraries(test_hil_bench PRIVATE tjc_hil_bench GTest::gtest_main tjc_warnings)
target_compile_definitions(test_hil_bench PRIVATE
  TJC_SCENARIOS="${PROJECT_SOURCE_DIR}/tools/hil_bench/scenarios")
gtest_discover_tests(test_hil_bench TEST_PREFIX "hil_bench." PROPERTIES LABELS "tools;sil")

# The shipped suite, in-process: every scenario must pass on the SIL.
file(GLOB shipped_scenarios CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/hil_bench/scenarios/*.toml)
add_test(NAME hil_bench.shipped_suite_sil
  COMMAND hil_bench --target sil --quiet --junit ${CMAKE_CURRENT_BINARY_DIR}/suite.xml
          --report ${CMAKE_CURRENT_BINARY_DIR}/suite ${shipped_scenarios})
set_tests_properties(hil_bench.shipped_suite_sil PROPERTIES LABELS "tools;sil" TIMEOUT 300)

# The command line and the reports as a CI keeps them: JUnit on an unreachable target, -q's one
# line, what a report records (tests/hil_bench/cli_test.py).
add_test(NAME hil_bench.cli_reports
  COMMAND ${Python3_EXECUTABLE} -B ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.py
    --hil-bench $<TARGET_FILE:hil_bench> --scenarios ${PROJECT_SOURCE_DIR}/tools/hil_bench/scenarios
    --work ${CMAKE_CURRENT_BINARY_DIR}/cli)
set_tests_properties(hil_bench.cli_reports PROPERTIES LABELS "tools;sil" TIMEOUT 180)
