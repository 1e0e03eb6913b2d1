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
