add_executable(test_commission identify_test.cpp loop_model_test.cpp raw_stream_test.cpp tune_test.cpp)
target_link_libraries(test_commission PRIVATE tjc_commission GTest::gtest_main tjc_warnings)
gtest_discover_tests(test_commission TEST_PREFIX "commission." PROPERTIES LABELS "commission;tools")

# The command line: refusals and a bad model say why and write nothing.
# Over the bus (--sil --over-bus: the CAN flow on the in-process bus) and from a recorded log.
add_executable(test_commission_cli identify_cli_test.cpp)
target_compile_definitions(test_commission_cli PRIVATE JOINTCTL="$<TARGET_FILE:jointctl>")
target_include_directories(test_commission_cli PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(test_commission_cli PRIVATE GTest::gtest_main tjc_warnings)
add_dependencies(test_commission_cli jointctl)
gtest_discover_tests(test_commission_cli TEST_PREFIX "commission.cli."
                     PROPERTIES LABELS "commission;cli;sil")
add_test(NAME commission.cli_from_log_not_a_log
  COMMAND jointctl identify --from-log ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_model.toml
          --report ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(commission.cli_from_log_not_a_log PROPERTIES LABELS "commission;cli"
  PASS_REGULAR_EXPRESSION "bad_model.toml:1: .*no raw ticks of node 1")
# A report that would replace its input is refused before anything runs.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/replace/model.toml "(0.0) vcan0 123#00\n")
add_test(NAME commission.cli_report_would_replace_the_log
  COMMAND jointctl identify --from-log ${CMAKE_CURRENT_BINARY_DIR}/replace/model.toml
          --report ${CMAKE_CURRENT_BINARY_DIR}/replace)
set_tests_properties(commission.cli_report_would_replace_the_log PROPERTIES
  LABELS "commission;cli" PASS_REGULAR_EXPRESSION "is the input .*model.toml: refusing")
add_test(NAME commission.cli_from_log_not_a_free_run
  COMMAND jointctl identify --link free --from-log ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_model.toml
          --report ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(commission.cli_from_log_not_a_free_run PROPERTIES LABELS "commission;cli"
  PASS_REGULAR_EXPRESSION "--from-log fits a locked run's log")
add_test(NAME commission.cli_free_file_refused
  COMMAND jointctl identify --free ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_model.toml
          --from-log ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_model.toml --report ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(commission.cli_free_file_refused PROPERTIES LABELS "commission;cli"
  PASS_REGULAR_EXPRESSION "--free: .*bad_model.toml: no \\[free\\] table")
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

# Over vcan in the VM (label vm): identify, --from-log, commission, calibrate against joint_sil
# --can, and their refusals. The TIMEOUT is ~3x a run at TJC_VM_SLOWDOWN=5 (277 s; 65-72 s
# without).
if(TARGET tjc::socketcan AND TARGET joint_sil)
  tjc_add_vm_test(NAME commission_vcan SCRIPT vm_commission.sh PROGRAMS joint_sil jointctl
                  FILES ${PROJECT_SOURCE_DIR}/tests/bus_tools/bus_lib.sh=/test/bus_lib.sh
                        ${PROJECT_SOURCE_DIR}/tests/bus_tools/vm_joint.toml=/test/vm_joint.toml
                        ${CMAKE_CURRENT_SOURCE_DIR}/data/plant_n80.toml=/test/plant_n80.toml
                        ${CMAKE_CURRENT_SOURCE_DIR}/data/plant_offset.toml=/test/plant_offset.toml
                        ${CMAKE_CURRENT_SOURCE_DIR}/data/plant_inverted.toml=/test/plant_inverted.toml
                  TIMEOUT 900 LABELS commission)
endif()
