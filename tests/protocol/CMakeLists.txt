# Tests of the protocol (firmware/protocol): the generated codec message by message and signal
# by signal, dispatch, parameters and bus load (GoogleTest); the DBC files against the codec, the
# committed docs against the spec, the generator's spec checks and its frame lengths against
# hal/can_frame_time.hpp (python3).
find_package(Python3 3.11 REQUIRED COMPONENTS Interpreter)

add_executable(test_protocol
  bus_load_test.cpp
  codec_test.cpp
  dispatch_test.cpp
  parameters_test.cpp)
target_include_directories(test_protocol PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(test_protocol PRIVATE tjc_protocol tjc_hal_interface tjc_warnings GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_protocol
  TEST_PREFIX "protocol."
  DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS protocol)

# The codec's compiled tables as JSON, for the DBC comparison.
add_executable(protocol_signal_dump signal_dump.cpp)
target_link_libraries(protocol_signal_dump PRIVATE tjc_protocol tjc_warnings)

# hal/can_frame_time.hpp's bit counts per message, for the generator comparison.
add_executable(protocol_frame_bits_dump frame_bits_dump.cpp)
target_link_libraries(protocol_frame_bits_dump PRIVATE tjc_protocol tjc_hal_interface tjc_warnings)

add_test(NAME protocol.frame_bits_agree_with_hal
  COMMAND ${Python3_EXECUTABLE} -B ${CMAKE_CURRENT_SOURCE_DIR}/check_frame_bits.py
    --generator ${TJC_PROTOCOL_GENERATOR} --spec ${TJC_PROTOCOL_SPEC}
    --dump $<TARGET_FILE:protocol_frame_bits_dump>)
add_test(NAME protocol.dbc_agrees_with_codec
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_dbc.py
    --dump $<TARGET_FILE:protocol_signal_dump>
    --dbc ${TJC_PROTOCOL_DBC} --dbc-fd ${TJC_PROTOCOL_DBC_FD}
    --nodes ${TJC_PROTOCOL_DBC_NODES} --self-test)
add_test(NAME protocol.docs_up_to_date
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_docs.py
    --doc ${PROJECT_SOURCE_DIR}/docs/PROTOCOL.md --reference ${TJC_PROTOCOL_REFERENCE})
add_test(NAME protocol.generator_rejects_broken_specs
  COMMAND ${Python3_EXECUTABLE} -B ${CMAKE_CURRENT_SOURCE_DIR}/check_generator.py
    --generator ${TJC_PROTOCOL_GENERATOR} --spec ${TJC_PROTOCOL_SPEC})
set_tests_properties(
  protocol.dbc_agrees_with_codec protocol.docs_up_to_date protocol.generator_rejects_broken_specs
  protocol.frame_bits_agree_with_hal PROPERTIES LABELS protocol TIMEOUT 60)
