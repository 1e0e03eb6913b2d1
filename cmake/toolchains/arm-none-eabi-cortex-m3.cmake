# Cross toolchain for the fixed-point build: Cortex-M3 (no FPU, soft float), e.g. the QEMU
# mps2-an385 machine the Q16 target-SIL runs on.
set(CMAKE_SYSTEM_PROCESSOR cortex-m3)
set(TJC_MCU_FLAGS "-mcpu=cortex-m3 -mthumb -mfloat-abi=soft")
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-common.cmake)
