# VM test: canbusload (can-utils) against the project's bus-load calculator (tools/busload) on
# real joint traffic: joint_sil runs 4 joint boards on vcan0 (classic CAN, nominal 1 Mbit/s) for
# 2 s; each sends telemetry_fast at 1 kHz, telemetry_slow at 100 Hz and heartbeat at 10 Hz, the
# calculator's per-joint streams (`busload --joints 4`, scope per_joint).
#
# Both count a classic standard frame of n bytes as 55 + 10 n bits (canbusload's default "worst
# case bitstuffing" mode, can-utils canframelen.c; protocol::classic_frame_bits). Asserted:
#  1. every full 1 s canbusload window: bits per frame = the calculator's frame mix average, 1 %
#     (a window edge cuts the 10 Hz and 100 Hz streams' phase: one heartbeat of ~4000 frames
#     moves the average by < 0.01 %);
#  2. the whole run: canbusload counts every frame joint_sil sent (K ticks per joint: K
#     telemetry_fast, K/10 telemetry_slow, K/100 heartbeats, each +-1 for the phase) and the bits
#     the calculator gives for those frames (0.5 %);
#  3. the mean load of the full windows is the calculator's load at the tick rate joint_sil
#     reached, within 15 %. joint_sil keeps absolute 1 ms deadlines and catches up delays up to
#     50 ms, so on an idle machine the rate is the nominal 1 kHz; longer stalls are skipped (as
#     a board's timer would), so on an overloaded host the emulated CPU delivers fewer ticks per
#     second: the reached rate (joint_sil's ticks / its run time) is printed with the nominal
#     figures. A 1 s window sees its ticks +- the
#     lateness at its two edges, and TCG delivers timer interrupts in bursts (a tick can be
#     50 ms late) while canbusload's own window timer runs in the same emulated CPU: 15 % on the
#     mean of the windows, each window printed.
. /test/lib.sh
. /test/bus_lib.sh
joints=4
seconds=2

step "the calculator: busload --joints $joints (classic 1 Mbit/s), the per-joint streams"
busload --joints $joints --json > /tmp/busload.json || fail "busload: exit $?"
busload --joints $joints
# One line per stream in the JSON: pick the per-joint ones (what joint boards send).
awk '/"scope": "per_joint"/ {
       match($0, /"message": "[a-z_]+"/); m = substr($0, RSTART + 12, RLENGTH - 13)
       match($0, /"rate_hz": [0-9.e+]+/); r = substr($0, RSTART + 11, RLENGTH - 11)
       match($0, /"frames_per_s": [0-9.e+]+/); f = substr($0, RSTART + 16, RLENGTH - 16)
       match($0, /"bits_per_frame": [0-9]+/); b = substr($0, RSTART + 18, RLENGTH - 18)
       match($0, /"percent": [0-9.e+-]+/); p = substr($0, RSTART + 11, RLENGTH - 11)
       print m, r, f, b, p }' /tmp/busload.json > /tmp/streams.txt
cat /tmp/streams.txt
[ "$(wc -l < /tmp/streams.txt)" -eq 3 ] || fail "expected 3 per-joint streams"
grep -q "^telemetry_fast 1000 " /tmp/streams.txt || fail "telemetry_fast is not 1 kHz"
grep -q "^telemetry_slow 100 " /tmp/streams.txt || fail "telemetry_slow is not 100 Hz"
grep -q "^heartbeat 10 " /tmp/streams.txt || fail "heartbeat is not 10 Hz"

step "joint_sil: $joints joints for $seconds s of joint time (15 s of wall time at most), canbusload watching"
# canbusload reads one frame per select(): give its socket room for joint_sil's catch-up bursts.
echo 8388608 > /proc/sys/net/core/rmem_max
echo 8388608 > /proc/sys/net/core/rmem_default
r0=$(can_receivers vcan0)
canbusload vcan0@1000000 > /tmp/load.txt &
cbl=$!
bg_add $cbl
wait_receivers vcan0 "$r0" 20  # canbusload listens before the first frame
joint_sil --can vcan0 --node 1,2,3,4 --duration $seconds > /tmp/sil.txt 2>&1 &
sil=$!
bg_add $sil
# --duration counts ticks (joint time): at a few dozen ticks/s (a loaded host) that would be a
# minute, so after 15 s of wall time joint_sil is stopped (SIGINT: it finishes the tick and
# reports how many it ran, which is what the checks below count with).
end=$(awk '{ print int($1) + 15 }' /proc/uptime)  # the clock, not a count of sleeps: a slow
while kill -0 $sil 2>/dev/null && [ "$(awk '{ print int($1) }' /proc/uptime)" -lt "$end" ]; do
  sleep 0.2                                      # guest takes long to run each `sleep`
