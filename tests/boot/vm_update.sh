# VM test: jointctl update of a full 64 KiB image to a joint_sil joint with a bootloader
# (--boot-flash) over vcan0, classic and CAN FD: an empty slot takes the first image; an update
# whose joint loses power half way (joint_sil killed) leaves the bootloader (no_image) at the next
# start, and the same update then completes; the new version answers each time.
. /test/lib.sh
. /test/bus_lib.sh
echo 8388608 > /proc/sys/net/core/rmem_max
echo 8388608 > /proc/sys/net/core/rmem_default

start_sil() {  # start_sil LOG [--fd]
  joint_sil $SIL_CONFIG --can vcan0 --node 1 --boot-flash /tmp/boot1.flash $2 > "$1" 2>&1 &
  sil=$!
  bg_add $sil
  wait_frame vcan0 581:7FF 30 "update_status of node 1"
}

step "jointctl update --inspect"
expect_output "firmware: +1\.0\.1" jointctl update --inspect /test/v1.bin

step "joint_sil with an empty slot: its bootloader announces itself"
start_sil /tmp/sil1.txt
grep -q "boot: bootloader (no_image)" /tmp/sil1.txt || { cat /tmp/sil1.txt; fail "not in its bootloader"; }

step "update the empty slot to 1.0.1 (classic CAN)"
expect_output "node 1: updated to 1\.0\.1" timeout 150 jointctl --can vcan0 update /test/v1.bin \
  --node 1 --window 8

step "update to 1.0.2, the joint's power cut half way"
timeout 150 jointctl --can vcan0 update /test/v2.bin --node 1 --window 8 > /tmp/u2.txt 2>&1 &
jc=$!
bg_add $jc
n=0
until grep -q "sending  50 %" /tmp/u2.txt; do
  n=$((n + 1))
  [ "$n" -le 1200 ] || { cat /tmp/u2.txt; fail "the update did not get half way"; }
  sleep 0.1
done
kill -KILL $sil
set +e
wait_exit $jc 60; rc=$?
set -e
cat /tmp/u2.txt
[ $rc -ne 0 ] || fail "the interrupted update reported success"

step "power back: the bootloader keeps control (no image), the update completes"
start_sil /tmp/sil2.txt
grep -q "boot: bootloader (no_image)" /tmp/sil2.txt || { cat /tmp/sil2.txt; fail "not in its bootloader"; }
expect_output "node 1: updated to 1\.0\.2" timeout 150 jointctl --can vcan0 update /test/v2.bin \
  --node 1 --window 8
kill $sil
wait_exit $sil 10 || true

step "CAN FD: update to 1.0.3"
start_sil /tmp/sil3.txt --fd
grep -q "boot: application" /tmp/sil3.txt || { cat /tmp/sil3.txt; fail "1.0.2 did not start"; }
expect_output "node 1: updated to 1\.0\.3" timeout 150 jointctl --can vcan0 --fd update \
  /test/v3.bin --node 1 --window 8
kill $sil
