# pytest (Debian's python3-pytest) on the tjc package against the SIL, through ctest (label
# python): the API, its exceptions and with-block, backup/restore with jointctl and joint_sil's
# keys, and the examples (examples/python/, their PNGs in this build directory).
if(NOT TARGET tjc_python_core)
  return()  # no pybind11, or a sanitizer build (tools/python/CMakeLists.txt says why)
endif()
set(tjc_pytest_env
  PYTHONPATH=${TJC_PYTHON_BUILD_DIR}
  TJC_JOINTCTL=$<TARGET_FILE:jointctl>
  TJC_JOINT_SIL=$<TARGET_FILE:joint_sil>
  TJC_EXAMPLES=${PROJECT_SOURCE_DIR}/examples/python
  TJC_OUTPUT_DIR=${CMAKE_CURRENT_BINARY_DIR})
foreach(part api config examples)
  add_test(NAME python.${part}
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
            ${CMAKE_CURRENT_SOURCE_DIR}/test_${part}.py)
  set_tests_properties(python.${part} PROPERTIES LABELS python TIMEOUT 300
                       ENVIRONMENT "${tjc_pytest_env}")
endforeach()

# The same package over the Linux CAN stack, in the SocketCAN VM (label vm): pytest in the
# host's python3 (the host's /usr and this build, read-only: HOST_FS) against joint_sil --can.
if(TARGET tjc::socketcan AND TARGET joint_sil)
  file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/vm_python.env CONTENT
       "TJC_PYTHONPATH=${TJC_PYTHON_BUILD_DIR}
TJC_VCAN_TEST=${CMAKE_CURRENT_SOURCE_DIR}/test_vcan.py
")
  tjc_add_vm_test(NAME python_vcan SCRIPT vm_python.sh PROGRAMS joint_sil HOST_FS
                  FILES ${CMAKE_CURRENT_BINARY_DIR}/vm_python.env=/test/python.env
                        ${PROJECT_SOURCE_DIR}/tests/bus_tools/vm_joint.toml=/test/vm_joint.toml
                        ${PROJECT_SOURCE_DIR}/tests/bus_tools/bus_lib.sh=/test/bus_lib.sh
                  LABELS python TIMEOUT 480)  # a run: 30-45 s, 240 s at TJC_VM_SLOWDOWN=5
  if(TEST vm.python_vcan)
    add_dependencies(vm_python_vcan tjc_python)  # the module the guest imports
  endif()
  # Benchmark (not a test): cmake --build <dir> --target run_vm_python_bench
  file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/vm_python_bench.env CONTENT
       "TJC_PYTHONPATH=${TJC_PYTHON_BUILD_DIR}
TJC_PYTHON_BENCH=${PROJECT_SOURCE_DIR}/bench/python_bench.py
TJC_JOINTCTL=$<TARGET_FILE:jointctl>
")
  tjc_add_vm_run(NAME python_bench SCRIPT vm_python_bench.sh PROGRAMS joint_sil HOST_FS
                 FILES ${CMAKE_CURRENT_BINARY_DIR}/vm_python_bench.env=/test/python.env
                       ${PROJECT_SOURCE_DIR}/tests/bus_tools/vm_joint.toml=/test/vm_joint.toml
                       ${PROJECT_SOURCE_DIR}/tests/bus_tools/bus_lib.sh=/test/bus_lib.sh
                 TIMEOUT 480)
  if(TARGET run_vm_python_bench)
    add_dependencies(run_vm_python_bench tjc_python jointctl)
  endif()
endif()
