# STM32F4 register-level drivers (RM0090), header-only templates over their register blocks: on
# the MCU the blocks are the memory-mapped peripherals, on the host tests/stm32f4 instantiates them
# with recording register fakes. No vendor HAL.
add_library(tjc_hal_stm32f4 INTERFACE)
target_include_directories(tjc_hal_stm32f4 INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tjc_hal_stm32f4 INTERFACE tjc_hal_interface)
target_compile_features(tjc_hal_stm32f4 INTERFACE cxx_std_20)
