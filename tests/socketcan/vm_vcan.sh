# VM test: the SocketCAN driver on vcan0 (socketcan_vcan_test), then interop with can-utils.
. /test/lib.sh
step "driver on vcan0 (gtest, stops at the first failure)"
test_socketcan_vcan --gtest_fail_fast --gtest_brief=1

step "cansend -> driver, driver -> candump"
r0=$(can_receivers vcan0)
canprobe recv vcan0 3 10000 > /tmp/recv.txt &
probe=$!
wait_receivers vcan0 "$r0" 20
cansend vcan0 123#DEADBEEF
cansend vcan0 1ABCDEF0#0102
cansend vcan0 456##1112233445566778899AABBCC
wait $probe || fail "canprobe recv did not get 3 frames within 10 s"
cat /tmp/recv.txt
printf '123#DEADBEEF\n1ABCDEF0#0102\n456##1112233445566778899AABBCC\n' > /tmp/want.txt
diff /tmp/want.txt /tmp/recv.txt || fail "frames from cansend differ"

r0=$(can_receivers vcan0)
timeout 20 candump -L -n 2 vcan0 > /tmp/dump.txt &
dump=$!
wait_receivers vcan0 "$r0" 20
canprobe send vcan0 7FF#0011223344556677 12345678##00A0B0C0D0E0F101112131415
wait $dump || fail "candump did not see 2 frames"
cat /tmp/dump.txt
sed 's/^([^)]*) vcan0 //' /tmp/dump.txt > /tmp/got.txt
# candump shows the kernel's CANFD_FDF flag (4) in the flags nibble.
printf '7FF#0011223344556677\n12345678##40A0B0C0D0E0F101112131415\n' > /tmp/want2.txt
diff /tmp/want2.txt /tmp/got.txt || fail "candump saw other frames"
step "done"
