# The CAN protocol: one spec (spec/joint_protocol.toml) from which generate.py (a thin entry point
# to the tjc_protocol_gen package beside it) writes, at build time, the C++ codec
# (protocol/joint_protocol.hpp), the DBC files for classic CAN and CAN FD, and the Markdown
# reference. The generator runs on the build host, cross builds included.
find_package(Python3 3.11 REQUIRED COMPONENTS Interpreter)

set(TJC_PROTOCOL_DBC_NODES 6 CACHE STRING "Joints 1..N listed in the generated DBC files")

set(TJC_PROTOCOL_SPEC ${CMAKE_CURRENT_SOURCE_DIR}/spec/joint_protocol.toml CACHE INTERNAL "")
set(TJC_PROTOCOL_GENERATOR ${CMAKE_CURRENT_SOURCE_DIR}/generate.py CACHE INTERNAL "")
set(TJC_PROTOCOL_GENERATOR_SOURCES ${TJC_PROTOCOL_GENERATOR}
  ${CMAKE_CURRENT_SOURCE_DIR}/tjc_protocol_gen/__init__.py
  ${CMAKE_CURRENT_SOURCE_DIR}/tjc_protocol_gen/bus_timing.py
  ${CMAKE_CURRENT_SOURCE_DIR}/tjc_protocol_gen/cli.py
  ${CMAKE_CURRENT_SOURCE_DIR}/tjc_protocol_gen/cpp_codec.py
  ${CMAKE_CURRENT_SOURCE_DIR}/tjc_protocol_gen/dbc.py
  ${CMAKE_CURRENT_SOURCE_DIR}/tjc_protocol_gen/errors.py
  ${CMAKE_CURRENT_SOURCE_DIR}/tjc_protocol_gen/model.py
  ${CMAKE_CURRENT_SOURCE_DIR}/tjc_protocol_gen/numfmt.py
  ${CMAKE_CURRENT_SOURCE_DIR}/tjc_protocol_gen/reference.py
  ${CMAKE_CURRENT_SOURCE_DIR}/tjc_protocol_gen/spec_loader.py
  CACHE INTERNAL "")
set(TJC_PROTOCOL_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated CACHE INTERNAL "")
set(TJC_PROTOCOL_HEADER ${TJC_PROTOCOL_GEN_DIR}/protocol/joint_protocol.hpp CACHE INTERNAL "")
set(TJC_PROTOCOL_DBC ${TJC_PROTOCOL_GEN_DIR}/joint_protocol.dbc CACHE INTERNAL "")
set(TJC_PROTOCOL_DBC_FD ${TJC_PROTOCOL_GEN_DIR}/joint_protocol_fd.dbc CACHE INTERNAL "")
set(TJC_PROTOCOL_REFERENCE ${TJC_PROTOCOL_GEN_DIR}/PROTOCOL_REFERENCE.md CACHE INTERNAL "")

add_custom_command(
  OUTPUT ${TJC_PROTOCOL_HEADER} ${TJC_PROTOCOL_DBC} ${TJC_PROTOCOL_DBC_FD} ${TJC_PROTOCOL_REFERENCE}
  COMMAND ${Python3_EXECUTABLE} ${TJC_PROTOCOL_GENERATOR}
          --spec ${TJC_PROTOCOL_SPEC} --out-dir ${TJC_PROTOCOL_GEN_DIR}
          --dbc-nodes ${TJC_PROTOCOL_DBC_NODES}
  # write_if_changed keeps unchanged outputs' timestamps; touch so ninja sees them as rebuilt.
  COMMAND ${CMAKE_COMMAND} -E touch_nocreate ${TJC_PROTOCOL_HEADER} ${TJC_PROTOCOL_DBC}
          ${TJC_PROTOCOL_DBC_FD} ${TJC_PROTOCOL_REFERENCE}
  DEPENDS ${TJC_PROTOCOL_GENERATOR_SOURCES} ${TJC_PROTOCOL_SPEC}
  COMMENT "Generating the protocol codec, DBC files and reference from joint_protocol.toml"
  VERBATIM)
add_custom_target(tjc_protocol_generate
  DEPENDS ${TJC_PROTOCOL_HEADER} ${TJC_PROTOCOL_DBC} ${TJC_PROTOCOL_DBC_FD}
          ${TJC_PROTOCOL_REFERENCE})

# Header-only codec; the one source file compiles it with the project's warnings on every
# toolchain and holds compile-time checks of the spec.
add_library(tjc_protocol STATIC src/protocol_checks.cpp ${TJC_PROTOCOL_HEADER})
target_include_directories(tjc_protocol PUBLIC
  ${CMAKE_CURRENT_SOURCE_DIR}/include ${TJC_PROTOCOL_GEN_DIR})
target_compile_features(tjc_protocol PUBLIC cxx_std_20)
target_link_libraries(tjc_protocol PRIVATE tjc_warnings)
add_dependencies(tjc_protocol tjc_protocol_generate)

# Refresh the generated section of docs/PROTOCOL.md (a test fails while it is stale).
add_custom_target(protocol_update_docs
  COMMAND ${Python3_EXECUTABLE} ${TJC_PROTOCOL_GENERATOR} --spec ${TJC_PROTOCOL_SPEC}
          --update-docs ${PROJECT_SOURCE_DIR}/docs/PROTOCOL.md
  COMMENT "Refreshing the generated section of docs/PROTOCOL.md"
  VERBATIM)
