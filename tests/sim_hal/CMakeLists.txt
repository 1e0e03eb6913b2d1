# Tests of the simulated joint: plant physics and accuracy against the RK4 reference, the fast
# math and friction approximations, sensor and drive models.
add_executable(test_sim_hal
  test_fast_math.cpp
  test_friction_model.cpp
  test_plant_physics.cpp
  test_plant_accuracy.cpp
  test_sensor_models.cpp
  test_deterministic_timer.cpp
  test_sample_delays.cpp)
target_link_libraries(test_sim_hal PRIVATE tjc_sim_hal tjc_hal_interface GTest::gtest_main tjc_warnings)
gtest_discover_tests(test_sim_hal TEST_PREFIX "sim_hal." PROPERTIES LABELS sim)
