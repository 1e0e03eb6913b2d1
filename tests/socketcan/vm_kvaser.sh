# VM test: libsocketcan and the driver on two emulated SJA1000 controllers (kvaser_pci: can0, can1).
. /test/lib.sh
step "canif reports the fresh controllers"
expect_output "can0: down, state stopped" canif can0
step "canif configures and starts can0 and can1"
# 500 kbit/s from the SJA1000's 8 MHz clock is 16 time quanta: the kernel takes the nearest
# sample point at or below 0.8, 12/16 = 0.750.
expect_output "can0: up, state error_active, bitrate 500000 bit/s, sample point 0.750" \
  canif can0 --bitrate 500000 --sample-point 0.8 --restart-ms 100 --up
expect_output "restart-ms 100" canif can0
expect_output "can1: up, state error_active, bitrate 500000" canif can1 --bitrate 500000 --up
step "canif changes the bit rate of a running interface (stop, set, start)"
expect_output "can1: up, state error_active, bitrate 1000000" canif can1 --bitrate 1000000
expect_output "can1: up, state error_active, bitrate 500000" canif can1 --bitrate 500000
step "canif: errors and exit codes"
set +e
canif can0 --sample-point 0.8; [ $? -eq 2 ] || fail "--sample-point without --bitrate: want exit 2"
canif can9; [ $? -eq 3 ] || fail "missing interface: want exit 3"
canif lo --up; [ $? -eq 3 ] || fail "not CAN: want exit 3"
canif vcan0 --bitrate 500000; [ $? -eq 1 ] || fail "bit rate on vcan: want exit 1"
canif vcan0 --up >/dev/null 2>&1  # vcan back up after the refused change
set -e
step "frames can0 -> can1 through can-utils"
r0=$(can_receivers can1)
canprobe recv can1 2 10000 > /tmp/r.txt &
p=$!
wait_receivers can1 "$r0" 20
cansend can0 123#11223344
cansend can0 1FFFFFFF#
wait $p || fail "can1 did not receive 2 frames"
printf '123#11223344\n1FFFFFFF#\n' | diff - /tmp/r.txt || fail "frames differ"
step "driver and libsocketcan (gtest)"
test_socketcan_kvaser --gtest_fail_fast --gtest_brief=1
step "done"
