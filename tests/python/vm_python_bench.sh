# VM run (not a test): bench/python_bench.py --vcan vcan0, the echo round trip from Python (the
# host's python3 and this build's tjc in a chroot over HOST_FS) against jointctl's, both against
# joint_sil --can vcan0 --node 1 on the guest's kernel. Numbers: docs/PERFORMANCE.md ("Python").
. /test/lib.sh
. /test/bus_lib.sh  # SIL_CONFIG (/test/vm_joint.toml), bg_add, wait_frame
. /test/python.env
step "joint_sil: node 1 on vcan0"
joint_sil $SIL_CONFIG --can vcan0 --node 1 > /tmp/sil.txt 2>&1 &
bg_add $!
wait_frame vcan0 181:7FF 30 "telemetry_fast of node 1" /tmp/sil.txt

step "bench/python_bench.py --vcan vcan0 (host python3 and this build's jointctl, in the chroot)"
chroot /host /usr/bin/env PYTHONPATH="$TJC_PYTHONPATH" HOME=/tmp \
  timeout 400 /usr/bin/python3 "$TJC_PYTHON_BENCH" --vcan vcan0 "$TJC_JOINTCTL" ||
  { cat /tmp/sil.txt; fail "python_bench.py --vcan vcan0"; }
step "done"
