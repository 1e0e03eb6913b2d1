# Helpers of the bus_tools VM tests (installed as /test/bus_lib.sh; source after /test/lib.sh).
# Every wait has a timeout; background processes are registered with bg_add and killed on exit.

TJC_BG=""
bg_add() { TJC_BG="$TJC_BG $1"; }
bg_kill_all() {
  for p in $TJC_BG; do
    kill "$p" 2>/dev/null || true
    kill -CONT "$p" 2>/dev/null || true  # a stopped process gets the TERM when it runs
  done
  TJC_BG=""
}
trap bg_kill_all EXIT

# The VM's one emulated CPU runs at a fraction of real time on a loaded host (the tests must pass
# at TJC_VM_SLOWDOWN=5): joint_sil runs with /test/vm_joint.toml (a command timeout of 5 s, not
# 50 ms), jointctl with per-request timeouts of 2 s (a wait ends at the answer, the timeout only
# bounds a lost one), and every wait below is long enough for a 5x slower guest.
SIL_CONFIG="--config /test/vm_joint.toml"
JC_TIMEOUT="--timeout 2000"

# wait_exit PID SECONDS: waits for a background process to end (fails after SECONDS) and returns
# its exit status.
wait_exit() {
  n=0
  while kill -0 "$1" 2>/dev/null; do
    n=$((n + 1))
    [ "$n" -le $(($2 * 10)) ] || fail "process $1 still running after $2 s"
    sleep 0.1
  done
  wait "$1"
}

# stop_bg PID: SIGINT (candump and canbusload flush their output and exit), at most 10 s.
stop_bg() {
  kill -INT "$1" 2>/dev/null || true
  wait_exit "$1" 10 || true
}

# wait_frame IFACE FILTER SECONDS WHAT [LOG]: one frame matching the candump filter within
# SECONDS; on failure LOG (the sender's output) is printed first.
wait_frame() {
  timeout "$3" candump -n 1 "$1,$2" > /dev/null || {
    [ -z "${5:-}" ] || cat "$5"
    fail "no $4 on $1 within $3 s"
  }
}

# wait_lines FILE N SECONDS: FILE has at least N lines within SECONDS.
wait_lines() {
  n=0
  while [ "$(cat "$1" 2>/dev/null | wc -l)" -lt "$2" ]; do  # the writer may not have created it
    n=$((n + 1))
    [ "$n" -le $(($3 * 10)) ] || fail "$1 has fewer than $2 lines after $3 s"
    sleep 0.1
  done
}

# candump_start LOG: candump -L on vcan0 into LOG, running once it has written a line.
candump_start() {
  candump -L vcan0 > "$1" &
  TJC_DUMP=$!
  bg_add $TJC_DUMP
  wait_lines "$1" 1 10
}

# The protocol's host -> joint messages (firmware/protocol/spec: direction = "host->joint"):
# on a bus with jointctl as the only host, they are exactly the frames jointctl sent.
HOST_MESSAGES="state_command torque_group torque_setpoint position_setpoint host_heartbeat param_read param_write echo_request version_request"

