# docs/BRINGUP.md kept true: its pin map against the board code, the flash target's script against
# fake programmers, its commands as written up to where the hardware is needed.
add_test(NAME bringup.pin_map
  COMMAND ${Python3_EXECUTABLE} -B ${PROJECT_SOURCE_DIR}/scripts/pin_table.py
    --check ${PROJECT_SOURCE_DIR}/docs/BRINGUP.md)
add_test(NAME bringup.flash_hints
  COMMAND ${Python3_EXECUTABLE} -B ${CMAKE_CURRENT_SOURCE_DIR}/flash_test.py
    --cmake ${CMAKE_COMMAND} --script ${PROJECT_SOURCE_DIR}/firmware/targets/stm32f405/flash.cmake)
add_test(NAME bringup.doc_commands
  COMMAND ${Python3_EXECUTABLE} -B ${CMAKE_CURRENT_SOURCE_DIR}/bringup_doc_test.py
    --root ${PROJECT_SOURCE_DIR} --bin ${PROJECT_BINARY_DIR} --work ${CMAKE_CURRENT_BINARY_DIR}/doc)
set_tests_properties(bringup.pin_map bringup.flash_hints bringup.doc_commands PROPERTIES
                     LABELS bringup TIMEOUT 120)
