# VM test: pytest (tests/python/test_vcan.py) in the host's python3 with this build's tjc module,
# over vcan0 against joint_sil (node 1) on the guest's kernel. The host's /usr and this project's
# folders are mounted read-only at /host (HOST_FS); /test/python.env names the paths.
. /test/lib.sh
. /test/bus_lib.sh  # SIL_CONFIG (/test/vm_joint.toml), bg_add, wait_frame
. /test/python.env
echo 8388608 > /proc/sys/net/core/rmem_max
echo 8388608 > /proc/sys/net/core/rmem_default

step "joint_sil: node 1 on vcan0"
joint_sil $SIL_CONFIG --can vcan0 --node 1 > /tmp/sil.txt 2>&1 &
bg_add $!
wait_frame vcan0 181:7FF 30 "telemetry_fast of node 1" /tmp/sil.txt

# One Python start only: importing numpy over 9p is most of the run (8 s idle, 60-80 s at
# TJC_VM_SLOWDOWN=5); test_vcan.py checks that the tjc it imported is this build's.
step "pytest over vcan0, the host's python3 in the chroot"
chroot /host /usr/bin/env PYTHONPATH="$TJC_PYTHONPATH" TJC_VCAN=vcan0 HOME=/tmp \
  timeout 240 /usr/bin/python3 -m pytest -q --color=no -p no:cacheprovider "$TJC_VCAN_TEST" ||
  { cat /tmp/sil.txt; fail "pytest over vcan0"; }
