# VM test: the same on CAN FD (vcan0, MTU 72): joint_sil --fd (nodes 1 and 2), jointctl --fd
# commanding node 1 through a torque step with candump -L recording; can_replay's decode of the
# recording against jointctl's --record log and --telemetry CSV (bus_lib.sh: check_recording),
# every frame in the FD layouts; list, latency; a classic host hears nothing from FD joints.
. /test/lib.sh
. /test/bus_lib.sh
# Socket buffers with room for the emulator's scheduling gaps (a process of the single emulated
# CPU can be off it for 100 ms+; 200 kB default is ~250 frames): the checks are about what the
# tools record, not about TCG's scheduling.
echo 8388608 > /proc/sys/net/core/rmem_max
echo 8388608 > /proc/sys/net/core/rmem_default

step "joint_sil --fd: nodes 1 and 2 on vcan0"
joint_sil $SIL_CONFIG --can vcan0 --node 1,2 --fd > /tmp/sil.txt 2>&1 &
sil=$!
bg_add $sil
wait_frame vcan0 181:7FF 30 "telemetry_fast of node 1"
wait_frame vcan0 182:7FF 10 "telemetry_fast of node 2"

step "jointctl --fd list: both joints, FD capable"
out=$(timeout 30 jointctl --can vcan0 --fd $JC_TIMEOUT list) || fail "jointctl list: exit $?"
echo "$out"
for n in 1 2; do
  echo "$out" | grep -Eq "^ +$n  1\.[0-9]+ +0x[0-9a-f]{8}  yes +yes +disabled$" \
    || fail "jointctl list: node $n missing or not FD"
done

step "torque step on node 1 over CAN FD, candump recording"
candump_start /tmp/bus.log
timeout 60 jointctl --can vcan0 --fd $JC_TIMEOUT --node 1 --record /tmp/jc.log --telemetry /tmp/jc.csv \
  mode torque enable torque 2 --hold 2 disable || fail "jointctl torque step: exit $?"
stop_bg $TJC_DUMP
kill -STOP $sil  # the checks get the emulated CPU (joint_sil skips the stopped periods)
check_recording fd /tmp/jc.log /tmp/jc.csv /tmp/bus.log
# Every frame of the run is FD (candump: "id##<flags>"; the kernel sets CANFD_FDF = 4), in both.
classic=$(grep -vc '##' /tmp/jc.log || true)
[ "$classic" -eq 0 ] || fail "$classic classic frames in jointctl's FD run"
classic=$(grep -vc '##' /tmp/bus.log || true)
[ "$classic" -eq 0 ] || fail "$classic classic frames on the FD bus"
# The FD telemetry_fast layout (12 bytes) carries the motor torque and the DOB estimate.
n=$(awk -F, '$5 == "telemetry_fast" && $6 == "dob_estimate_nm"' /tmp/fd.bus.csv | wc -l)
echo "telemetry_fast frames with the FD-only dob_estimate_nm: $n"
[ "$n" -ge 100 ] || fail "FD telemetry_fast without its FD signals"
n=$(count_rows /tmp/fd.bus.csv torque_setpoint torque_nm 2)
all=$(awk -F, '$5 == "torque_setpoint" && $6 == "torque_nm"' /tmp/fd.bus.csv | wc -l)
echo "torque_setpoint on the bus: $n of $all with torque_nm = 2"
[ "$n" -ge 20 ] && [ "$n" -eq "$all" ] || fail "torque setpoints on the bus: $n of $all at 2 Nm"
kill -CONT $sil

step "latency over CAN FD"
expect_output "100 of 100 answered" timeout 60 jointctl --can vcan0 --fd --node 1 $JC_TIMEOUT \
  latency -c 100 --interval 2

step "a classic host hears nothing from FD joints: no answer (exit 3)"
set +e
timeout 30 jointctl --can vcan0 list; rc=$?
set -e
[ $rc -eq 3 ] || fail "classic jointctl on an FD bus: exit $rc, want 3"

kill $sil
wait_exit $sil 10 || fail "joint_sil exit status $?"
cat /tmp/sil.txt
! grep -Eq "tx failures [1-9]" /tmp/sil.txt || fail "joint_sil could not send every frame"
step "done"
