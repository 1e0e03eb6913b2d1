# The `flash` target's work, run when the target runs (cmake -P): finds openocd / st-flash then
# (installing one after configuring works: scripts/bootstrap.sh --bench), writes the bootloader
# (BOOT_BIN, raw, at 0x08000000: sector 0) and the application's update image (IMAGE, the .img:
# header + application, at the slot, 0x08004000: sectors 1-4), and when the programmer fails says
# what usually causes its message: no probe on USB, a probe without udev permission, a board
# without power. Each write erases only the sectors it covers: the parameter banks (sectors 10,
# 11) survive.
#   cmake -DTOOL=openocd|st-flash -DBOOT_BIN=... -DIMAGE=... [-DOPENOCD_INTERFACE=...]
#         [-DOPENOCD_TARGET=...] [-DOPENOCD_EXTRA=...] [-DSTFLASH_EXTRA=...] -P flash.cmake
if(NOT TOOL)
  set(TOOL openocd)
endif()
if(TOOL STREQUAL "st-flash")
  find_program(programmer st-flash NO_CACHE NO_CMAKE_PATH NO_CMAKE_ENVIRONMENT_PATH NO_CMAKE_SYSTEM_PATH)
  set(package stlink-tools)
else()
  find_program(programmer openocd NO_CACHE NO_CMAKE_PATH NO_CMAKE_ENVIRONMENT_PATH NO_CMAKE_SYSTEM_PATH)
  set(package openocd)
endif()
if(NOT programmer)
  message(FATAL_ERROR "flash: ${TOOL} not found on PATH. Install it with `scripts/bootstrap.sh "
                      "--bench` (Debian: apt-get install ${package}); no reconfigure is needed. "
                      "Or choose the other programmer: cmake -DTJC_FLASH_TOOL=openocd|st-flash")
endif()
set(boot_address 0x08000000)
set(slot_address 0x08004000)
if(TOOL STREQUAL "st-flash")
  separate_arguments(extra UNIX_COMMAND "${STFLASH_EXTRA}")
  set(cmd ${programmer} ${extra} write ${BOOT_BIN} ${boot_address})
  set(cmd2 ${programmer} ${extra} --reset write ${IMAGE} ${slot_address})
else()
  separate_arguments(extra UNIX_COMMAND "${OPENOCD_EXTRA}")
  set(cmd ${programmer} -f ${OPENOCD_INTERFACE} -f ${OPENOCD_TARGET} ${extra}
      -c "program ${BOOT_BIN} verify ${boot_address}"
      -c "program ${IMAGE} verify reset exit ${slot_address}")
  set(cmd2 "")
endif()
foreach(step cmd cmd2)
  if(NOT ${step})
    continue()
  endif()
  string(REPLACE ";" " " shown "${${step}}")
  message(STATUS "flash: ${shown}")
  execute_process(COMMAND ${${step}} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}${err}")
  if(NOT rc EQUAL 0)
    break()
  endif()
endforeach()
if(rc EQUAL 0)
  message(STATUS "flash: done; the board resets and prints its boot lines on USART1 (docs/BRINGUP.md)")
  return()
endif()
set(text "${out}${err}")
set(hint "")
if(text MATCHES "LIBUSB_ERROR_ACCESS|Permission denied|insufficient permissions|libusb_open\\(\\) failed")
  set(hint "the probe is there but this user may not open it: install the udev rules (Debian's "
           "openocd and stlink-tools packages ship them in /lib/udev/rules.d; then "
           "`sudo udevadm control --reload && sudo udevadm trigger` and replug the probe), or add "
           "yourself to the group they name (plugdev) and log in again")
elseif(text MATCHES "[Tt]arget voltage|voltage may be too low|unable to connect to the target|Failed to enter SWD mode|init mode failed|Error connecting DP|[Cc]ould not (find|read) core|Unknown chip|Examination failed")
  set(hint "the probe answers but the MCU does not: is the board powered (3.3 V on the probe's "
           "VAPP/VREF pin), are SWDIO, SWCLK and GND wired (and NRST for a chip that sleeps), is "
           "the board held in reset?")
elseif(text MATCHES "open failed|No ST-?LINK|[Cc]ouldn.t find any ST-Link|No device found|unable to find a matching CMSIS-DAP|Can.t find interface|no device found")
  set(hint "no probe found on USB: is it plugged in (`lsusb` lists ST-LINK as 0483:3748/374b/"
           "374e/374f)? Another probe needs another interface config: "
           "cmake -DTJC_OPENOCD_INTERFACE=interface/<probe>.cfg")
endif()
if(hint STREQUAL "")
  message(FATAL_ERROR "flash: ${TOOL} failed (exit ${rc}); its messages are above")
endif()
string(REPLACE ";" "" hint "${hint}")
message(FATAL_ERROR "flash: ${TOOL} failed (exit ${rc}). Likely: ${hint}.")
