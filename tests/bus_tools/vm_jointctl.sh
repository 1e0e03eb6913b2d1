# VM test: joint_sil (nodes 1 and 2) on vcan0 as the joint boards, jointctl commanding node 1
# through a torque step and a position move while candump -L (can-utils) records the bus; the
# project's can_replay decode of candump's recording must show exactly what jointctl received and
# sent (bus_lib.sh: check_recording). Then list, params, latency and the exit codes on vcan.
. /test/lib.sh
. /test/bus_lib.sh
# Socket buffers with room for the emulator's scheduling gaps (a process of the single emulated
# CPU can be off it for 100 ms+; 200 kB default is ~250 frames): the checks are about what the
# tools record, not about TCG's scheduling.
echo 8388608 > /proc/sys/net/core/rmem_max
echo 8388608 > /proc/sys/net/core/rmem_default

step "joint_sil: nodes 1 and 2 on vcan0"
joint_sil $SIL_CONFIG --can vcan0 --node 1,2 > /tmp/sil.txt 2>&1 &
sil=$!
bg_add $sil
wait_frame vcan0 181:7FF 30 "telemetry_fast of node 1"
wait_frame vcan0 182:7FF 10 "telemetry_fast of node 2"

step "jointctl list finds both joints"
out=$(timeout 30 jointctl --can vcan0 $JC_TIMEOUT list) || fail "jointctl list: exit $?"
echo "$out"
for n in 1 2; do
  echo "$out" | grep -Eq "^ +$n  1\.[0-9]+ +0x[0-9a-f]{8}  no +yes +disabled$" \
    || fail "jointctl list: no line for node $n"
done
[ "$(echo "$out" | wc -l)" -eq 3 ] || fail "jointctl list: expected the header and 2 joints"

step "torque step on node 1: 2 Nm for 2 s, candump recording"
candump_start /tmp/bus1.log
timeout 60 jointctl --can vcan0 $JC_TIMEOUT --node 1 --record /tmp/jc1.log --telemetry /tmp/jc1.csv \
  mode torque enable torque 2 --hold 2 disable || fail "jointctl torque step: exit $?"
stop_bg $TJC_DUMP
kill -STOP $sil  # the checks get the emulated CPU (joint_sil skips the stopped periods)
check_recording torque /tmp/jc1.log /tmp/jc1.csv /tmp/bus1.log
# The setpoints on the bus carry 2 Nm. jointctl sends 500/s on an idle machine; under TCG the
# emulated CPU runs joint_sil, candump and jointctl at a fraction of real time (measured: 60-250
# setpoints in 0.5 s on a lightly loaded host), so the count is reported and only a floor is
# asserted; the 2 s hold keeps it above the floor at a 5x slowdown.
n=$(count_rows /tmp/torque.bus.csv torque_setpoint torque_nm 2)
all=$(awk -F, '$5 == "torque_setpoint" && $6 == "torque_nm"' /tmp/torque.bus.csv | wc -l)
echo "torque_setpoint on the bus: $n of $all with torque_nm = 2"
[ "$n" -ge 20 ] && [ "$n" -eq "$all" ] || fail "torque setpoints on the bus: $n of $all at 2 Nm"
# The joint followed: the mean joint torque over the second half of its enabled torque-mode
# telemetry is near 2 Nm (the SIL overshoots to ~2.9 Nm and is within 2 +- 0.3 Nm after 0.1 s
# of joint time; joint_sil may run 10-20x slower than real time under TCG on a loaded host, so
# the hold is 2 s of wall time and the bounds are wide: a joint that never got the setpoints
# stays near 0).
awk -F, '$2 == 1 && $3 == "enabled" && $4 == "torque" { v[++n] = $5 }
  END { if (n < 20) { print "only " n " enabled torque rows"; exit 1 }
        for (i = int(n / 2) + 1; i <= n; ++i) { s += v[i]; ++k }
        printf "node 1: %d rows enabled in torque mode, mean joint torque of the last %d: %.3f Nm\n", n, k, s / k
        exit (s / k < 1.0 || s / k > 3.0) }' /tmp/jc1.csv || fail "the joint did not follow the torque step"
