# Static analysis of firmware/ and hal/ (scripts/lint.sh, checks explained in docs/SAFETY.md) on
# this build's compile_commands.json: cppcheck and clang-tidy, each a ctest that fails on any
# finding. Once per configuration is enough: not registered in the sanitizer build.
# With the cross compiler installed, the same on the stm32f405 preset's database (build/stm32f405:
# the code only the MCU builds, firmware/targets, and hal/stm32f4 through it), after a fixture
# that configures that build and generates the headers its units include.
if(TJC_SANITIZE)
  return()
endif()
find_program(TJC_CPPCHECK cppcheck)
find_program(TJC_CLANG_TIDY clang-tidy)
find_program(TJC_ARM_GXX_LINT arm-none-eabi-g++)
set(cross_db ${PROJECT_SOURCE_DIR}/build/stm32f405)
if(TJC_ARM_GXX_LINT AND (TJC_CPPCHECK OR TJC_CLANG_TIDY))
  add_test(NAME lint.stm32f405_database
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/prepare_cross.cmake)
  set_tests_properties(lint.stm32f405_database PROPERTIES LABELS lint TIMEOUT 300
    FIXTURES_SETUP lint_stm32f405 RESOURCE_LOCK build_stm32f405)
endif()
foreach(tool cppcheck clang-tidy)
  if(tool STREQUAL "cppcheck")
    set(found ${TJC_CPPCHECK})
  else()
    set(found ${TJC_CLANG_TIDY})
  endif()
  if(NOT found)
    message(STATUS "lint: ${tool} not found, lint.${tool} not registered")
    continue()
  endif()
  add_test(NAME lint.${tool}
    COMMAND ${PROJECT_SOURCE_DIR}/scripts/lint.sh ${CMAKE_BINARY_DIR} ${tool})
  set_tests_properties(lint.${tool} PROPERTIES LABELS lint TIMEOUT 300
    ENVIRONMENT TJC_LINT_JOBS=2)
  if(TJC_ARM_GXX_LINT)
    add_test(NAME lint.${tool}_stm32f405
      COMMAND ${PROJECT_SOURCE_DIR}/scripts/lint.sh ${cross_db} ${tool})
    set_tests_properties(lint.${tool}_stm32f405 PROPERTIES LABELS "lint;cross" TIMEOUT 300
      ENVIRONMENT TJC_LINT_JOBS=2 FIXTURES_REQUIRED lint_stm32f405 RESOURCE_LOCK build_stm32f405)
  endif()
endforeach()

# Formatting: every hand-written C++ source follows .clang-format (scripts/check_format.py names
# each file that differs and its first lines; --fix rewrites them).
find_program(TJC_CLANG_FORMAT clang-format)
find_package(Python3 3.11 REQUIRED COMPONENTS Interpreter)
if(TJC_CLANG_FORMAT)
  add_test(NAME lint.clang-format
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_format.py
            --clang-format ${TJC_CLANG_FORMAT})
  set_tests_properties(lint.clang-format PROPERTIES LABELS lint TIMEOUT 300)
else()
  message(STATUS "lint: clang-format not found, lint.clang-format not registered")
endif()
