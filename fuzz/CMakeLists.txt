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

# The parameter loader: ParamStore::load over two arbitrary 1 KiB banks (CRCs optionally fixed up
# so the checks behind them are reached), then a save and a reload. The storage sources are
# compiled into the target so the fuzzer's coverage instrumentation sees them.
tjc_add_fuzzer(param_store_load param_store_load_fuzz.cpp 2100 tjc_hal_interface tjc_sim_hal)
target_sources(fuzz_param_store_load PRIVATE
  ${PROJECT_SOURCE_DIR}/firmware/storage/src/crc32.cpp
  ${PROJECT_SOURCE_DIR}/firmware/storage/src/param_record.cpp)
target_include_directories(fuzz_param_store_load PRIVATE ${PROJECT_SOURCE_DIR}/firmware/storage/include)
# Writes its seed corpus (by hand after a record format change:
#   build/fuzz/fuzz/fuzz_param_store_seed_corpus fuzz/corpus/param_store_load).
add_executable(fuzz_param_store_seed_corpus make_param_store_corpus.cpp)
target_link_libraries(fuzz_param_store_seed_corpus PRIVATE tjc_storage tjc_warnings)

# The SIL's TOML configuration parser on arbitrary text. sil_config.cpp is compiled into the
# target (not linked from tjc_sil) so libFuzzer's coverage instrumentation sees it and toml++.
find_package(tomlplusplus REQUIRED)
tjc_add_fuzzer(sil_config sil_config_fuzz.cpp 4096 tjc_app tjc_sim_hal tjc_tool_common
               tomlplusplus::tomlplusplus)
target_sources(fuzz_sil_config PRIVATE ${PROJECT_SOURCE_DIR}/tools/joint_sil/sil_config.cpp)
target_include_directories(fuzz_sil_config PRIVATE ${PROJECT_SOURCE_DIR}/tools/joint_sil)

# candump log lines (tools/can_replay): parse -> write -> parse is the identity; the reader never crashes.
tjc_add_fuzzer(candump_line candump_line_fuzz.cpp 4096 tjc_can_log)

# The parameter file parser (jointctl load, tjc load_config) on arbitrary text; param_toml.cpp
# compiled into the target so the coverage instrumentation sees it.
tjc_add_fuzzer(param_toml param_toml_fuzz.cpp 4096 tjc_protocol tjc_app tomlplusplus::tomlplusplus)
target_sources(fuzz_param_toml PRIVATE ${PROJECT_SOURCE_DIR}/tools/joint_client/param_toml.cpp
                                       ${PROJECT_SOURCE_DIR}/tools/joint_client/joint_client.cpp)
target_include_directories(fuzz_param_toml PRIVATE ${PROJECT_SOURCE_DIR}/tools/joint_client)
# The bootloader's update session on arbitrary requests: it never commits an image the boot
# decision would start unless the image checks out, and never writes outside the slot.
tjc_add_fuzzer(boot_update boot_update_fuzz.cpp 4096 tjc_boot tjc_sim_hal)
