# VM run (not a test): socketcan_bench on vcan0; prints round-trip latency and frame rate.
. /test/lib.sh
step "socketcan_bench on vcan0"
socketcan_bench vcan0 2000
step "done"
