# What the repository ships for users without a build: the DBC files (dbc/) and a sample log
# (samples/). The DBCs are the generator's output committed; a test fails while they are stale.
set(tjc_shipped_dbc ${PROJECT_SOURCE_DIR}/dbc/joint_protocol.dbc)
set(tjc_shipped_dbc_fd ${PROJECT_SOURCE_DIR}/dbc/joint_protocol_fd.dbc)
set(tjc_sample_log ${PROJECT_SOURCE_DIR}/samples/sil_torque_step.log)

# Refresh dbc/ from the spec: cmake --build build/host --target dbc_update
add_custom_target(dbc_update
  COMMAND ${CMAKE_COMMAND} -E copy ${TJC_PROTOCOL_DBC} ${tjc_shipped_dbc}
  COMMAND ${CMAKE_COMMAND} -E copy ${TJC_PROTOCOL_DBC_FD} ${tjc_shipped_dbc_fd}
  DEPENDS tjc_protocol_generate
  COMMENT "Copying the generated DBC files to dbc/"
  VERBATIM)

add_test(NAME shipped.dbc_current
  COMMAND ${Python3_EXECUTABLE} -B ${CMAKE_CURRENT_SOURCE_DIR}/shipped_test.py dbc
    --generated ${TJC_PROTOCOL_DBC} ${TJC_PROTOCOL_DBC_FD}
    --shipped ${tjc_shipped_dbc} ${tjc_shipped_dbc_fd})
set_tests_properties(shipped.dbc_current PROPERTIES LABELS shipped TIMEOUT 60)

# The commands docs/CAN_REPLAY.md gives for Debian's canmatrix (python3-canmatrix has no
# canconvert script: `python3 -m canmatrix.cli.convert` is the same program). Debian's
# /usr/bin/python3 has it; skipped without it.
add_test(NAME shipped.dbc_canconvert
  COMMAND ${Python3_EXECUTABLE} -B ${CMAKE_CURRENT_SOURCE_DIR}/shipped_test.py canconvert
    --python /usr/bin/python3 --shipped ${tjc_shipped_dbc} ${tjc_shipped_dbc_fd}
    --work ${CMAKE_CURRENT_BINARY_DIR}/canconvert)
set_tests_properties(shipped.dbc_canconvert PROPERTIES LABELS shipped TIMEOUT 120
                     SKIP_RETURN_CODE 77)

# The sample log decodes without an error and `can_replay firmware` replays its raw ticks.
add_test(NAME shipped.sample_log
  COMMAND ${Python3_EXECUTABLE} -B ${CMAKE_CURRENT_SOURCE_DIR}/shipped_test.py sample
    --can-replay $<TARGET_FILE:can_replay> --log ${tjc_sample_log}
    --work ${CMAKE_CURRENT_BINARY_DIR}/sample)
set_tests_properties(shipped.sample_log PROPERTIES LABELS shipped TIMEOUT 120)

# Record the sample again (after a change of the protocol or of the SIL joint):
#   cmake --build build/host --target sample_log_update
add_custom_target(sample_log_update
  COMMAND $<TARGET_FILE:jointctl> --sil 1 --record ${tjc_sample_log} param raw_stream 1
          mode torque enable torque 1.5 --hold 0.4 --rate 500 disable
  DEPENDS jointctl
  COMMENT "Recording samples/sil_torque_step.log from a SIL session"
  VERBATIM)
