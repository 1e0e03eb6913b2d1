#!/usr/bin/env python3
"""`can_replay decode --wide` read back by python-can and the csv module, against the long format.

A synthetic log (classic and FD layouts, the raw_tick stream) gets a direction on each line
(python-can's CanutilsLogWriter writes " R" / " T"), then both CSV layouts are decoded from it.
Every python-can message must be one wide row, in order, with its time, id, node, direction and
interface; every long-format row of that frame must be the wide row's cell of that signal (value,
and the enum's name in <signal>_name); every other signal column of the row must be empty (the
FD-only signals of a classic frame included, never 0); the bit-word name columns must name the
set bits. Exit 77 (ctest: skipped) when python-can is missing.
"""
import argparse
import csv
import os
import random
import subprocess
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--can-replay", required=True)
    ap.add_argument("--work", required=True)
    args = ap.parse_args()
    try:
        import can
    except ImportError:
        print("python-can is missing (apt-get install python3-can): skipped")
        return 77
    os.makedirs(args.work, exist_ok=True)
    failures = []

    def check(cond, what):
        if not cond:
            failures.append(what)
            print("FAIL:", what)

    frames = []
    for fd in (False, True):
        path = os.path.join(args.work, f"synth_{int(fd)}.log")
        cmd = [args.can_replay, "synth", "-o", path, "--frames", "3000", "--joints", "3"]
        subprocess.run(cmd + (["--fd"] if fd else []), check=True, stderr=subprocess.DEVNULL)
        with can.CanutilsLogReader(path) as r:
            part = list(r)
        if frames:  # after the classic part: the log's time goes forward
            shift = frames[-1].timestamp + 0.001 - part[0].timestamp
            for m in part:
                m.timestamp += shift
        frames += part
    # A fault report with three bits set, so the names columns have something to name.
    frames.append(can.Message(timestamp=frames[-1].timestamp + 0.001, arbitration_id=(1 << 6) | 2,
                              is_extended_id=False, channel="can1",
                              data=bytes([0x01, 0x90, 0x00, 0x10, 77, 0, 0, 0])))
    rnd = random.Random(24)
    for m in frames:
        m.is_rx = rnd.random() < 0.6
    log = os.path.join(args.work, "dir.log")
    with can.CanutilsLogWriter(log, channel="can0") as w:
        for m in frames:
            w.on_message_received(m)
    with can.CanutilsLogReader(log) as r:
        msgs = list(r)

    wide_path = os.path.join(args.work, "wide.csv")
    long_path = os.path.join(args.work, "long.csv")
    for extra, out in ((["--wide"], wide_path), ([], long_path)):
        p = subprocess.run([args.can_replay, "decode", log, "-o", out, "-q"] + extra,
                           capture_output=True, text=True)
        check(p.returncode == 0, f"decode {extra} exit {p.returncode}: {p.stderr}")
    with open(wide_path, newline="") as f:
        wide = list(csv.DictReader(f))
        header = wide[0].keys() if wide else []
    with open(long_path, newline="") as f:
        long_rows = list(csv.DictReader(f))

    check(len(wide) == len(msgs), f"{len(wide)} wide rows for {len(msgs)} python-can messages")
    # The long rows of each frame: consecutive rows with the same time and id.
    groups = []
    for r in long_rows:
        if groups and groups[-1][0]["time"] == r["time"] and groups[-1][0]["id"] == r["id"]:
            groups[-1].append(r)
        else:
            groups.append([r])
    check(len(groups) == len(wide), f"{len(groups)} frames in the long CSV, {len(wide)} wide rows")
    signal_columns = [h for h in header
                      if "." in h and not h.endswith("_name") and not h.endswith("_names")]
    fd_empty = 0
    for i, (w, m, g) in enumerate(zip(wide, msgs, groups)):
        if len(failures) > 20:
            break
        where = f"row {i + 1}"
        check(abs(float(w["time"]) - m.timestamp) < 1e-6, f"{where}: time {w['time']} vs {m.timestamp}")
        check(int(w["id"], 16) == m.arbitration_id, f"{where}: id {w['id']} vs {m.arbitration_id:#x}")
        check(int(w["node"]) == m.arbitration_id & 0x3F, f"{where}: node {w['node']}")
        check(w["dir"] == ("R" if m.is_rx else "T"), f"{where}: dir {w['dir']} vs is_rx {m.is_rx}")
        check(w["iface"] == m.channel, f"{where}: iface {w['iface']} vs {m.channel}")
        message = w["message"]
        check(all(r["message"] == message for r in g), f"{where}: message {message} vs long {g[0]}")
        seen = set()
        for r in g:
            col = f"{message}.{r['signal']}"
            seen.add(col)
            check(w.get(col) == r["value"], f"{where}: {col} = {w.get(col)!r}, long {r['value']!r}")
            if r["label"] or f"{col}_name" in header:
                check(w.get(f"{col}_name") == r["label"],
                      f"{where}: {col}_name = {w.get(col + '_name')!r}, long {r['label']!r}")
        for col in signal_columns:
            if col in seen:
                continue
            check(w[col] == "", f"{where}: {col} = {w[col]!r} but the frame has no such signal")
            fd_empty += col.startswith(message + ".")
        for col in header:
            if col.endswith("_names"):
                raw = w[col[:-len("_names")]]
                check((w[col] == "") == (raw in ("", "0")), f"{where}: {col} {w[col]!r} for {raw!r}")
    check(fd_empty > 0, "no classic frame left an FD-only signal of its message empty")
    last = wide[-1] if wide else {}
    check(last.get("fault_report.faults_names") == "over_torque|dob_bound|watchdog_reset",
          f"fault names: {last.get('fault_report.faults_names')!r}")
    check(last.get("fault_report.new_faults_names") == "dob_bound",
          f"new fault names: {last.get('fault_report.new_faults_names')!r}")
    print(f"{len(wide)} wide rows, {len(long_rows)} long rows compared; "
          f"{fd_empty} empty cells of signals a frame's layout lacks; {len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
