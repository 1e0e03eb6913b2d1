#!/usr/bin/env python3
"""Checks of what the repository ships for users without a build.

  dbc        the committed DBCs (dbc/) are byte for byte the generator's output of this build
  canconvert Debian canmatrix's converter (`python3 -m canmatrix.cli.convert`, the command
             docs/CAN_REPLAY.md gives) turns each DBC into KCD and JSON holding every message of
             the DBC (exit 77 without python3-canmatrix)
  sample     samples/sil_torque_step.log decodes without an error (long and wide), holds the raw
             tick stream, and `can_replay firmware` replays it (ticks compared)
"""
import argparse
import csv
import json
import os
import re
import subprocess
import sys


def fail(msg):
    print("FAIL:", msg)
    return 1


def check_dbc(a):
    rc = 0
    for gen, shipped in zip(a.generated, a.shipped):
        with open(gen, "rb") as f:
            g = f.read()
        try:
            with open(shipped, "rb") as f:
                s = f.read()
        except OSError as e:
            rc = fail(f"{shipped}: {e}")
            continue
        if g != s:
            rc = fail(f"{shipped} is stale against the spec's generated {gen}: refresh it with "
                      f"`cmake --build build/host --target dbc_update` and commit it")
        else:
            print(f"{shipped}: current ({len(s)} bytes)")
    return rc


def spec_messages(dbc_text):
    return re.findall(r"^BO_ \d+ (\w+):", dbc_text, re.M)


def check_canconvert(a):
    if subprocess.run([a.python, "-c", "import canmatrix.cli.convert"],
                      capture_output=True).returncode != 0:
        print(f"{a.python} has no canmatrix (apt-get install python3-canmatrix): skipped")
        return 77
    os.makedirs(a.work, exist_ok=True)
    rc = 0
    for dbc in a.shipped:
        with open(dbc) as f:
            names = set(spec_messages(f.read()))
        if len(names) < 10:
            rc = fail(f"{dbc}: only {len(names)} messages")
        base = os.path.join(a.work, os.path.splitext(os.path.basename(dbc))[0])
        for ext in ("kcd", "json"):
            out = f"{base}.{ext}"
            if os.path.exists(out):
                os.remove(out)
            p = subprocess.run([a.python, "-m", "canmatrix.cli.convert", dbc, out],
                               capture_output=True, text=True)
            if p.returncode != 0 or not os.path.exists(out):
                rc = fail(f"canconvert {dbc} {out}: exit {p.returncode}: {p.stderr[-1500:]}")
                continue
            with open(out) as f:
                text = f.read()
            if ext == "json":
                found = {m["name"] for m in json.loads(text)["messages"]}
            else:
                found = set(re.findall(r'<Message [^>]*name="(\w+)"', text))
            if found != names:
                rc = fail(f"{out}: messages {sorted(found ^ names)} differ from the DBC's")
            else:
                print(f"{out}: {len(found)} messages")
    return rc


def check_sample(a):
    os.makedirs(a.work, exist_ok=True)
    rc = 0
    size = os.path.getsize(a.log)
    if size >= 200_000:
        rc = fail(f"{a.log} is {size} bytes: keep the sample under 200 KB")
    wide = os.path.join(a.work, "sample_wide.csv")
    for extra, out in (([], os.path.join(a.work, "sample.csv")), (["--wide"], wide)):
        p = subprocess.run([a.can_replay, "decode", a.log, "-o", out] + extra,
                           capture_output=True, text=True)
        if p.returncode != 0 or "errors: 0" not in p.stderr:
            rc = fail(f"decode {extra}: exit {p.returncode}: {p.stderr[-1500:]}")
    with open(wide, newline="") as f:
        rows = list(csv.DictReader(f))
    count = {}
    for r in rows:
        count[r["message"]] = count.get(r["message"], 0) + 1
    for m in ("raw_tick", "raw_tick_torque", "raw_tick_output", "telemetry_fast",
              "torque_setpoint", "state_command"):
        if count.get(m, 0) == 0:
            rc = fail(f"the sample has no {m} frame ({count})")
    if count.get("raw_tick", 0) < 200:
        rc = fail(f"only {count.get('raw_tick', 0)} raw ticks")
    states = {r["telemetry_fast.state_name"] for r in rows if r["message"] == "telemetry_fast"}
    if "enabled" not in states:
        rc = fail(f"the joint is never enabled in the sample: {states}")
    if not all(r["dir"] in ("R", "T") for r in rows):
        rc = fail("a frame without its direction")
    p = subprocess.run([a.can_replay, "firmware", a.log], capture_output=True, text=True)
    m = re.search(r"compared (\d+)", p.stderr)
    compared = int(m.group(1)) if m else 0
    # Exit 1 would be a divergence: the firmware's controller changed since the sample was
    # recorded (record it again: the sample_log_update target); either way it was replayed.
    if p.returncode not in (0, 1) or compared < 200:
        rc = fail(f"can_replay firmware: exit {p.returncode}, {compared} ticks compared: "
                  f"{p.stderr[-1500:]}")
    else:
        verdict = re.search(r"result: (.*)", p.stderr)
        print(f"can_replay firmware: {compared} ticks compared, "
              f"{verdict.group(1) if verdict else '?'}")
    print(f"{a.log}: {size} bytes, {len(rows)} frames: {count}")
    return rc


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("what", choices=["dbc", "canconvert", "sample"])
    ap.add_argument("--generated", nargs="*", default=[])
    ap.add_argument("--shipped", nargs="*", default=[])
    ap.add_argument("--python", default="/usr/bin/python3")
    ap.add_argument("--can-replay")
    ap.add_argument("--log")
    ap.add_argument("--work", default=".")
    a = ap.parse_args()
    return {"dbc": check_dbc, "canconvert": check_canconvert, "sample": check_sample}[a.what](a)


if __name__ == "__main__":
    sys.exit(main())
