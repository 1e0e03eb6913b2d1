# The SocketCAN driver (a CanPort on a Linux CAN interface) and interface control through
# libsocketcan (bit rate, sample point, restart-ms, start/stop, state, error counters). Host only.
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(TJC_LIBSOCKETCAN QUIET IMPORTED_TARGET libsocketcan)
endif()
if(TARGET PkgConfig::TJC_LIBSOCKETCAN)
  set(tjc_libsocketcan PkgConfig::TJC_LIBSOCKETCAN)
else()
  find_path(TJC_LIBSOCKETCAN_INCLUDE_DIR libsocketcan.h)
  find_library(TJC_LIBSOCKETCAN_LIBRARY socketcan)
  if(NOT TJC_LIBSOCKETCAN_INCLUDE_DIR OR NOT TJC_LIBSOCKETCAN_LIBRARY)
    message(FATAL_ERROR "libsocketcan not found: apt-get install libsocketcan-dev "
                        "(scripts/bootstrap.sh installs it)")
  endif()
  add_library(tjc_libsocketcan_imported UNKNOWN IMPORTED)
  set_target_properties(tjc_libsocketcan_imported PROPERTIES
    IMPORTED_LOCATION ${TJC_LIBSOCKETCAN_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES ${TJC_LIBSOCKETCAN_INCLUDE_DIR})
  set(tjc_libsocketcan tjc_libsocketcan_imported)
endif()

add_library(tjc_socketcan STATIC src/socketcan_port.cpp src/socketcan_interface.cpp)
add_library(tjc::socketcan ALIAS tjc_socketcan)
target_include_directories(tjc_socketcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(tjc_socketcan PUBLIC cxx_std_20)
target_link_libraries(tjc_socketcan PUBLIC tjc_hal_interface ${tjc_libsocketcan}
                      PRIVATE tjc_warnings)
