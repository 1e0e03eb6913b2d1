# hil_bench --target can against joint_sil on vcan0: a scenario over the real Linux CAN stack
# passes, JUnit and the candump log of the run come out, a scenario that needs the SIL's fault
# injection is skipped (not failed), and the joint is left disabled.
. /test/lib.sh
. /test/bus_lib.sh
echo 8388608 > /proc/sys/net/core/rmem_max
echo 8388608 > /proc/sys/net/core/rmem_default

step "joint_sil: node 1 on vcan0"
joint_sil $SIL_CONFIG --can vcan0 --node 1 > /tmp/sil.txt 2>&1 &
sil=$!
bg_add $sil
wait_frame vcan0 181:7FF 30 "telemetry_fast of node 1"

step "hil_bench --target can: the smoke scenario passes, the overload scenario is skipped"
rc=0
timeout 120 hil_bench --target can --can vcan0 --node 1 --quiet --junit /tmp/bench.xml \
  --log /tmp/bench.log /test/bench_smoke.toml /test/overload.toml || rc=$?
cat /tmp/bench.xml
[ "$rc" -eq 0 ] || fail "hil_bench exit $rc"
grep -q 'tests="2" failures="0" errors="0" skipped="1"' /tmp/bench.xml \
  || fail "JUnit: expected 2 tests, 1 skipped, none failed"
grep -q '<testcase classname="hil_bench" name="vm-smoke"' /tmp/bench.xml || fail "no vm-smoke testcase"

step "the run's candump log decodes, with setpoints sent and telemetry received"
can_replay decode /tmp/bench.log -o /tmp/bench.csv > /tmp/decode.txt 2>&1 \
  || { cat /tmp/decode.txt; fail "can_replay decode of hil_bench's log"; }
grep -q ',torque_setpoint,torque_nm,1.5,' /tmp/bench.csv || fail "no 1.5 Nm setpoint in the log"
grep -q ',telemetry_fast,joint_torque_nm,' /tmp/bench.csv || fail "no telemetry in the log"

step "the joint is left disabled"
out=$(timeout 30 jointctl --can vcan0 $JC_TIMEOUT --node 1 faults) || fail "jointctl faults: exit $?"
echo "$out"
echo "$out" | grep -q "node 1: disabled" || fail "expected the joint disabled after the run"

step "a target that does not answer: exit 3"
rc=0
timeout 60 hil_bench --target can --can vcan0 --node 9 --quiet /test/bench_smoke.toml || rc=$?
[ "$rc" -eq 3 ] || fail "hil_bench against a missing node: exit $rc, expected 3"
