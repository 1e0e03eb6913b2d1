# VM run (not a test): bench/python_bench.py --vcan vcan0, the echo round trip from Python (the
# host's python3 and this build's tjc in a chroot over HOST_FS) against jointctl's, both against
# joint_sil --can vcan0 --node 1 on the guest's kernel. Numbers: docs/PERFORMANCE.md ("Python").
. /test/lib.sh
. /test/python.env
step "joint_sil: node 1 on vcan0"
joint_sil --config /test/vm_joint.toml --can vcan0 --node 1 > /tmp/sil.txt 2>&1 &
sil=$!
trap 'kill $sil 2>/dev/null || true' EXIT
n=0
until timeout 5 candump -n 1 vcan0,181:7FF > /dev/null 2>&1; do
  n=$((n + 1))
  [ $n -le 6 ] || { cat /tmp/sil.txt; fail "no telemetry_fast of node 1 within 30 s"; }
done

step "bench/python_bench.py --vcan vcan0 (host python3 and this build's jointctl, in the chroot)"
chroot /host /usr/bin/env PYTHONPATH="$TJC_PYTHONPATH" HOME=/tmp \
  timeout 400 /usr/bin/python3 "$TJC_PYTHON_BENCH" --vcan vcan0 "$TJC_JOINTCTL" ||
  { cat /tmp/sil.txt; fail "python_bench.py --vcan vcan0"; }
step "done"
