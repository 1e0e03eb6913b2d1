# The bootloader core and the updater (issue 20): image header and file checks, the update
# session and boot decision on the simulated flash (the exhaustive power-cut test), the updater
# over the virtual bus with loss, duplicates and reordering, the update-time budget.
add_executable(test_boot
  image_header_test.cpp
  session_test.cpp
  power_cut_test.cpp
  updater_test.cpp
  update_time_test.cpp
  sil_update_test.cpp)
target_link_libraries(test_boot PRIVATE tjc_boot tjc_update tjc_sil tjc_storage tjc_sim_hal
                                        tjc_virtual_can GTest::gtest_main tjc_warnings)
gtest_discover_tests(test_boot TEST_PREFIX "boot." PROPERTIES LABELS boot)

# The build's image writer and jointctl update --inspect / the refusals before a bus is opened.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME boot.make_image_and_inspect
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_make_image.py
          ${PROJECT_SOURCE_DIR}/firmware/boot/make_image.py $<TARGET_FILE:jointctl>)
set_tests_properties(boot.make_image_and_inspect PROPERTIES LABELS boot TIMEOUT 60)

# VM: jointctl update over vcan0 to joint_sil --boot-flash, classic and FD, one run interrupted by
# a power cut (tests/boot/vm_update.sh). Three 64 KiB images for the SIL board.
if(TARGET tjc::socketcan AND TARGET joint_sil AND TARGET jointctl)
  set(vm_images "")
  foreach(v 1 2 3)
    set(img ${CMAKE_CURRENT_BINARY_DIR}/vm_v${v}.bin)
    add_custom_command(OUTPUT ${img}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/make_test_image.py
              --make-image ${PROJECT_SOURCE_DIR}/firmware/boot/make_image.py
              --spec-header ${TJC_PROTOCOL_HEADER} --bytes 65536 --seed ${v}
              --version 0x01000${v} --out ${img}
      DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/make_test_image.py
              ${PROJECT_SOURCE_DIR}/firmware/boot/make_image.py ${TJC_PROTOCOL_HEADER}
      VERBATIM)
    list(APPEND vm_images ${img}=/test/v${v}.bin)
  endforeach()
  tjc_add_vm_test(NAME update_vcan SCRIPT vm_update.sh PROGRAMS joint_sil jointctl
                  FILES ${vm_images}
                        ${PROJECT_SOURCE_DIR}/tests/bus_tools/bus_lib.sh=/test/bus_lib.sh
                        ${PROJECT_SOURCE_DIR}/tests/bus_tools/vm_joint.toml=/test/vm_joint.toml
                  TIMEOUT 400)
endif()
