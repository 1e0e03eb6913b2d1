# Harness self-test: the second step fails, the third must never run.
. /test/lib.sh
step "a passing command"
true
step "a failing command"
ip link show vcan7
step "after the failure"
echo "NOT REACHED"
