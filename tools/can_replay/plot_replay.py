#!/usr/bin/env python3
"""Plots `can_replay firmware --report` output: recorded vs replayed motor torque, and the
difference (called by `can_replay firmware --plot OUT.png`; needs matplotlib)."""
import argparse
import csv
import sys


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--report", required=True, help="CSV written by can_replay firmware --report")
    ap.add_argument("--out", required=True, help="PNG to write")
    args = ap.parse_args()
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plot_replay.py: matplotlib is not installed", file=sys.stderr)
        return 2
    t, rec, rep, diff, div = [], [], [], [], []
    with open(args.report, newline="") as f:
        for row in csv.DictReader(f):
            t.append(float(row["time_s"]))
            rec.append(float(row["recorded_nm"]))
            rep.append(float(row["replayed_nm"]))
            diff.append(float(row["replayed_nm"]) - float(row["recorded_nm"]))
            div.append(row["diverged"] == "1")
    fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(10, 6))
    a.plot(t, rec, label="recorded", linewidth=1.0)
    a.plot(t, rep, label="replayed", linewidth=1.0, linestyle="--")
    a.set_ylabel("motor torque [Nm]")
    a.legend(loc="upper right")
    first = next((t[i] for i, d in enumerate(div) if d), None)
    if first is not None:
        for ax in (a, b):
            ax.axvline(first, color="red", linewidth=0.8)
        a.set_title(f"first divergence at t = {first:.6f} s")
    else:
        a.set_title("no divergence")
    b.plot(t, diff, color="black", linewidth=0.8)
    b.set_ylabel("replayed - recorded [Nm]")
    b.set_xlabel("time after the log's first frame [s]")
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    return 0


if __name__ == "__main__":
    sys.exit(main())
