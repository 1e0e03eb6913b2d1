# The SocketCAN driver, the parts that run without CAN in the kernel (the real socket: tests/vm).
find_package(Threads REQUIRED)
if(NOT TARGET tjc_socketcan)
  return()
endif()
add_executable(test_socketcan socketcan_host_test.cpp)
target_link_libraries(test_socketcan PRIVATE tjc_socketcan GTest::gtest_main tjc_warnings)
gtest_discover_tests(test_socketcan TEST_PREFIX "socketcan." PROPERTIES LABELS socketcan)

# In the VM (label vm; cmake/VmTest.cmake): the driver on a real kernel.
add_executable(test_socketcan_vcan socketcan_vcan_test.cpp)
target_link_libraries(test_socketcan_vcan PRIVATE tjc_socketcan GTest::gtest_main tjc_warnings)
add_executable(canprobe canprobe.cpp)
target_link_libraries(canprobe PRIVATE tjc_socketcan tjc_warnings)

tjc_add_vm_test(NAME socketcan_vcan SCRIPT vm_vcan.sh
                PROGRAMS test_socketcan_vcan canprobe TIMEOUT 60)

add_executable(test_socketcan_kvaser socketcan_kvaser_test.cpp)
target_link_libraries(test_socketcan_kvaser PRIVATE tjc_socketcan GTest::gtest_main tjc_warnings)
tjc_add_vm_test(NAME socketcan_kvaser SCRIPT vm_kvaser.sh KVASER
                PROGRAMS test_socketcan_kvaser canprobe canif TIMEOUT 120)

# canbusload (can-utils) against the project's bus-load calculator (tools/busload).
if(TARGET tjc_busload)
  add_executable(busload_pattern busload_pattern.cpp)
  target_link_libraries(busload_pattern PRIVATE tjc_socketcan tjc_busload tjc_protocol tjc_warnings)
  tjc_add_vm_test(NAME socketcan_canbusload SCRIPT vm_canbusload.sh PROGRAMS busload_pattern
                  TIMEOUT 60)
endif()

# Benchmark in the VM (not a test): cmake --build <dir> --target run_vm_socketcan_bench
add_executable(socketcan_bench socketcan_bench.cpp)
target_link_libraries(socketcan_bench PRIVATE tjc_socketcan tjc_warnings Threads::Threads)
tjc_add_vm_run(NAME socketcan_bench SCRIPT vm_bench.sh PROGRAMS socketcan_bench TIMEOUT 60)