# check_recording NAME JC_LOG JC_CSV BUS_LOG: jointctl's --record log and --telemetry CSV of one
# run against candump's recording of the bus during that run, both decoded by can_replay.
#  1. jointctl's log: every line marked R (received) or T (sent), in time order; can_replay reads
#     both parts without any error (grammar, time order, every frame decodes).
#  2. Received: every decoded row (time, id, signal, value) is in the decoded candump recording,
#     with the same time (the same skb timestamp), and nothing jointctl should have seen is
#     missing: the candump rows of joint -> host messages between jointctl's first and last
#     received frame are as many as jointctl's.
#  3. Sent: the host -> joint rows of the candump recording, without their time, are jointctl's
#     sent rows in the same order; each went on the bus at or after jointctl stamped it, within
#     0.5 s.
#  4. The --telemetry CSV has one row per telemetry_fast frame jointctl received, with the values
#     can_replay decodes (to the CSV's 6-7 significant digits).
check_recording() {
  name=$1 jc=$2 csv=$3 bus=$4
  d=/tmp/$name
  grep ' R$' "$jc" > "$d.rx.log" || fail "$name: no received frame in $jc"
  grep ' T$' "$jc" > "$d.tx.log" || fail "$name: no sent frame in $jc"
  total=$(wc -l < "$jc")
  rx=$(wc -l < "$d.rx.log")
  tx=$(wc -l < "$d.tx.log")
  [ $((rx + tx)) -eq "$total" ] || fail "$name: $((total - rx - tx)) lines neither R nor T"
  can_replay decode --quiet "$d.rx.log" -o "$d.rx.csv" || fail "$name: can_replay: errors (rx)"
  can_replay decode --quiet "$d.tx.log" -o "$d.tx.csv" || fail "$name: can_replay: errors (tx)"
  can_replay decode --quiet "$bus" -o "$d.bus.csv" || fail "$name: can_replay: errors in $bus"
  echo "$name: jointctl recorded $total frames ($rx received, $tx sent); candump $(wc -l < "$bus")"
  # The whole log in time order (the parts are by themselves: the kernel delivers in order).
  awk -v name="$name" '{ t = $1 ""; if (t < last) { print name ": time goes back at line " NR ": " $0; exit 1 }
                         last = t }' "$jc" || fail "$name: jointctl's log is not in time order"

  # 2. received rows
  awk -F, -v hosts="$HOST_MESSAGES" -v name="$name" '
    BEGIN { n = split(hosts, h, " "); for (i = 1; i <= n; ++i) host[h[i]] = 1 }
    FNR == 1 { next }                                  # CSV header
    NR == FNR { rows[$0] = 1; t = $1 ""; if (first == "" || t < first) first = t
                if (t > last) last = t; ++jc; next }
    { bus_rows[$0] = 1; t = $1 ""
      if (!($5 in host) && t >= first && t <= last) ++window }
    END {
      for (r in rows) if (!(r in bus_rows)) { if (++missing <= 5) print name ": not in candump: " r }
      printf "%s: %d rows received by jointctl (%s .. %s), %d missing from candump; candump has %d joint rows in that interval\n", name, jc, first, last, missing + 0, window
      if (jc == 0 || missing > 0 || window != jc) exit 1
    }' "$d.rx.csv" "$d.bus.csv" || fail "$name: candump's recording differs from what jointctl received"

  # 3. sent rows: same sequence, time order kept
  awk -F, -v hosts="$HOST_MESSAGES" '
    BEGIN { n = split(hosts, h, " "); for (i = 1; i <= n; ++i) host[h[i]] = 1 }
    FNR > 1 && ($5 in host) { print }' "$d.bus.csv" > "$d.bus_tx.csv"
  tail -n +2 "$d.tx.csv" > "$d.tx_rows.csv"
  cut -d, -f2- "$d.tx_rows.csv" > "$d.a"
  cut -d, -f2- "$d.bus_tx.csv" > "$d.b"
  if ! diff "$d.a" "$d.b" > "$d.diff"; then
    head -20 "$d.diff"
    fail "$name: the host frames on the bus are not the frames jointctl sent"
  fi
  cut -d, -f1 "$d.tx_rows.csv" > "$d.ta"
  cut -d, -f1 "$d.bus_tx.csv" > "$d.tb"
  paste -d, "$d.ta" "$d.tb" | awk -F, -v name="$name" '
    { dt = $2 - $1; if (dt < -0.000001 || dt > 0.5) { print name ": sent at " $1 ", on the bus at " $2; bad = 1 }
      if (dt > max) max = dt; sum += dt; ++n }
    END { printf "%s: %d sent rows on the bus in order, send -> bus %.0f us mean, %.0f us max\n", name, n, sum / n * 1e6, max * 1e6
          exit bad }' || fail "$name: sent frames reached the bus too late or before they were sent"

  # 4. the telemetry CSV against the decoded frames
  awk -F, -v name="$name" '
    FNR == 1 { next }
    NR == FNR { if ($5 == "telemetry_fast") { key = $1 "," $4; v[key "," $6] = $7; fast[key] = 1 }
                next }
    { ++rows; key = $1 "," $2
      if (!(key in fast)) { if (++bad <= 5) print name ": CSV row without a frame: " $0 }
      else {
        ++matched
        split("joint_torque_nm link_angle_rad link_velocity_rad_s motor_torque_nm dob_estimate_nm", s, " ")
        for (i = 1; i <= 5; ++i) {
          if (!((key "," s[i]) in v)) continue         # FD-only signals (CSV: 0) on classic
          want = v[key "," s[i]]; got = $(i + 4); e = got - want; if (e < 0) e = -e
          a = want < 0 ? -want : want
          if (e > 1e-5 + 1e-5 * a) { if (++bad <= 5) print name ": " key " " s[i] ": CSV " got ", frame " want }
        }
      }
    }
    END { nf = 0; for (k in fast) ++nf
          printf "%s: --telemetry CSV %d rows, %d telemetry_fast frames, %d matched\n", name, rows, nf, matched
          exit (bad > 0 || rows != nf || matched != nf) }' "$d.rx.csv" "$csv" \
    || fail "$name: the --telemetry CSV differs from the frames"
}

# count_rows CSV MESSAGE SIGNAL VALUE: decoded rows with that value.
count_rows() {
  awk -F, -v m="$2" -v s="$3" -v v="$4" '$5 == m && $6 == s && $7 == v { ++n } END { print n + 0 }' "$1"
}
