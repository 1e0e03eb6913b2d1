#!/usr/bin/env python3
"""Interoperability of tjc_can_log with the real tools, and the can_replay command line.

1. logs written by LogWriter are read by python-can's CanutilsLogReader as tjc_can_log reads them;
2. logs written by python-can's CanutilsLogWriter are read by tjc_can_log as python-can wrote them;
3. LogWriter -> can-utils log2asc -> asc2log -> tjc_can_log gives the same frames (relative times);
4. asc2log's output is read by python-can and tjc_can_log identically;
5. can_replay decode / play --dry-run on logs with known content and known errors.
Exit 77 (ctest: skipped) when python-can or can-utils is missing.
"""
import argparse
import csv
import json
import os
import random
import shutil
import subprocess
import sys

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL:", what)


def probe_dump(probe, path):
    out = subprocess.run([probe, "dump", path], capture_output=True, text=True)
    return [json.loads(line) for line in out.stdout.splitlines()]


def pycan_read(path):
    import can
    with can.CanutilsLogReader(path) as reader:
        return list(reader)


def same_frame(ours, msg, what, ts_offset=0.0, check_ts=True):
    """Compares one tjc_can_log frame (dict) with one python-can Message."""
    ok = True
    if check_ts and abs(ours["t_ns"] / 1e9 - ts_offset - msg.timestamp) > 1e-6:
        ok = False
        print(f"  {what}: time {ours['t_ns']} vs {msg.timestamp}")
    if ours["err"]:
        # python-can 4.1 only recognises error frames with CAN_ERR_BUSERROR (0x80) in the class;
        # any other class it reads as an extended data frame whose id is the class.
        if ours["id"] & 0x80:
            ok &= msg.is_error_frame
        else:
            ok &= (not msg.is_error_frame and msg.is_extended_id and msg.arbitration_id == ours["id"])
        if not ok:
            print(f"  {what}: error frame {ours} vs {msg}")
        return ok
    fields = [
        ("id", ours["id"], msg.arbitration_id),
        ("ext", ours["ext"], msg.is_extended_id),
        ("rtr", ours["rtr"], msg.is_remote_frame),
        ("fd", ours["fd"], msg.is_fd),
        ("brs", ours["brs"], msg.bitrate_switch),
        ("esi", ours["esi"], msg.error_state_indicator),
        ("dlc", ours["len"], msg.dlc),
        ("data", ours["data"], bytes(msg.data).hex().upper() if not msg.is_remote_frame else ""),
        ("error", False, msg.is_error_frame),
    ]
    for name, a, b in fields:
        if a != b:
            print(f"  {what}: {name} {a!r} (tjc_can_log) vs {b!r} (python-can)")
            ok = False
    return ok


def test_our_writer_python_reader(args, sample):
    ours = [f for f in probe_dump(args.probe, sample) if "error" not in f]
    check(len(ours) == 400, f"probe reads 400 sample frames (got {len(ours)})")
    # python-can 4.1 cannot read the len8_dlc form ("..._B"): give it those lines separately.
    plain = os.path.join(args.work, "sample_plain.log")
    with open(sample) as src, open(plain, "w") as dst:
        lines = src.readlines()
        dst.writelines(l for l in lines if "_" not in l.split()[2])
    len8 = [l for l in lines if "_" in l.split()[2]]
    theirs = pycan_read(plain)
    ours_plain = [f for f in ours if f["len8_dlc"] == 0]
    check(len(theirs) == len(ours_plain), f"python-can reads {len(ours_plain)} frames (got {len(theirs)})")
    bad = sum(1 for a, b in zip(ours_plain, theirs) if not same_frame(a, b, f"line {a['line']}"))
    check(bad == 0, f"our writer -> python-can reader: {bad} frames differ")
    check(len(len8) > 0, "the sample has len8_dlc frames")
    import can
    refused = 0
    for line in len8:
        one = os.path.join(args.work, "len8.log")
        with open(one, "w") as f:
            f.write(line)
        try:
            pycan_read(one)
        except ValueError:
            refused += 1
    print(f"note: python-can {can.__version__} refuses {refused} of {len(len8)} len8_dlc lines (ValueError)")
    return ours


