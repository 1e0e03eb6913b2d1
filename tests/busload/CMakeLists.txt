add_executable(test_busload bus_load_test.cpp)
target_link_libraries(test_busload PRIVATE tjc_busload GTest::gtest_main tjc_warnings)
gtest_discover_tests(test_busload TEST_PREFIX "busload." PROPERTIES LABELS busload)

# The command-line tool: the FD target configuration, the classic one, help and bad arguments.
add_test(NAME busload.cli_fd_six_joints
  COMMAND busload --joints 6 --fd --data-bitrate 5000000)
set_tests_properties(busload.cli_fd_six_joints PROPERTIES LABELS busload
  PASS_REGULAR_EXPRESSION "total: 7680 frames/s, 496584\\.0 us/s, 49\\.658 % of the bus\n.*target CAN FD 1/5 Mbit/s, 6 joints: [^\n]*: 45\\.460 % <= 50 %: PASS")
add_test(NAME busload.cli_classic_one_joint COMMAND busload)
set_tests_properties(busload.cli_classic_one_joint PROPERTIES LABELS busload
  PASS_REGULAR_EXPRESSION "total: 2130 frames/s, 275750\\.0 us/s, 27\\.575 % of the bus\n.*target classic 1 Mbit/s, per joint: [^\n]*: 15\\.875 % <= 16 %: PASS")
add_test(NAME busload.cli_help COMMAND busload --help)
set_tests_properties(busload.cli_help PROPERTIES LABELS busload
  PASS_REGULAR_EXPRESSION "--joints.*--fd.*--bitrate.*--data-bitrate.*--rate.*--only-fast.*--json")
add_test(NAME busload.cli_rejects_unknown_message COMMAND busload --rate telemetry_fats=500)
set_tests_properties(busload.cli_rejects_unknown_message PROPERTIES LABELS busload
  WILL_FAIL ON)
