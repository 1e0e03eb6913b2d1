#!/usr/bin/env python3
"""Checks 'name: N' lines of QEMU run logs against a budget (the issue's cost targets)."""
import argparse
import re
import sys

ap = argparse.ArgumentParser()
ap.add_argument("--log", action="append", required=True)
ap.add_argument("--name", required=True)
ap.add_argument("--regex", help="the line's pattern, its first group the number (default: 'NAME: N')")
ap.add_argument("--max", type=int, required=True)
a = ap.parse_args()
bad = 0
for path in a.log:
    try:
        text = open(path, errors="replace").read()
    except OSError as e:
        print(f"FAIL: {path}: {e}")
        bad += 1
        continue
    pattern = a.regex if a.regex else rf"^{re.escape(a.name)}: (\d+)"
    vals = [int(v) for v in re.findall(pattern, text, re.M)]
    if not vals:
        print(f"FAIL: {path}: no '{a.name}: N' line")
        bad += 1
        continue
    v = max(vals)
    ok = v <= a.max
    print(f"{path}: {a.name} {v} (budget {a.max}) {'ok' if ok else 'OVER BUDGET'}")
    bad += 0 if ok else 1
sys.exit(1 if bad else 0)