def test_python_writer_our_reader(args):
    import can
    rnd = random.Random(7)
    msgs = []
    t = 1700000000.0
    for i in range(300):
        t += rnd.randint(1, 5000) / 1e6
        kind = i % 6
        ext = rnd.random() < 0.5
        aid = rnd.getrandbits(29) if ext else rnd.getrandbits(11)
        if kind == 0 or kind == 1:
            n = rnd.randint(0, 8)
            m = can.Message(timestamp=t, arbitration_id=aid, is_extended_id=ext,
                            data=bytes(rnd.getrandbits(8) for _ in range(n)), channel="can0")
        elif kind == 2:
            m = can.Message(timestamp=t, arbitration_id=aid, is_extended_id=ext, is_remote_frame=True,
                            dlc=rnd.randint(0, 8), channel="can0")
        elif kind in (3, 4):
            n = rnd.choice([0, 3, 8, 12, 16, 20, 24, 32, 48, 64])
            m = can.Message(timestamp=t, arbitration_id=aid, is_extended_id=ext, is_fd=True,
                            bitrate_switch=rnd.random() < 0.5, error_state_indicator=rnd.random() < 0.5,
                            data=bytes(rnd.getrandbits(8) for _ in range(n)), channel="can1")
        else:
            m = can.Message(timestamp=t, is_error_frame=True, channel="can0")
        m.is_rx = rnd.random() < 0.7
        msgs.append(m)
    path = os.path.join(args.work, "pycan_written.log")
    with can.CanutilsLogWriter(path) as w:
        for m in msgs:
            w.on_message_received(m)
    ours = probe_dump(args.probe, path)
    errors = [f for f in ours if "error" in f]
    check(not errors, f"tjc_can_log reads python-can's log without errors ({errors[:3]})")
    check(len(ours) == len(msgs), f"tjc_can_log reads {len(msgs)} frames (got {len(ours)})")
    bad = 0
    for a, m in zip(ours, msgs):
        what = f"python-can message at line {a['line']}"
        if m.is_error_frame:
            ok = a["err"] and a["id"] == 0x80 and a["len"] == 0
        else:
            ok = same_frame(a, m, what) if not m.is_remote_frame else (
                a["rtr"] and a["id"] == m.arbitration_id and a["ext"] == m.is_extended_id
                and a["len"] == 0  # CanutilsLogWriter writes "R" without the length
                and abs(a["t_ns"] / 1e9 - m.timestamp) <= 1e-6)
            ok = ok and a["dir"] == ("R" if m.is_rx else "T") and a["iface"] == m.channel
        if not ok:
            print("  differs:", a, m)
            bad += 1
    check(bad == 0, f"python-can writer -> our reader: {bad} frames differ")


def test_can_utils_round_trip(args, sample, ours):
    asc = os.path.join(args.work, "sample.asc")
    back = os.path.join(args.work, "sample_back.log")
    r1 = subprocess.run(["log2asc", "-I", sample, "-O", asc, "can0", "can1"], capture_output=True, text=True)
    check(r1.returncode == 0, f"log2asc runs ({r1.stderr.strip()})")
    r2 = subprocess.run(["asc2log", "-I", asc, "-O", back], capture_output=True, text=True)
    check(r2.returncode == 0, f"asc2log runs ({r2.stderr.strip()})")
    again = probe_dump(args.probe, back)
    errs = [f for f in again if "error" in f]
    check(not errs, f"tjc_can_log reads asc2log's output without errors ({errs[:3]})")
    check(len(again) == len(ours), f"round trip keeps {len(ours)} frames (got {len(again)})")
    bad = 0
    t0a, t0b = ours[0]["t_ns"], again[0]["t_ns"]
    for a, b in zip(ours, again):
        expect = dict(a)
        # What ASC (can-utils 2020.11) cannot carry: the raw DLC of len8_dlc frames, and an error
        # frame's class and data (ASC has only "ErrorFrame"; asc2log writes a bus error, 8 zeros).
        expect["len8_dlc"] = 0
        if a["err"]:
            expect.update(id=0x80, data="00" * 8, len=8)
        expect["dir"] = "" if a["err"] else "R"  # asc2log marks received frames " R"
        same = all(expect[k] == b[k] for k in ("iface", "id", "ext", "rtr", "fd", "brs", "esi", "err",
                                               "len", "len8_dlc", "dir", "data"))
        same &= abs((a["t_ns"] - t0a) - (b["t_ns"] - t0b)) <= 1000
        if not same:
            print("  round trip differs:", a, b)
            bad += 1
    check(bad == 0, f"writer -> log2asc -> asc2log -> reader: {bad} frames differ")
    theirs = pycan_read(back)
    check(len(theirs) == len(again), f"python-can reads asc2log's {len(again)} frames (got {len(theirs)})")
    bad = sum(1 for a, m in zip(again, theirs) if not same_frame(a, m, f"asc2log line {a['line']}"))
    check(bad == 0, f"asc2log output: python-can and tjc_can_log differ on {bad} frames")


