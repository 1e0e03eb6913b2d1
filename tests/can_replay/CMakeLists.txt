# Tests of tools/can_replay: the candump grammar, the streaming reader and writer, decoding
# through the protocol spec, replay timing on the virtual bus (GoogleTest); interoperability with
# the real can-utils (log2asc, asc2log) and python-can, and the can_replay command line (python3).
add_executable(test_can_replay
  candump_format_test.cpp
  log_io_test.cpp
  log_player_test.cpp
  signal_decode_test.cpp)
# tjc_app: the wide CSV's bit names are checked against the firmware's fault and status bits.
target_link_libraries(test_can_replay PRIVATE tjc_can_log tjc_app tjc::virtual_can tjc_warnings
                      GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_can_replay
  TEST_PREFIX "can_replay."
  DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS can_replay)

# Prints what tjc_can_log reads (one JSON object per frame) and writes a sample log, for the
# interop script to compare with python-can and can-utils.
add_executable(can_log_probe can_log_probe.cpp)
target_link_libraries(can_log_probe PRIVATE tjc_can_log tjc_warnings)

# python-can comes from Debian's python3-can: look for an interpreter that has it.
set(tjc_can_python "")
foreach(candidate ${Python3_EXECUTABLE} /usr/bin/python3)
  if(candidate AND tjc_can_python STREQUAL "")
    execute_process(COMMAND ${candidate} -c "import can" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
    if(rc EQUAL 0)
      set(tjc_can_python ${candidate})
    endif()
  endif()
endforeach()
if(tjc_can_python STREQUAL "")
  find_package(Python3 3.11 REQUIRED COMPONENTS Interpreter)
  set(tjc_can_python ${Python3_EXECUTABLE})  # the test reports python-can missing and skips
endif()
add_test(NAME can_replay.interop
  COMMAND ${tjc_can_python} -B ${CMAKE_CURRENT_SOURCE_DIR}/interop_test.py
    --probe $<TARGET_FILE:can_log_probe> --can-replay $<TARGET_FILE:can_replay>
    --work ${CMAKE_CURRENT_BINARY_DIR}/interop)
set_tests_properties(can_replay.interop PROPERTIES LABELS can_replay TIMEOUT 120 SKIP_RETURN_CODE 77)

# can_replay firmware: sessions recorded from JointClient over the SIL bus (tools/joint_client's
# SilTransport), replayed through the firmware's application; also runs the command line.
add_executable(test_can_firmware_replay firmware_replay_test.cpp)
target_link_libraries(test_can_firmware_replay PRIVATE tjc_can_firmware_replay tjc_joint_client tjc_sil
                      tjc_warnings GTest::gtest GTest::gtest_main)
target_compile_definitions(test_can_firmware_replay PRIVATE TJC_CAN_REPLAY_EXE="$<TARGET_FILE:can_replay>")
add_dependencies(test_can_firmware_replay can_replay)
gtest_discover_tests(test_can_firmware_replay
  TEST_PREFIX "can_replay."
  DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS can_replay TIMEOUT 300)

# decode --wide against the long format, both read back with python-can and the csv module.
add_test(NAME can_replay.wide_csv
  COMMAND ${tjc_can_python} -B ${CMAKE_CURRENT_SOURCE_DIR}/wide_csv_test.py
    --can-replay $<TARGET_FILE:can_replay> --work ${CMAKE_CURRENT_BINARY_DIR}/wide_csv)
set_tests_properties(can_replay.wide_csv PROPERTIES LABELS can_replay TIMEOUT 120
                     SKIP_RETURN_CODE 77)

# play's filters (--only-sent, --node, --message) and its SIL target, on the shipped sample log.
add_test(NAME can_replay.play_filters_and_sil
  COMMAND ${tjc_can_python} -B ${CMAKE_CURRENT_SOURCE_DIR}/play_test.py
    --can-replay $<TARGET_FILE:can_replay> --log ${PROJECT_SOURCE_DIR}/samples/sil_torque_step.log
    --work ${CMAKE_CURRENT_BINARY_DIR}/play)
set_tests_properties(can_replay.play_filters_and_sil PROPERTIES LABELS can_replay TIMEOUT 120)
