add_executable(test_joint_sil sil_config_test.cpp sil_scenario_test.cpp sil_param_store_test.cpp)
target_link_libraries(test_joint_sil PRIVATE tjc_sil GTest::gtest_main tjc_warnings)
target_compile_definitions(test_joint_sil PRIVATE
  TJC_CONFIG_DIR="${PROJECT_SOURCE_DIR}/tools/joint_sil/configs")
gtest_discover_tests(test_joint_sil TEST_PREFIX "joint_sil." PROPERTIES LABELS sil)

add_executable(test_tool_common tool_common_test.cpp)
target_link_libraries(test_tool_common PRIVATE tjc_tool_common GTest::gtest_main tjc_warnings)
gtest_discover_tests(test_tool_common TEST_PREFIX "tool_common." PROPERTIES LABELS "tools;cli")

# The command-line tool itself: help, a bad config and the plot.
add_test(NAME joint_sil.cli_help COMMAND joint_sil --help)
set_tests_properties(joint_sil.cli_help PROPERTIES LABELS sil
  PASS_REGULAR_EXPRESSION "--scenario.*--controller.*--csv.*--plot.*--summary-json.*--realtime.*--seed")
add_test(NAME joint_sil.cli_rejects_bad_config
  COMMAND joint_sil --config ${CMAKE_CURRENT_SOURCE_DIR}/data/typo.toml --quiet)
set_tests_properties(joint_sil.cli_rejects_bad_config PROPERTIES LABELS sil WILL_FAIL ON)
add_test(NAME joint_sil.cli_rejects_bad_config_message
  COMMAND joint_sil --config ${CMAKE_CURRENT_SOURCE_DIR}/data/typo.toml --quiet)
set_tests_properties(joint_sil.cli_rejects_bad_config_message PROPERTIES LABELS sil
  PASS_REGULAR_EXPRESSION "typo.toml:3: unknown key 'plant.link_mas_kg'")
add_test(NAME joint_sil.cli_paper_plot_and_json
  COMMAND ${CMAKE_COMMAND}
    -DSIL=$<TARGET_FILE:joint_sil> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cli_out
    -P ${CMAKE_CURRENT_SOURCE_DIR}/check_cli_outputs.cmake)
set_tests_properties(joint_sil.cli_paper_plot_and_json PROPERTIES LABELS sil)
