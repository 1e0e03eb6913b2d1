# Self-tests of the VM harness (cmake/VmTest.cmake): a failing script fails the test at its first
# failing command, and a guest that never finishes is killed and reported as "VM hung".
tjc_add_vm_test(NAME harness_fails SCRIPT selftest_fails.sh TIMEOUT 60)
tjc_add_vm_test(NAME harness_hangs SCRIPT selftest_hangs.sh TIMEOUT 12)
if(TEST vm.harness_fails)
  set_tests_properties(vm.harness_fails PROPERTIES
    PASS_REGULAR_EXPRESSION "harness_fails: FAIL \\(TJC_VM_RESULT: FAIL \\(test.sh exit status [1-9][0-9]*\\)\\)"
    FAIL_REGULAR_EXPRESSION "NOT REACHED")
  set_tests_properties(vm.harness_hangs PROPERTIES
    PASS_REGULAR_EXPRESSION "VM hung: harness_hangs did not finish within 12 s")
endif()
