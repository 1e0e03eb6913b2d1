# STM32F405 images. stm32f405.ld: an image at the start of flash (the target-SIL, run alone in
# QEMU); stm32f405_app.ld: the joint application (both variants) in the bootloader's update slot;
# stm32f405_boot.ld: the bootloader in sector 0.
set(ld ${CMAKE_CURRENT_SOURCE_DIR}/stm32f405.ld)
set(app_ld ${CMAKE_CURRENT_SOURCE_DIR}/stm32f405_app.ld)
set(make_image ${PROJECT_SOURCE_DIR}/firmware/boot/make_image.py)
set(tsil ${CMAKE_CURRENT_SOURCE_DIR}/../target_sil)

# The sources that instantiate Joint::tick and the control core. -O3: -Os costs about twice the
# instructions per tick. The tick's cost is counted in instructions (docs/PERFORMANCE.md), and in
# the float code an IT block costs two where a branch over one instruction costs one or two: no
# if-conversion (558 -> 538 per tick). The M3's fixed-point saturations gain from it: -O3 alone
# there. -fno-reorder-blocks keeps the blocks in source order, where the likely paths fall through
# (-8 on the real image's tick). In the M3 image it made gcc 12 emit a conditional branch out of
# range: should that happen here, the assembler stops the build (it cannot go unnoticed), and
# the flag is the one to drop.
set(tick_options -O3 -fno-if-conversion -fno-if-conversion2 -fno-reorder-blocks)

# Target-SIL (QEMU netduinoplus2, semihosting): the paper scenario, float, DOB.
tjc_add_target_sim_hal()
tjc_add_image(tjc_target_sil_stm32f405
  LINKER_SCRIPT ${ld} STACK_SIZE 49152 HEAP_TRAP
  SOURCES main_target_sil.cpp vectors.cpp ${tsil}/heap_trap.cpp
  LIBS tjc_app tjc_hal_stm32f4 tjc_sim_hal_target)
target_include_directories(tjc_target_sil_stm32f405 PRIVATE ${tsil})
set_source_files_properties(main_target_sil.cpp PROPERTIES COMPILE_OPTIONS "${tick_options}")

# The real joint image (what `--target flash` writes) and its QEMU self-test variant: the same
# board main, with the self-test unit linked and TJC_QEMU_SELFTEST for board_variant.hpp.
set(TJC_HSE_HZ 8000000 CACHE STRING "HSE crystal of the joint board in Hz (PLLM = HSE / 1 MHz)")
foreach(variant real qemu)
  if(variant STREQUAL real)
    set(name tjc_joint_stm32f405)
    set(defs "")
    set(selftest "")
    set(flash_budget ${TJC_IMAGE_FLASH_BUDGET})
  else()
    set(name tjc_joint_stm32f405_qemu)
    set(defs TJC_QEMU_SELFTEST)
    set(selftest selftest.cpp)
    set(flash_budget ${TJC_SELFTEST_IMAGE_FLASH_BUDGET})
  endif()
  tjc_add_image(${name} REAL
    LINKER_SCRIPT ${app_ld} STACK_SIZE 4096
    FLASH_LIMIT ${flash_budget} RAM_LIMIT ${TJC_IMAGE_RAM_BUDGET}
    SOURCES main_joint.cpp image.cpp vectors.cpp image_header.cpp ${selftest}
    LIBS tjc_app tjc_hal_stm32f4 tjc_storage tjc_boot
    DEFINES ${defs} TJC_HSE_HZ=${TJC_HSE_HZ}u TJC_BOARD_NAME="stm32f405")
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # The update image (header + application) next to the .elf/.bin: what the bootloader takes
  # over CAN (jointctl update), what `--target flash` writes at 0x08004000, what QEMU loads there.
  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND ${Python3_EXECUTABLE} ${make_image}
            --template $<TARGET_FILE_DIR:${name}>/${name}.bin
            --out $<TARGET_FILE_DIR:${name}>/${name}.img --max-image-bytes ${flash_budget}
    COMMENT "${name}: update image ${name}.img"
    VERBATIM)
endforeach()
set_source_files_properties(image.cpp PROPERTIES COMPILE_OPTIONS "${tick_options}")

# The bootloader (flash sector 0): the boot decision, the jump into the slot, the update session
# over CAN (firmware/boot). Its budget is its sector.
set(TJC_BOOTLOADER_FLASH_BUDGET 16384 CACHE STRING "Flash budget of the bootloader in bytes")
tjc_add_image(tjc_bootloader_stm32f405 REAL
  LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/stm32f405_boot.ld STACK_SIZE 4096
  FLASH_LIMIT ${TJC_BOOTLOADER_FLASH_BUDGET} RAM_LIMIT ${TJC_IMAGE_RAM_BUDGET}
  SOURCES main_boot.cpp vectors.cpp
  LIBS tjc_boot tjc_hal_stm32f4 tjc_storage tjc_app
  DEFINES TJC_HSE_HZ=${TJC_HSE_HZ}u)
target_include_directories(tjc_bootloader_stm32f405 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# `cmake --build <dir> --target flash`: writes the bootloader and the real image's update image
# with openocd (default) or st-flash.
# Probe and interface are cache variables; the tool is looked up when the target runs, not at
# configure time (only a bench needs it: scripts/bootstrap.sh --bench installs openocd and
# stlink-tools).
set(TJC_FLASH_TOOL openocd CACHE STRING "Flash programmer: openocd or st-flash")
set_property(CACHE TJC_FLASH_TOOL PROPERTY STRINGS openocd st-flash)
set(TJC_OPENOCD_INTERFACE interface/stlink.cfg CACHE STRING "openocd interface (probe) config")
set(TJC_OPENOCD_TARGET target/stm32f4x.cfg CACHE STRING "openocd target config")
set(TJC_OPENOCD_EXTRA "" CACHE STRING "extra openocd arguments, e.g. -c \"adapter serial XYZ\"")
set(TJC_STFLASH_EXTRA "" CACHE STRING "extra st-flash arguments, e.g. --serial XYZ")
set(flash_boot $<TARGET_FILE_DIR:tjc_bootloader_stm32f405>/tjc_bootloader_stm32f405.bin)
set(flash_image $<TARGET_FILE_DIR:tjc_joint_stm32f405>/tjc_joint_stm32f405.img)
# flash.cmake finds the programmer when the target runs and explains a probe that is absent,
# unpowered or not permitted; tests/bringup runs it against fake programmers.
set(flash_cmd ${CMAKE_COMMAND} -DTOOL=${TJC_FLASH_TOOL} -DBOOT_BIN=${flash_boot} -DIMAGE=${flash_image}
    -DOPENOCD_INTERFACE=${TJC_OPENOCD_INTERFACE} -DOPENOCD_TARGET=${TJC_OPENOCD_TARGET}
    -DOPENOCD_EXTRA=${TJC_OPENOCD_EXTRA} -DSTFLASH_EXTRA=${TJC_STFLASH_EXTRA}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/flash.cmake)
add_custom_target(flash COMMAND ${flash_cmd}
  DEPENDS tjc_bootloader_stm32f405 tjc_joint_stm32f405 USES_TERMINAL VERBATIM
  COMMENT "Flashing tjc_bootloader_stm32f405 and tjc_joint_stm32f405.img with ${TJC_FLASH_TOOL}")
