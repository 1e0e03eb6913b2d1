# Unit tests of the control core (firmware/control). One executable, discovered test by test;
# everything here is deterministic and free of wall-clock timing.
add_executable(test_control
  allocation_test.cpp
  config_test.cpp
  controller_test.cpp
  dob_test.cpp
  fixed_point_reference_test.cpp
  fixed_point_test.cpp
  friction_feedforward_test.cpp
  reference_feedforward_test.cpp
  math_test.cpp
  pi_test.cpp
  precision_test.cpp
  q_filter_test.cpp)
target_include_directories(test_control PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_control PRIVATE tjc_control tjc_warnings GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_control
  TEST_PREFIX "control."
  DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS control)
