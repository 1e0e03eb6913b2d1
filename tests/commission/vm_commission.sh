# VM test: commissioning over the real Linux CAN stack, joint_sil --can on vcan0 as the board.
#  A. Link locked, a joint unlike the paper's (n = 80 where the firmware believes 100): identify
#     over CAN fits it from the raw-tick stream, leaves the joint disabled with every parameter as
#     before; the same record read back from jointctl's --record log gives the same fit (the live
#     run fits its whole record as --from-log fits the log);
#     commission writes the tuned parameters, keeps them after a locked 2 Nm step on the joint (the
#     fault model's gear ratio becomes ~80).
#  B. Link free: calibrate measures the sensor offset and link zero the plant has, writes them
#     (not stored: no --param-store); identify refuses ("not locked") and changes nothing;
#     identify --link free gives n from the encoders and changes nothing.
#  C. Motor encoder mounted the wrong way: calibrate refuses, names the parameter, writes nothing.
# TCG runs joint_sil at 300-550 ticks/s beside jointctl, so every wait is bounded generously and
# the fit is held to looser bounds than the host tests (tests/commission/identify_cli_test.cpp):
# the flow and what is left on the joint are what this checks.
. /test/lib.sh
. /test/bus_lib.sh
echo 8388608 > /proc/sys/net/core/rmem_max
echo 8388608 > /proc/sys/net/core/rmem_default

# params_toml FILE: the joint's parameters as a file carries them (no header: it has no volatile
# fields, but keep only the tables).
params_toml() {
  timeout 120 jointctl --can vcan0 $JC_TIMEOUT params --format toml > /tmp/p.raw || fail "params: exit $?"
  grep -v '^#' /tmp/p.raw > "$1"
}
# param NAME: the value jointctl reads.
param() {
  timeout 30 jointctl --can vcan0 $JC_TIMEOUT param "$1" | awk '{ print $2 }'
}
# model_value FILE KEY
model_value() {
  awk -v k="[model.$2]" '$1 == k { f = 1; next } f && $1 == "value" { print $3; exit }' "$1"
}
# near A B REL: |A - B| <= REL * |B|
near() {
  awk -v a="$1" -v b="$2" -v r="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; m = b < 0 ? -b : b
                                             exit !(d <= r * m) }'
}
start_sil() {
  joint_sil $SIL_CONFIG --can vcan0 --node 1 "$@" > /tmp/sil.txt 2>&1 &
  sil=$!
  bg_add $sil
  wait_frame vcan0 181:7FF 30 "telemetry_fast of node 1"
}
stop_sil() {
  kill $sil
  wait_exit $sil 20 || fail "joint_sil exit status $?"
}

step "A: joint_sil, link locked, n = 80"
start_sil --link locked --plant /test/plant_n80.toml
params_toml /tmp/before.toml

step "A: identify over CAN, recorded"
mkdir -p /tmp/id /tmp/offline /tmp/com
timeout 400 jointctl --can vcan0 $JC_TIMEOUT --record /tmp/id.log identify --report /tmp/id \
  --no-plots > /tmp/id.txt 2>&1 || { rc=$?; cat /tmp/id.txt; fail "identify: exit $rc"; }
cat /tmp/id.txt
grep -q "the joint is left disabled, its parameters as before (read back)" /tmp/id.txt \
  || fail "identify did not read back the joint as it was"
n=$(model_value /tmp/id/model.toml gear_ratio)
jm=$(model_value /tmp/id/model.toml motor_inertia_kg_m2)
echo "identified over vcan: n $n (true 80), Jm $jm (true 3.33e-6)"
near "$n" 80 0.1 || fail "gear ratio $n, want 80 +- 10 %"
near "$jm" 3.33e-6 0.15 || fail "motor inertia $jm, want 3.33e-6 +- 15 %"
params_toml /tmp/after.toml
diff /tmp/before.toml /tmp/after.toml || fail "identify changed the joint's parameters"
expect_output "node 1: disabled" timeout 30 jointctl --can vcan0 $JC_TIMEOUT faults

step "A: the same record from the log"
kill -STOP $sil  # the fit gets the emulated CPU
timeout 120 jointctl identify --from-log /tmp/id.log --no-plots --report /tmp/offline \
  > /tmp/offline.txt 2>&1 || { rc=$?; cat /tmp/offline.txt; fail "identify --from-log: exit $rc"; }
cat /tmp/offline.txt
grep -q " 0 lines rejected" /tmp/offline.txt || fail "lines of jointctl's own log rejected"
for key in gear_ratio motor_inertia_kg_m2 joint_stiffness_nm_per_rad coulomb_nm; do
  live=$(model_value /tmp/id/model.toml $key)
  off=$(model_value /tmp/offline/model.toml $key)
  echo "$key: live $live, from the log $off"
  near "$off" "$live" 1e-7 || fail "$key from the log ($off) differs from the live fit ($live)"
done
kill -CONT $sil

