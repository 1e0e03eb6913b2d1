# Static analysis of firmware/ and hal/ (scripts/lint.sh, checks explained in docs/SAFETY.md) on
# this build's compile_commands.json: cppcheck and clang-tidy, each a ctest that fails on any
# finding. Once per configuration is enough: not registered in the sanitizer build.
if(TJC_SANITIZE)
  return()
endif()
find_program(TJC_CPPCHECK cppcheck)
find_program(TJC_CLANG_TIDY clang-tidy)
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
endforeach()