def test_cli(args):
    log = os.path.join(args.work, "cli.log")
    with open(log, "w") as f:
        f.write("(1700000000.000000) can0 241#0200FFFF\n"        # 1 heartbeat node 1
                "(1700000000.000100) can0 181#E803A086010000\n"  # 2 telemetry_fast node 1
                "(1700000000.000200) can0 18#00\n"               # 3 bad_id
                "(1700000000.000300) can0 7C1#00\n"              # 4 unknown_id
                "(1700000000.000050) can0 182#00000000000000\n"  # 5 non_monotonic (still decoded)
                "\x00\x01\x02\xff\n"                             # 6 binary
                "(1700000000.000400) can0 20000080#0000000000000000\n"  # 7 CAN error frame
                "(1700000000.000500) can0 243#0400FFFF")          # 8 heartbeat node 3, no newline
    out_csv = os.path.join(args.work, "cli.csv")
    r = subprocess.run([args.can_replay, "decode", log, "-o", out_csv], capture_output=True, text=True)
    check(r.returncode == 1, f"decode with errors exits 1 (got {r.returncode})")
    for line_no, kind in [(3, "bad_id"), (4, "unknown_id"), (5, "non_monotonic"), (6, "binary")]:
        check(f"cli.log:{line_no}:" in r.stderr and kind in r.stderr, f"decode reports {kind} at line {line_no}")
    check("errors: 4 (" in r.stderr, "summary counts 4 errors")
    check("1 CAN error frames" in r.stderr, "summary counts the CAN error frame")
    with open(out_csv) as f:
        rows = list(csv.DictReader(f))
    frames = {(row["time"], row["message"]) for row in rows}
    check(len(frames) == 4, f"CSV holds 4 decoded frames (got {sorted(frames)})")
    torque = [row for row in rows if row["signal"] == "joint_torque_nm" and row["node"] == "1"]
    check(len(torque) == 1 and torque[0]["value"] == "2" and torque[0]["unit"] == "Nm",
          f"telemetry_fast joint torque 0x03E8 * 0.002 = 2 Nm ({torque})")
    angle = [row for row in rows if row["signal"] == "link_angle_rad" and row["node"] == "1"]
    check(len(angle) == 1 and angle[0]["value"] == "5", f"link angle 0x186A0 * 0.00005 = 5 rad ({angle})")
    state = [row for row in rows if row["signal"] == "state" and row["message"] == "heartbeat"]
    check([s["label"] for s in state] == ["enabled", "fault"], f"heartbeat state labels ({state})")

    r = subprocess.run([args.can_replay, "decode", log, "-o", out_csv, "--strict"], capture_output=True, text=True)
    check(r.returncode == 1 and "--strict" in r.stderr, "strict decode stops with status 1")
    with open(out_csv) as f:
        check(len({row["time"] for row in csv.DictReader(f)}) == 2, "strict decode wrote the 2 frames before line 3")

    out_json = os.path.join(args.work, "cli.json")
    r = subprocess.run([args.can_replay, "decode", log, "-o", out_json, "--message", "heartbeat", "--node", "3"],
                       capture_output=True, text=True)
    with open(out_json) as f:
        doc = json.load(f)
    check(len(doc) == 1 and doc[0]["node"] == 3 and doc[0]["message"] == "heartbeat"
          and doc[0]["signals"][0] == {"name": "state", "value": 4, "unit": "", "label": "fault"},
          f"JSON array with the filtered frame ({doc})")
    r = subprocess.run([args.can_replay, "decode", log, "--message", "nope"], capture_output=True, text=True)
    check(r.returncode == 2 and "telemetry_fast" in r.stderr, "an unknown --message lists the messages")

    play_log = os.path.join(args.work, "play.log")
    with open(play_log, "w") as f:
        f.write("(10.000000) can0 181#01\n(10.100000) can0 182#02\n(10.200000) can0 20000080#\n")
    r = subprocess.run([args.can_replay, "play", play_log, "--dry-run", "--speed", "4", "--loops", "2",
                        "--remap-node", "1:9"], capture_output=True, text=True)
    lines = r.stdout.split("\n")[:-1]
    ids = [l.split()[2] for l in lines]
    check(r.returncode == 0 and ids == ["189#01", "182#02"] * 2, f"play --dry-run remaps and loops ({ids}, {r.stderr})")
    if len(lines) == 4:
        times = [float(l.split()[0][1:-1]) for l in lines]
        gap = times[1] - times[0]
        check(0.02 <= gap <= 0.2, f"--speed 4 plays a 100 ms gap in ~25 ms (got {gap * 1000:.1f} ms)")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--probe", required=True)
    ap.add_argument("--can-replay", required=True)
    ap.add_argument("--work", required=True)
    args = ap.parse_args()
    try:
        import can  # noqa: F401
    except ImportError:
        print("python-can is missing (apt-get install python3-can): skipped")
        return 77
    for tool in ("log2asc", "asc2log"):
        if shutil.which(tool) is None:
            print(f"{tool} is missing (apt-get install can-utils): skipped")
            return 77
    os.makedirs(args.work, exist_ok=True)
    sample = os.path.join(args.work, "sample.log")
    subprocess.run([args.probe, "write-sample", sample], check=True)
    ours = test_our_writer_python_reader(args, sample)
    test_python_writer_our_reader(args)
    test_can_utils_round_trip(args, sample, ours)
    test_cli(args)
    if FAILURES:
        print(f"{len(FAILURES)} checks failed")
        return 1
    print("all interop and command-line checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