kill -CONT $sil

step "position move on node 1: 0.3 rad for 3 s, candump recording"
candump_start /tmp/bus2.log
timeout 60 jointctl --can vcan0 $JC_TIMEOUT --node 1 --record /tmp/jc2.log --telemetry /tmp/jc2.csv \
  mode position enable position 0.3 --hold 3 disable || fail "jointctl position move: exit $?"
stop_bg $TJC_DUMP
kill -STOP $sil
check_recording position /tmp/jc2.log /tmp/jc2.csv /tmp/bus2.log
n=$(count_rows /tmp/position.bus.csv position_setpoint angle_rad 0.3)
all=$(awk -F, '$5 == "position_setpoint" && $6 == "angle_rad"' /tmp/position.bus.csv | wc -l)
echo "position_setpoint on the bus: $n of $all with angle_rad = 0.3"
[ "$n" -ge 40 ] && [ "$n" -eq "$all" ] || fail "position setpoints on the bus: $n of $all at 0.3 rad"
enabled=$(awk -F, '$2 == 1 && $3 == "enabled" && $4 == "position"' /tmp/jc2.csv | wc -l)
echo "node 1: $enabled telemetry rows enabled in position mode"
[ "$enabled" -ge 50 ] || fail "node 1 was not enabled in position mode for the hold"
kill -CONT $sil

step "params and latency"
timeout 120 jointctl --can vcan0 $JC_TIMEOUT --node 2 params > /tmp/params.txt || fail "params: exit $?"
grep -E "^pi_kp +[0-9.]+" /tmp/params.txt || fail "params: no pi_kp"
[ "$(wc -l < /tmp/params.txt)" -ge 40 ] || fail "params: only $(wc -l < /tmp/params.txt) lines"
expect_output "100 of 100 answered" timeout 60 jointctl --can vcan0 --node 1 $JC_TIMEOUT \
  latency -c 100 --interval 2

step "exit codes on vcan"
ip link add dev vcan1 type vcan  # left down
set +e
timeout 30 jointctl --can vcan0 --node 9 enable 2> /tmp/err.txt; rc=$?
cat /tmp/err.txt
[ $rc -eq 3 ] || fail "no such node: exit $rc, want 3"
timeout 30 jointctl --can vcan1 list 2> /tmp/err.txt; rc=$?
cat /tmp/err.txt
[ $rc -eq 6 ] || fail "interface down: exit $rc, want 6"
grep -q "down" /tmp/err.txt || fail "interface down: the message does not say so"
timeout 30 jointctl --can vcan7 list 2> /tmp/err.txt; rc=$?
cat /tmp/err.txt
[ $rc -eq 6 ] || fail "no such interface: exit $rc, want 6"
timeout 30 jointctl --can lo list 2> /tmp/err.txt; rc=$?
cat /tmp/err.txt
[ $rc -eq 6 ] || fail "not a CAN interface: exit $rc, want 6"
timeout 30 jointctl --can vcan0 --node 1 record -d 0.1 -o /nonexistent/x.log 2> /tmp/err.txt; rc=$?
cat /tmp/err.txt
[ $rc -eq 9 ] || fail "record to an impossible file: exit $rc, want 9 (output file)"
set -e

step "joint_sil stops on SIGTERM with no transmit failures"
kill $sil
wait_exit $sil 10 || fail "joint_sil exit status $?"
cat /tmp/sil.txt
grep -q "tx failures 0" /tmp/sil.txt || fail "joint_sil did not report its counters"
! grep -Eq "tx failures [1-9]" /tmp/sil.txt || fail "joint_sil could not send every frame"
step "done"