step "A: commission over CAN writes the tuned parameters"
timeout 600 jointctl --can vcan0 $JC_TIMEOUT commission --coarse --no-plots --report /tmp/com \
  > /tmp/com.txt 2>&1 || { rc=$?; cat /tmp/com.txt; fail "commission: exit $rc"; }
cat /tmp/com.txt
grep -q "parameters written" /tmp/com.txt || fail "commission wrote nothing"
grep -Eq "on the joint: 2 Nm locked step, overshoot [0-9.]+ %" /tmp/com.txt \
  || fail "commission did not check the tuned parameters on the joint"
for f in model.toml tuned.toml report.md summary.json; do
  [ -s /tmp/com/$f ] || fail "commission: no $f"
done
g=$(param gear_ratio)
echo "gear_ratio on the joint after commission: $g"
near "$g" 80 0.1 || fail "the joint's gear_ratio is $g after commission, want ~80"
expect_output "node 1: disabled" timeout 30 jointctl --can vcan0 $JC_TIMEOUT faults
stop_sil

step "B: joint_sil, link free, sensor offset 0.3 Nm, link zero 0.1 rad"
start_sil --link free --plant /test/plant_offset.toml
step "B: calibrate over CAN (first: the link at rest where the plant puts it)"
timeout 300 jointctl --can vcan0 $JC_TIMEOUT calibrate --no-store \
  > /tmp/cal.txt 2>&1 || { rc=$?; cat /tmp/cal.txt; fail "calibrate: exit $rc"; }
cat /tmp/cal.txt
code=$(param torque_sensor_offset_code)
zero=$(param link_zero_offset_rad)
echo "after calibrate: torque_sensor_offset_code $code (0.3 Nm = 197 codes), link_zero_offset_rad $zero"
near "${code#-}" 197 0.1 || fail "offset code $code, want +-197"
near "${zero#-}" 0.1 0.05 || fail "link zero $zero, want +-0.1"
expect_output "node 1: disabled" timeout 30 jointctl --can vcan0 $JC_TIMEOUT faults
params_toml /tmp/before.toml
step "B: identify on the free link is refused"
mkdir -p /tmp/free
set +e
timeout 400 jointctl --can vcan0 $JC_TIMEOUT identify --report /tmp/free --no-plots \
  > /tmp/free.txt 2>&1; rc=$?
set -e
cat /tmp/free.txt
[ $rc -eq 1 ] || fail "identify on a free link: exit $rc, want 1"
grep -q "it is not locked (fixture?)" /tmp/free.txt || fail "identify does not say the link is free"
[ ! -e /tmp/free/model.toml ] || fail "identify wrote a model it could not fit"
params_toml /tmp/after.toml
diff /tmp/before.toml /tmp/after.toml || fail "the refused identify changed the joint's parameters"
expect_output "node 1: disabled" timeout 30 jointctl --can vcan0 $JC_TIMEOUT faults
step "B: the free-link run over CAN: n from the encoders"
mkdir -p /tmp/freerun
timeout 400 jointctl --can vcan0 $JC_TIMEOUT identify --link free --report /tmp/freerun \
  > /tmp/freerun.txt 2>&1 || { rc=$?; cat /tmp/freerun.txt; fail "identify --link free: exit $rc"; }
cat /tmp/freerun.txt
grep -q "its parameters as before (read back)" /tmp/freerun.txt \
  || fail "identify --link free did not read back the joint as it was"
n=$(sed -n '/^\[free.gear_ratio\]/,/^value/s/^value = //p' /tmp/freerun/free.toml)
echo "free run: gear ratio $n (the plant's 100)"
near "$n" 100 0.05 || fail "free run: n = $n, want ~100"
params_toml /tmp/after.toml
diff /tmp/before.toml /tmp/after.toml || fail "the free run changed the joint's parameters"
expect_output "node 1: disabled" timeout 30 jointctl --can vcan0 $JC_TIMEOUT faults

stop_sil

step "C: motor encoder the wrong way round: calibrate refuses"
start_sil --link free --plant /test/plant_inverted.toml
params_toml /tmp/before.toml
set +e
timeout 300 jointctl --can vcan0 $JC_TIMEOUT calibrate --no-store \
  > /tmp/inv.txt 2>&1; rc=$?
set -e
cat /tmp/inv.txt
[ $rc -eq 1 ] || fail "calibrate with an inverted motor encoder: exit $rc, want 1"
grep -q "motor_encoder_inverted = true" /tmp/inv.txt || fail "calibrate does not name the fix"
params_toml /tmp/after.toml
diff /tmp/before.toml /tmp/after.toml || fail "the refused calibrate changed the joint's parameters"
# The drive is off. With the motor encoder the wrong way round the restored deflection check sees
# the sensors disagree, and the joint may latch deflection_mismatch: that is the check working.
out=$(timeout 30 jointctl --can vcan0 $JC_TIMEOUT faults 2>&1) || true
echo "$out"
echo "$out" | grep -Eq "node 1: (disabled|fault)" || fail "the joint's drive is not off"
stop_sil
step "done"
