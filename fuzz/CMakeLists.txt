# Fuzz targets (libFuzzer, clang only): configure with -DCMAKE_CXX_COMPILER=clang++
# -DTJC_BUILD_FUZZERS=ON. Each target also runs as a short ctest over its committed corpus.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TJC_BUILD_FUZZERS needs clang++ (libFuzzer); CMAKE_CXX_COMPILER is "
                      "${CMAKE_CXX_COMPILER_ID}")
endif()

set(TJC_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
                   -fno-omit-frame-pointer)
set(TJC_FUZZ_RUNS 20000 CACHE STRING "Runs of each fuzz target in its ctest")

# tjc_add_fuzzer(NAME SOURCE MAX_LEN LIBS...): builds fuzz_NAME from SOURCE and registers the ctest
# fuzz.NAME over the committed corpus fuzz/corpus/NAME. New inputs go to a scratch directory first
# in the list, so the committed corpus stays as it is.
function(tjc_add_fuzzer name source max_len)
  add_executable(fuzz_${name} ${source})
  target_compile_options(fuzz_${name} PRIVATE ${TJC_FUZZ_FLAGS})
  target_link_options(fuzz_${name} PRIVATE ${TJC_FUZZ_FLAGS})
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN} tjc_warnings)
  set(work_corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus_${name})
  file(MAKE_DIRECTORY ${work_corpus})
  add_test(NAME fuzz.${name}
    COMMAND fuzz_${name} -runs=${TJC_FUZZ_RUNS} -seed=1 -max_len=${max_len}
            ${work_corpus} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 300)
endfunction()

# decode_frame on arbitrary (id, bytes).
tjc_add_fuzzer(protocol_decode protocol_decode_fuzz.cpp 80 tjc_protocol)

# Writes the seed corpus (run by hand after a spec change:
#   build/fuzz/fuzz/fuzz_protocol_seed_corpus fuzz/corpus/protocol_decode).
add_executable(fuzz_protocol_seed_corpus make_seed_corpus.cpp)
target_link_libraries(fuzz_protocol_seed_corpus PRIVATE tjc_protocol tjc_warnings)

# Further targets: one tjc_add_fuzzer line each, below.
