# jointctl as a user runs it: the real binary, its output and its exit status.
add_executable(test_jointctl jointctl_test.cpp)
target_compile_definitions(test_jointctl PRIVATE JOINTCTL="$<TARGET_FILE:jointctl>"
                           CAN_REPLAY="$<TARGET_FILE:can_replay>")  # reads `record`'s logs
target_include_directories(test_jointctl PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(test_jointctl PRIVATE GTest::gtest_main tjc_warnings)
add_dependencies(test_jointctl jointctl can_replay)
gtest_discover_tests(test_jointctl TEST_PREFIX "jointctl." PROPERTIES LABELS "tools;sil")
