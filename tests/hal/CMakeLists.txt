# Tests of the HAL interfaces' helpers (CAN frame lengths, filters, frame timing) and of the
# virtual CAN bus.
add_executable(test_hal
  can_port_test.cpp
  can_frame_time_test.cpp
  virtual_can_bus_test.cpp)
target_link_libraries(test_hal PRIVATE tjc_virtual_can GTest::gtest_main tjc_warnings)
gtest_discover_tests(test_hal TEST_PREFIX "hal." PROPERTIES LABELS hal)
