# Every host tool against hostile command lines (issue 19): NaN/inf/huge/negative numbers,
# unwritable outputs, the output equal to the input, quotes and $(...) in paths, FIFOs,
# directories and /dev/zero as inputs, Ctrl-C inside a gap of `can_replay play`. Each case:
# no crash, done in time, a non-zero exit naming the option or file, inputs unchanged.
# /usr/bin/python3: the plot cases need Debian's matplotlib (the interpreter CMake finds may
# be another one).
set(tjc_cli_tools joint_sil jointctl can_replay hil_bench busload)
if(TARGET canif)
  list(APPEND tjc_cli_tools canif)
endif()
set(tjc_cli_bin_dirs "")
foreach(tool IN LISTS tjc_cli_tools)
  list(APPEND tjc_cli_bin_dirs --bin-dir $<TARGET_FILE_DIR:${tool}>)
endforeach()
set(tjc_cli_sanitized "")
if(TJC_SANITIZE)
  set(tjc_cli_sanitized --sanitized)  # ASan cannot start under an address-space limit
endif()
add_test(NAME cli.hostile_arguments
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/hostile_cli.py ${tjc_cli_bin_dirs}
          ${tjc_cli_sanitized}
          --scenario ${PROJECT_SOURCE_DIR}/tests/bus_tools/bench_smoke.toml
          --config ${PROJECT_SOURCE_DIR}/tools/joint_sil/configs/default.toml)
set_tests_properties(cli.hostile_arguments PROPERTIES LABELS "cli;tools" TIMEOUT 600)
