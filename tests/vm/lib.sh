# Helpers for VM test scripts (source /test/lib.sh). The script runs with sh -e: the first failing
# command ends the test. Every wait has a timeout so a lost frame fails fast instead of hanging.

# step TEXT: prints a numbered step header.
TJC_STEP=0
step() {
  TJC_STEP=$((TJC_STEP + 1))
  echo "--- step $TJC_STEP: $* (uptime $(cut -d" " -f1 /proc/uptime) s)"
}

# fail TEXT: ends the test with a message.
fail() {
  echo "FAIL: $*"
  exit 1
}

# expect_fail CMD...: the command must fail (exit status != 0).
expect_fail() {
  if "$@"; then fail "expected failure: $*"; fi
  return 0
}

# expect_output PATTERN CMD...: the command succeeds and its output contains PATTERN (grep -E).
expect_output() {
  pattern=$1
  shift
  out=$("$@" 2>&1) || { echo "$out"; fail "command failed: $*"; }
  echo "$out"
  echo "$out" | grep -Eq -- "$pattern" || fail "output of '$*' lacks /$pattern/"
}

# can_receivers IFACE: how many CAN receivers (socket filters) the kernel lists on IFACE.
can_receivers() {
  cat /proc/net/can/rcvlist_* 2>/dev/null | awk -v i="$1" '$1 == i { ++n } END { print n + 0 }'
}

# wait_receivers IFACE N SECONDS: waits until IFACE has more than N receivers, i.e. a reader
# started in the background has bound its socket (an event, not a sleep that a slow guest
# outruns; SECONDS only bounds a reader that never comes).
wait_receivers() {
  n=0
  while [ "$(can_receivers "$1")" -le "$2" ]; do
    n=$((n + 1))
    [ "$n" -le $(($3 * 10)) ] || fail "no new reader on $1 within $3 s"
    sleep 0.1
  done
}
