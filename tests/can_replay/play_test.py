#!/usr/bin/env python3
"""`can_replay play` filters and its SIL target, on the shipped sample log (a SIL session).

1. --dry-run with --only-sent plays exactly the lines marked T, --message exactly that message's
   frames, --node exactly that node's, and the filtered ones are counted;
2. --sil plays the log's host commands (and nothing the joint sent) into an in-process SIL joint:
   the session log it writes decodes without an error, holds every torque setpoint of the
   original, and the joint follows them (enabled, joint torque at the 1.5 Nm setpoint).
"""
import argparse
import csv
import io
import os
import re
import subprocess
import sys

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL:", what)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--can-replay", required=True)
    ap.add_argument("--log", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    lines = [l for l in open(a.log).read().splitlines() if l.strip()]
    sent = [l for l in lines if l.endswith(" T")]
    setpoints = [l for l in lines if " 0C1#" in l]  # torque_setpoint, node 1
    check(len(sent) > 100 and len(setpoints) > 100, f"sample: {len(sent)} T, {len(setpoints)} setpoints")

    def dry(*extra):
        p = subprocess.run([a.can_replay, "play", a.log, "--dry-run", "--speed", "1000"] + list(extra),
                           capture_output=True, text=True)
        check(p.returncode == 0, f"play {extra}: exit {p.returncode}: {p.stderr}")
        m = re.search(r"(\d+) filtered out", p.stderr)
        return p.stdout.splitlines(), int(m.group(1)) if m else -1

    out, filtered = dry("--only-sent")
    check(len(out) == len(sent), f"--only-sent played {len(out)}, the log has {len(sent)} T lines")
    check(filtered == len(lines) - len(sent), f"--only-sent: {filtered} filtered")
    out, _ = dry("--message", "torque_setpoint")
    check(len(out) == len(setpoints) and all(" 0C1#" in l for l in out),
          f"--message torque_setpoint played {len(out)} of {len(setpoints)}")
    out, _ = dry("--node", "1")
    check(len(out) > 0 and all(int(l.split()[2].split("#")[0], 16) & 0x3F == 1 for l in out),
          f"--node 1 played {len(out)} frames, some of another node")
    out, _ = dry("--node", "1", "--only-sent", "--message", "state_command",
                 "--message", "torque_setpoint")
    check(len(out) == len(setpoints) + sum(1 for l in sent if " 001#" in l),
          f"combined filters: {len(out)}")
    p = subprocess.run([a.can_replay, "play", a.log, "--dry-run", "--message", "nonsense"],
                       capture_output=True, text=True)
    check(p.returncode == 2 and "torque_setpoint" in p.stderr, f"unknown message: {p.returncode}")

    session = os.path.join(a.work, "sil_session.log")
    p = subprocess.run([a.can_replay, "play", a.log, "--sil", "-o", session],
                       capture_output=True, text=True)
    check(p.returncode == 0, f"--sil: exit {p.returncode}: {p.stderr}")
    d = subprocess.run([a.can_replay, "decode", session, "--wide"], capture_output=True, text=True)
    check(d.returncode == 0 and "errors: 0" in d.stderr, f"session decode: {d.stderr[-800:]}")
    rows = list(csv.DictReader(io.StringIO(d.stdout)))
    played = [r for r in rows if r["dir"] == "T"]
    check(sum(r["message"] == "torque_setpoint" for r in played) == len(setpoints),
          "--sil did not play every torque setpoint")
    check(all(r["message"] not in ("telemetry_fast", "telemetry_slow", "heartbeat", "raw_tick",
                                   "raw_tick_torque", "raw_tick_output", "param_response")
              for r in played), "--sil played a frame the joint had sent")
    fast = [r for r in rows if r["message"] == "telemetry_fast" and r["dir"] == "R"]
    enabled = [float(r["telemetry_fast.joint_torque_nm"]) for r in fast
               if r["telemetry_fast.state_name"] == "enabled"]
    check(len(enabled) > 300, f"the SIL joint was enabled for {len(enabled)} ticks")
    if enabled:
        tail = enabled[len(enabled) // 2:]
        mean = sum(tail) / len(tail)
        check(abs(mean - 1.5) < 0.05, f"the SIL joint's torque {mean:.3f} Nm, setpoint 1.5 Nm")
    print(f"{len(FAILURES)} failures")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
