# Project-wide options and the warning set every target of ours uses.
option(TJC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TJC_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(TJC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TJC_WERROR "Treat warnings as errors" ON)
option(TJC_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang++ only)" OFF)

add_library(tjc_warnings INTERFACE)
target_compile_options(tjc_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion -Wdouble-promotion
  $<$<BOOL:${TJC_WERROR}>:-Werror>)

if(TJC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
