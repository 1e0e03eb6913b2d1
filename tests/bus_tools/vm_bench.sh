# VM run (not a test): jointctl against joint_sil over vcan0 in the TCG-emulated VM. Prints the
# echo round trip (jointctl latency: host send -> joint_sil's endpoint -> echo_reply, kernel
# receive timestamp) with 1 and with 4 joints on the bus, and the sustained telemetry_fast rate
# per joint that jointctl receives (jointctl record for 5 s: frames per node / the recorded span).
# Numbers: docs/PERFORMANCE.md (SocketCAN section).
. /test/lib.sh
. /test/bus_lib.sh

rate_per_node() {  # LOG: telemetry_fast frames per node per second of the log's span
  awk '{ t = substr($1, 2, length($1) - 2); if (first == "") first = t; last = t
         id = substr($3, 1, 3); if (substr(id, 1, 2) == "18") ++n[id] }
       END { span = last - first
             for (id in n) printf "  node %d: %d telemetry_fast frames in %.3f s: %.1f frames/s\n", substr(id, 3, 1), n[id], span, n[id] / span }' "$1" | sort
}

for joints in 1 4; do
  nodes=1
  [ $joints -eq 4 ] && nodes=1,2,3,4
  step "joint_sil: $joints joint(s) on vcan0 (classic CAN)"
  joint_sil --can vcan0 --node $nodes > /tmp/sil$joints.txt 2>&1 &
  sil=$!
  bg_add $sil
  wait_frame vcan0 181:7FF 10 "telemetry_fast of node 1"
  sleep 0.5
  step "latency, $joints joint(s): jointctl --can vcan0 --node 1 latency -c 1000 --interval 2"
  timeout 60 jointctl --can vcan0 --node 1 --timeout 500 latency -c 1000 --interval 2
  step "telemetry rate per joint, $joints joint(s): jointctl --can vcan0 record -d 5"
  timeout 30 jointctl --can vcan0 record -d 5 -o /tmp/rec$joints.log
  rate_per_node /tmp/rec$joints.log
  kill $sil
  wait_exit $sil 5 || true
  cat /tmp/sil$joints.txt
done
step "done"
