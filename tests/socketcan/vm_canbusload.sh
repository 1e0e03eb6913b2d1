# VM test: canbusload (can-utils) against the project's bus-load calculator on running traffic.
# The traffic: 4 joints, the protocol's 1 kHz pair (torque_group for the 4 joints + telemetry_fast
# per joint), classic CAN at 1 Mbit/s, sent through the project's driver by busload_pattern.
#
# The models: canbusload's default mode ("worst case bitstuffing", can-utils canframelen.c) counts
# 55 + 10 n bits for a classic standard frame of n bytes; the project's
# protocol::classic_frame_bits(n) = 47 + 8n + floor((33 + 8n) / 4) = 55 + 10n: the same per frame.
# Asserted: (1) in every full 1 s window canbusload's bits per frame equal the calculator's mix
# average within 1 % (a window edge can cut a 1 ms period: a few of ~5000 frames of one kind);
# (2) over the whole run canbusload counts every frame sent and exactly the calculator's bits per
# second times the run's seconds (0.5 %). Printed, not asserted: each window's load against the
# calculator's percentage. Under TCG on a shared 2-core machine the sender falls behind its 1 kHz
# deadlines and catches up in bursts, so a window's load measures the emulated CPU, not the model.
. /test/lib.sh
step "traffic on vcan0 with canbusload watching"
# canbusload reads one frame per select(): give its socket room for the sender's catch-up bursts.
echo 8388608 > /proc/sys/net/core/rmem_max
echo 8388608 > /proc/sys/net/core/rmem_default
r0=$(can_receivers vcan0)
canbusload vcan0@1000000 > /tmp/load.txt &
cbl=$!
wait_receivers vcan0 "$r0" 20  # canbusload listens before the first frame
busload_pattern vcan0 4 3 1000000 > /tmp/pattern.txt
sleep 2.1  # canbusload prints each second: two more windows flush the last frames
kill $cbl
wait $cbl || true
cat /tmp/pattern.txt
cat /tmp/load.txt
. /tmp/pattern.txt

step "compare the full windows"
# canbusload lines: " vcan0@1000000  FRAMES  BITS_TOTAL  BITS_PAYLOAD  PERCENT%"; only windows
# with traffic all through (the first and last are partial: dropped).
grep "vcan0@" /tmp/load.txt | awk '$2 > 0' | sed '1d;$d' > /tmp/full.txt
n=$(wc -l < /tmp/full.txt)
[ "$n" -ge 2 ] || fail "only $n full canbusload windows"
awk -v bpf="$bits_per_frame" -v pct="$expected_percent" '
  { frames = $2; bits = $3; load = $5; sub("%", "", load); model = bits / frames
    printf "window %d: %d frames, %d bits (%.2f bits/frame, calculator %.2f), load %d %% (calculator %.1f %% at full rate)\n", NR, frames, bits, model, bpf, load, pct
    if (model < bpf * 0.99 || model > bpf * 1.01) { print "FAIL: bits per frame differ"; bad = 1 } }
  END { exit bad }' /tmp/full.txt || fail "canbusload's frame model disagrees with the calculator"
grep "vcan0@" /tmp/load.txt | awk -v sent="$sent_frames" -v bps="$expected_bits_per_s" -v s=3 '
  { frames += $2; bits += $3 }
  END { want = bps * s
        printf "whole run: canbusload %d frames, %d bits; sent %d frames, calculator %d bits\n", frames, bits, sent, want
        if (frames != sent) { print "FAIL: canbusload did not count every frame"; exit 1 }
        if (bits < want * 0.995 || bits > want * 1.005) { print "FAIL: total bits differ"; exit 1 } }' \
  || fail "canbusload disagrees with the bus-load calculator"
[ "$would_block" -eq 0 ] || fail "vcan refused frames"
step "done"
