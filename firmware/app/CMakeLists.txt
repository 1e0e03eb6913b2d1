# The joint application: the 1 kHz tick, modes, limits, faults, telemetry, the CAN endpoint and the
# parameter persistence. Templates over the HAL bundle and the scalar; configuration validation
# compiled here. tjc_storage: param_persistence.hpp and param_store_flow.hpp are the store's users.
add_library(tjc_app STATIC src/joint_config.cpp)
target_include_directories(tjc_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tjc_app PUBLIC tjc_control tjc_protocol tjc_hal_interface tjc_storage
                      PRIVATE tjc_warnings)
# firmware_version parameter: major << 16 | minor << 8 | patch of the project.
math(EXPR tjc_firmware_version
     "(${PROJECT_VERSION_MAJOR} << 16) | (${PROJECT_VERSION_MINOR} << 8) | ${PROJECT_VERSION_PATCH}"
     OUTPUT_FORMAT HEXADECIMAL)
target_compile_definitions(tjc_app PUBLIC TJC_FIRMWARE_VERSION=${tjc_firmware_version}u)

# Host only: every member of the templates above instantiated once (lint/instances.cpp), so the
# host build compiles these headers with the project's warnings and scripts/lint.sh reads them.
if(NOT CMAKE_CROSSCOMPILING)
  add_library(tjc_app_instances OBJECT lint/instances.cpp)
  target_link_libraries(tjc_app_instances PRIVATE tjc_app tjc_warnings)
endif()
