# Fuzz targets (libFuzzer, clang only): configure with -DCMAKE_CXX_COMPILER=clang++
# -DTJC_BUILD_FUZZERS=ON. Each target also runs as a short ctest over its committed corpus.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TJC_BUILD_FUZZERS needs clang++ (libFuzzer); CMAKE_CXX_COMPILER is "
                      "${CMAKE_CXX_COMPILER_ID}")
endif()

set(TJC_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                   -fno-omit-frame-pointer)
set(TJC_FUZZ_RUNS 20000 CACHE STRING "Runs of each fuzz target in its ctest")

# decode_frame on arbitrary (id, bytes).
add_executable(fuzz_protocol_decode protocol_decode_fuzz.cpp)
target_compile_options(fuzz_protocol_decode PRIVATE ${TJC_FUZZ_FLAGS})
target_link_options(fuzz_protocol_decode PRIVATE ${TJC_FUZZ_FLAGS})
target_link_libraries(fuzz_protocol_decode PRIVATE tjc_protocol tjc_warnings)

# Writes the seed corpus (run by hand after a spec change:
#   build/fuzz/fuzz/fuzz_protocol_seed_corpus fuzz/corpus/protocol_decode).
add_executable(fuzz_protocol_seed_corpus make_seed_corpus.cpp)
target_link_libraries(fuzz_protocol_seed_corpus PRIVATE tjc_protocol tjc_warnings)

# New inputs go to a scratch directory first in the list, so the committed corpus stays as it is.
set(work_corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus_protocol_decode)
file(MAKE_DIRECTORY ${work_corpus})
add_test(NAME fuzz.protocol_decode
  COMMAND fuzz_protocol_decode -runs=${TJC_FUZZ_RUNS} -seed=1 -max_len=80
          ${work_corpus} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/protocol_decode)
set_tests_properties(fuzz.protocol_decode PROPERTIES LABELS "fuzz;protocol" TIMEOUT 300)
