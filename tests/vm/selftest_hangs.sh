# Harness self-test: the guest waits forever (like a receive without a timeout); the host kills it.
. /test/lib.sh
step "waiting forever"
sleep 100000
