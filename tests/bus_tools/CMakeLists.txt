# The host tools on a real Linux CAN stack, in the VM (label vm; cmake/VmTest.cmake,
# tests/vm/README.md): joint_sil as the joint boards on vcan0, jointctl commanding them, candump
# and canbusload (can-utils) watching, can_replay and busload from the project checking.
if(NOT TARGET tjc::socketcan OR NOT TARGET joint_sil OR NOT TARGET jointctl
   OR NOT TARGET can_replay OR NOT TARGET busload)
  return()
endif()
set(bus_lib ${CMAKE_CURRENT_SOURCE_DIR}/bus_lib.sh=/test/bus_lib.sh
            ${CMAKE_CURRENT_SOURCE_DIR}/vm_joint.toml=/test/vm_joint.toml)

# jointctl through a torque step and a position move, candump's recording decoded by can_replay
# against jointctl's own --record log and --telemetry CSV; list, params, latency, exit codes.
# The TIMEOUTs are 2.5-3x a run at TJC_VM_SLOWDOWN=5 (tests/vm/README.md) or beside two
# CPU-bound processes on a busy 2-core host (jointctl_vcan: 65 and 81 s).
tjc_add_vm_test(NAME jointctl_vcan SCRIPT vm_jointctl.sh
                PROGRAMS joint_sil jointctl can_replay FILES ${bus_lib} TIMEOUT 200)
# The same on CAN FD.
tjc_add_vm_test(NAME jointctl_vcan_fd SCRIPT vm_jointctl_fd.sh
                PROGRAMS joint_sil jointctl can_replay FILES ${bus_lib} TIMEOUT 160)
# canbusload against the bus-load calculator on 4 running SIL joints.
tjc_add_vm_test(NAME sil_canbusload SCRIPT vm_sil_canbusload.sh
                PROGRAMS joint_sil busload FILES ${bus_lib} TIMEOUT 120)

# Benchmark (not a test): cmake --build <dir> --target run_vm_bus_tools_bench
tjc_add_vm_run(NAME bus_tools_bench SCRIPT vm_bench.sh PROGRAMS joint_sil jointctl
               FILES ${bus_lib} TIMEOUT 120)

# hil_bench --target can against joint_sil: a scenario over SocketCAN, JUnit, the run's log,
# skipping what needs the SIL, exit 3 for a node that does not answer.
if(TARGET hil_bench)
  tjc_add_vm_test(NAME hil_bench_vcan SCRIPT vm_hil_bench.sh
                  PROGRAMS joint_sil jointctl hil_bench can_replay
                  FILES ${bus_lib} ${CMAKE_CURRENT_SOURCE_DIR}/bench_smoke.toml=/test/bench_smoke.toml
                        ${PROJECT_SOURCE_DIR}/tools/hil_bench/scenarios/overload.toml=/test/overload.toml
                  TIMEOUT 90)
endif()