done
kill -INT $sil 2>/dev/null || true
wait_exit $sil 20 || fail "joint_sil exit status $?"
sleep 2.1  # canbusload prints each second: two more windows flush the last frames
stop_bg $cbl
cat /tmp/sil.txt
! grep -Eq "tx failures [1-9]" /tmp/sil.txt || fail "joint_sil could not send every frame"
summary='^joint_sil: \([0-9]*\) ticks in \([0-9.]*\) s, [0-9]* overruns, \([0-9]*\) periods skipped$'
ticks=$(sed -n "s/$summary/\1/p" /tmp/sil.txt)
run_s=$(sed -n "s/$summary/\2/p" /tmp/sil.txt)
skipped=$(sed -n "s/$summary/\3/p" /tmp/sil.txt)
[ -n "$ticks" ] || fail "joint_sil did not report its ticks"
tick_hz=$(awk -v k="$ticks" -v s="$run_s" 'BEGIN { printf "%.1f", k / s }')
echo "joint_sil: $ticks ticks in $run_s s ($tick_hz ticks/s), $skipped periods skipped"
grep "vcan0@" /tmp/load.txt

step "compare with the calculator"
grep "vcan0@" /tmp/load.txt > /tmp/windows.txt
awk '$2 > 0' /tmp/windows.txt | sed '1d;$d' > /tmp/full.txt  # first and last are partial
n=$(wc -l < /tmp/full.txt)
[ "$n" -ge 1 ] || fail "no full canbusload window"
awk -v joints=$joints -v ticks="$ticks" -v tick_hz="$tick_hz" '
  NR == FNR { rate[$1] = $2; fps[$1] = $3; bpf[$1] = $4; pct += $5; bps += $3 * $4; fr += $3; next }
  FILENAME ~ /full/ { frames = $2; bits = $3; load = $5; sub("%", "", load)
    model = bits / frames; want = bps / fr; wl += bits; ++nw
    printf "window %d: %d frames, %d bits, %.3f bits/frame (calculator %.3f), load %s %% (calculator %.2f %%)\n", nw, frames, bits, model, want, load, pct
    if (model < want * 0.99 || model > want * 1.01) { print "FAIL: bits per frame differ"; bad = 1 }
    next }
  { tf += $2; tb += $3 }
  END {
    # What joint_sil sent in its ticks, per the calculator: every stream at rate/1000 per tick.
    for (m in rate) { k = ticks * rate[m] / 1000; sf += joints * k; sb += joints * k * bpf[m] }
    slack = joints * 2
    printf "whole run: canbusload %d frames, %d bits; joint_sil sent %.0f frames (+-%d), calculator %.0f bits\n", tf, tb, sf, slack, sb
    if (tf < sf - slack || tf > sf + slack) { print "FAIL: canbusload did not count the frames joint_sil sent"; bad = 1 }
    if (tb < sb * 0.995 || tb > sb * 1.005) { print "FAIL: total bits differ from the calculator"; bad = 1 }
    mean = wl / nw / 1e6 * 100; at = pct * tick_hz / 1000
    printf "mean load of %d full windows: %.2f %%; calculator %.2f %% at 1 kHz, %.2f %% at the %.1f ticks/s reached (tolerance 15 %%)\n", nw, mean, pct, at, tick_hz
    # Behind real time (a loaded host under TCG) joint_sil runs in bursts and a 1 s window sees
    # any share of them: the load per window then says nothing. The bit counts above still hold.
    if (tick_hz < 900) print "running load not compared: joint_sil reached only " tick_hz " ticks/s"
    else if (mean < at * 0.85 || mean > at * 1.15) { print "FAIL: the running load differs from the calculator"; bad = 1 }
    exit bad }' /tmp/streams.txt /tmp/full.txt /tmp/windows.txt \
  || fail "canbusload disagrees with the bus-load calculator"
step "done"
