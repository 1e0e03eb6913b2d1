# The STM32F4 register-level drivers (hal/stm32f4) on the host, against register fakes that record
# every access and play the hardware's part: the RM0090 sequences for the peripherals QEMU does not
# model (RCC, bxCAN, encoder mode, ADC, flash) and the rest.
add_executable(test_stm32f4
  clock_timer_test.cpp
  sensors_test.cpp
  adc_trigger_test.cpp
  bxcan_flash_test.cpp
  bxcan_polled_test.cpp
  flash_sector_test.cpp
  store_watchdog_test.cpp
  console_names_test.cpp)
target_link_libraries(test_stm32f4 PRIVATE tjc_hal_stm32f4 tjc_storage tjc_app GTest::gtest_main
                      tjc_warnings)
# store_watchdog.hpp (the board's store supervision, constexpr over the driver) and
# console_names.hpp (the console's state and fault names).
target_include_directories(test_stm32f4 PRIVATE ${PROJECT_SOURCE_DIR}/firmware/targets/stm32f405)
gtest_discover_tests(test_stm32f4 TEST_PREFIX "stm32f4." PROPERTIES LABELS stm32f4)
