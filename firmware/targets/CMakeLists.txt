# Firmware images for the boards. Only in cross builds: cortex-m4 (STM32F405: the real joint image,
# its QEMU self-test variant, the float target-SIL) and cortex-m3 (MPS2 AN385 under QEMU: the Q16
# fixed-point target-SIL). See docs/FIRMWARE.md.
if(NOT CMAKE_CROSSCOMPILING)
  return()
endif()

# A configure that ran before the cross compiler was installed leaves the build type's flags empty
# in the cache: the images then build unoptimised (-O0, 90 KiB) without another sign.
string(TOUPPER "${CMAKE_BUILD_TYPE}" _tjc_build_type)
if(_tjc_build_type MATCHES "^(RELEASE|MINSIZEREL|RELWITHDEBINFO)$" AND
   NOT CMAKE_CXX_FLAGS_${_tjc_build_type} MATCHES "-O")
  message(FATAL_ERROR "CMAKE_CXX_FLAGS_${_tjc_build_type} is empty in ${CMAKE_BINARY_DIR}'s cache "
                      "(configured before arm-none-eabi-g++ was installed?): delete the build "
                      "directory and configure again")
endif()

find_package(Python3 3.11 REQUIRED COMPONENTS Interpreter)
set(TJC_CORTEX_M_DIR ${CMAKE_CURRENT_SOURCE_DIR}/cortex_m)
get_filename_component(_tjc_bin_dir ${CMAKE_CXX_COMPILER} DIRECTORY)
find_program(TJC_ARM_NM NAMES arm-none-eabi-nm HINTS ${_tjc_bin_dir} REQUIRED)
find_program(TJC_ARM_OBJCOPY NAMES arm-none-eabi-objcopy HINTS ${_tjc_bin_dir} REQUIRED)
find_program(TJC_ARM_SIZE NAMES arm-none-eabi-size HINTS ${_tjc_bin_dir} REQUIRED)

# The real image lives in the bootloader's update slot (sectors 1-4 after a 512 B header): 96 KiB.
if(TJC_IMAGE_FLASH_BUDGET EQUAL 65536)  # a build directory from before the slot: its old default
  unset(TJC_IMAGE_FLASH_BUDGET CACHE)
endif()
set(TJC_IMAGE_FLASH_BUDGET 98304 CACHE STRING "Flash budget of the real image in bytes")
set(TJC_IMAGE_RAM_BUDGET 16384 CACHE STRING "Static RAM budget (incl. stack) of the real image")
# The QEMU self-test variant is the real image plus its self-test (scripted host commands, the
# tick-cost report). It is linked in the same slot (stm32f405_app.ld asserts its end) and never
# flashed to a board, so its budget is the whole slot after the header: 112 KiB - 512 B. (It was
# 80 KiB, which the self-test's growth with each feature had nearly used up.)
if(TJC_SELFTEST_IMAGE_FLASH_BUDGET EQUAL 81920)  # a build directory's cache: the old default
  unset(TJC_SELFTEST_IMAGE_FLASH_BUDGET CACHE)
endif()
set(TJC_SELFTEST_IMAGE_FLASH_BUDGET 114176 CACHE STRING
    "Flash budget of the QEMU self-test image in bytes")

# Startup, fault record, stack painting: compiled into every image.
add_library(tjc_cortex_m STATIC cortex_m/startup.cpp)
target_include_directories(tjc_cortex_m PUBLIC ${TJC_CORTEX_M_DIR})
target_link_libraries(tjc_cortex_m PRIVATE tjc_warnings)
target_compile_options(tjc_cortex_m PRIVATE -fstack-usage)

