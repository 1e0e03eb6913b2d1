# In-process virtual CAN bus (a CanPort backend) for tests and the SIL: virtual clock, latency,
# loss, arbitration, bus occupancy, injected faults. Host only.
add_library(tjc_virtual_can STATIC src/virtual_can_bus.cpp)
add_library(tjc::virtual_can ALIAS tjc_virtual_can)
target_include_directories(tjc_virtual_can PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(tjc_virtual_can PUBLIC cxx_std_20)
target_link_libraries(tjc_virtual_can PUBLIC tjc_hal_interface PRIVATE tjc_warnings)
