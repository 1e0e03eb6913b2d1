find_package(CLI11 REQUIRED)

# can_replay: candump logs read and written (tjc_can_log, the library tests and the fuzzer use),
# decoded to signals, replayed onto a CAN port. See docs/CAN_REPLAY.md.
add_library(tjc_can_log STATIC
  src/candump_format.cpp
  src/log_io.cpp
  src/signal_decode.cpp
  src/signal_format.cpp
  src/signal_sinks.cpp
  src/synth_log.cpp)
add_library(tjc::can_log ALIAS tjc_can_log)
target_include_directories(tjc_can_log PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(Threads REQUIRED)
target_link_libraries(tjc_can_log PUBLIC tjc_protocol tjc_hal_interface Threads::Threads PRIVATE tjc_warnings)
# The decode hot path (parser, codec, formatter) gains from -O3's unrolling and vectorisation.
target_compile_options(tjc_can_log PRIVATE $<$<CONFIG:Release,RelWithDebInfo>:-O3>)
if(TJC_BUILD_FUZZERS)
  # The fuzzer (fuzz/candump_line_fuzz.cpp) needs the parser itself instrumented.
  # Whatever links it (can_replay, the fuzzer) then needs the sanitizer runtimes too.
  target_compile_options(tjc_can_log PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
  target_link_options(tjc_can_log INTERFACE -fsanitize=fuzzer-no-link,address,undefined)
endif()

# can_replay firmware: the firmware's application (tjc_app) re-run on a log's raw tick stream.
add_library(tjc_can_firmware_replay STATIC src/firmware_replay.cpp)
target_include_directories(tjc_can_firmware_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tjc_can_firmware_replay PUBLIC tjc_can_log tjc_app PRIVATE tjc_warnings)

add_executable(can_replay src/main.cpp)
# tjc_sil: joint_sil's TOML configuration (--config) for the replayed joint.
target_link_libraries(can_replay PRIVATE tjc_can_log tjc_can_firmware_replay tjc_sil CLI11::CLI11
                      tjc_warnings)
target_compile_definitions(can_replay PRIVATE
  TJC_PLOT_REPLAY_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_replay.py")
# The SocketCAN driver (hal/socketcan) is another part of the tree; play uses it when it is built.
if(TARGET tjc::socketcan)
  target_link_libraries(can_replay PRIVATE tjc::socketcan)
  target_compile_definitions(can_replay PRIVATE TJC_CAN_REPLAY_HAVE_SOCKETCAN=1)
endif()