# tjc_add_image(<name> LINKER_SCRIPT <ld> SOURCES ... LIBS ... [REAL] [FLASH_LIMIT n] [RAM_LIMIT n])
# An executable <name>.elf plus <name>.bin, <name>.hex, <name>.map and <name>.size.txt; the post-link
# check (image_report.py) fails the build on heap/exceptions/RTTI (and semihosting if REAL) or an
# exceeded budget.
function(tjc_add_image name)
  cmake_parse_arguments(IMG "REAL;HEAP_TRAP" "LINKER_SCRIPT;FLASH_LIMIT;RAM_LIMIT;STACK_SIZE" "SOURCES;LIBS;DEFINES" ${ARGN})
  add_executable(${name} ${IMG_SOURCES})
  set_target_properties(${name} PROPERTIES SUFFIX ".elf")
  target_link_libraries(${name} PRIVATE ${IMG_LIBS} tjc_cortex_m tjc_warnings)
  target_compile_definitions(${name} PRIVATE ${IMG_DEFINES})
  target_compile_options(${name} PRIVATE -fstack-usage)
  get_filename_component(ld_dir ${IMG_LINKER_SCRIPT} DIRECTORY)
  set(stack_opt "")
  if(IMG_STACK_SIZE)
    set(stack_opt "-Wl,--defsym=__stack_size=${IMG_STACK_SIZE}")
  endif()
  target_link_options(${name} PRIVATE
    -nostartfiles -T${IMG_LINKER_SCRIPT} -L${ld_dir} -L${TJC_CORTEX_M_DIR}
    -Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map -Wl,--cref -Wl,--no-warn-rwx-segments
    ${stack_opt})
  set_target_properties(${name} PROPERTIES LINK_DEPENDS
    "${IMG_LINKER_SCRIPT};${TJC_CORTEX_M_DIR}/sections.ld")
  set(real_flag "")
  if(IMG_REAL)
    set(real_flag --real)
  endif()
  if(IMG_HEAP_TRAP)
    set(real_flag --heap-trap-ok)
  endif()
  set(limits "")
  if(IMG_FLASH_LIMIT)
    list(APPEND limits --flash-limit ${IMG_FLASH_LIMIT})
  endif()
  if(IMG_RAM_LIMIT)
    list(APPEND limits --ram-limit ${IMG_RAM_LIMIT})
  endif()
  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND ${TJC_ARM_OBJCOPY} -O binary $<TARGET_FILE:${name}> $<TARGET_FILE_DIR:${name}>/${name}.bin
    COMMAND ${TJC_ARM_OBJCOPY} -O ihex $<TARGET_FILE:${name}> $<TARGET_FILE_DIR:${name}>/${name}.hex
    COMMAND ${Python3_EXECUTABLE} ${TJC_CORTEX_M_DIR}/image_report.py
            --elf $<TARGET_FILE:${name}> --nm ${TJC_ARM_NM} --size ${TJC_ARM_SIZE}
            ${real_flag} ${limits}
            --su-dir ${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/${name}.dir
            --su-dir ${CMAKE_CURRENT_BINARY_DIR}/CMakeFiles/tjc_cortex_m.dir
            --out $<TARGET_FILE_DIR:${name}>/${name}.size.txt
    COMMENT "${name}: .bin, .hex, size report and heap/exception/RTTI check"
    VERBATIM)
endfunction()

# The simulated joint compiled for the MCU (target-SIL images only): sim_hal's plant and sensor
# models; Eigen (header-only, Debian's libeigen3-dev) with fixed-size matrices and EIGEN_NO_MALLOC.
function(tjc_add_target_sim_hal)
  if(TARGET tjc_sim_hal_target)
    return()
  endif()
  find_path(TJC_EIGEN3_INCLUDE_DIR Eigen/Core PATH_SUFFIXES eigen3
            PATHS /usr/include /usr/local/include NO_CMAKE_FIND_ROOT_PATH REQUIRED)
  set(src ${PROJECT_SOURCE_DIR}/sim_hal/src)
  add_library(tjc_sim_hal_target STATIC
    ${src}/flexible_joint_plant.cpp ${src}/friction_model.cpp ${src}/plant_params.cpp
    ${src}/sensed_plant.cpp ${src}/sensor_models.cpp)
  target_include_directories(tjc_sim_hal_target PUBLIC ${PROJECT_SOURCE_DIR}/sim_hal/include)
  target_include_directories(tjc_sim_hal_target SYSTEM PRIVATE ${TJC_EIGEN3_INCLUDE_DIR})
  target_compile_definitions(tjc_sim_hal_target PRIVATE EIGEN_NO_MALLOC EIGEN_NO_IO
                             EIGEN_DONT_VECTORIZE NDEBUG)
  # As on the host (sim_hal/CMakeLists.txt): no contraction, so the plant is bit-identical.
  target_compile_options(tjc_sim_hal_target PRIVATE -ffp-contract=off -O2)
  target_link_libraries(tjc_sim_hal_target PRIVATE tjc_warnings)
endfunction()

if(CMAKE_SYSTEM_PROCESSOR STREQUAL "cortex-m4")
  add_subdirectory(stm32f405)
elseif(CMAKE_SYSTEM_PROCESSOR STREQUAL "cortex-m3")
  add_subdirectory(mps2_an385)
endif()
