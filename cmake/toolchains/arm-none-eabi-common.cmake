# The part of the arm-none-eabi toolchain files that does not depend on the core: the including
# file sets CMAKE_SYSTEM_PROCESSOR and TJC_MCU_FLAGS first.
# Debian packages: gcc-arm-none-eabi, libnewlib-arm-none-eabi, libstdc++-arm-none-eabi-newlib.
set(CMAKE_SYSTEM_NAME Generic)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_OBJCOPY arm-none-eabi-objcopy CACHE FILEPATH "objcopy for .bin/.hex")
set(CMAKE_SIZE arm-none-eabi-size CACHE FILEPATH "size report")

# No OS to link test programs against during compiler checks.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

# Firmware rules: no exceptions, no RTTI, no errno from libm (keeps sqrtf inline), sections for GC.
# -g: debug information in the .elf (gdb, tests/qemu/profile_tick.py); code and the .bin/.hex that
# are flashed are the same without it.
set(CMAKE_CXX_FLAGS_INIT
    "${TJC_MCU_FLAGS} -g -fno-exceptions -fno-rtti -fno-math-errno -ffunction-sections -fdata-sections -fno-threadsafe-statics -Wno-psabi")
set(CMAKE_C_FLAGS_INIT "${TJC_MCU_FLAGS} -g -fno-math-errno -ffunction-sections -fdata-sections")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${TJC_MCU_FLAGS} -Wl,--gc-sections --specs=nano.specs")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
