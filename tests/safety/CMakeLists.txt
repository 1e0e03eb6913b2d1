# Fault detection in the SIL (each fault injected: latency, reaction, torque bound, CAN report),
# no false positives over the SIL scenarios, the fault table against docs/SAFETY.md, and the
# parameter persistence on the simulated flash.
add_executable(test_safety fault_injection_test.cpp false_positive_test.cpp fault_table_test.cpp
               param_persistence_test.cpp model_parameters_test.cpp)
target_link_libraries(test_safety PRIVATE tjc_sil tjc_storage GTest::gtest_main tjc_warnings)
target_compile_definitions(test_safety PRIVATE
  TJC_SAFETY_MD="${PROJECT_SOURCE_DIR}/docs/SAFETY.md")
gtest_discover_tests(test_safety TEST_PREFIX "safety." PROPERTIES LABELS "safety;sil")
