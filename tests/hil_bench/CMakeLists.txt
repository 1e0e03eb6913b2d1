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
# --plant: a joint softer than the firmware's model trips deflection_mismatch; told its stiffness
# (--sil-config's [model]), the same scenario passes.
set(soft_data ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(locked_step ${PROJECT_SOURCE_DIR}/tools/hil_bench/scenarios/torque-step-locked.toml)
add_test(NAME hil_bench.plant_apart_trips_the_default_model
  COMMAND hil_bench --target sil --plant ${soft_data}/soft_plant.toml ${locked_step})
set_tests_properties(hil_bench.plant_apart_trips_the_default_model PROPERTIES LABELS "tools;sil"
  PASS_REGULAR_EXPRESSION "unexpected fault: deflection_mismatch" TIMEOUT 120)
add_test(NAME hil_bench.plant_apart_passes_with_its_model
  COMMAND hil_bench --target sil --quiet --plant ${soft_data}/soft_plant.toml
          --sil-config ${soft_data}/soft_model.toml ${locked_step})
set_tests_properties(hil_bench.plant_apart_passes_with_its_model PROPERTIES LABELS "tools;sil"
  TIMEOUT 120)
