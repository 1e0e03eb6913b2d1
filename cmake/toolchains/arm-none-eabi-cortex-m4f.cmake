# Cross toolchain for the joint MCU: STM32F405 (Cortex-M4F, single-precision FPU, hard float).
set(CMAKE_SYSTEM_PROCESSOR cortex-m4)
set(TJC_MCU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-common.cmake)
