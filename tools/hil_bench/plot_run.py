#!/usr/bin/python3
"""One hil_bench scenario as a PNG: torque (measured, commanded), angle (measured, commanded) and
the drive state over time, from the CSV hil_bench writes per scenario."""
import argparse
import csv
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STATES = ["disabled", "ready", "enabled", "quick_stop", "fault"]


def col(rows, name):
    return [float(r[name]) if r[name] != "" else math.nan for r in rows]


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    with open(a.csv, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit("no samples")
    t = col(rows, "t_s")
    fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True,
                           gridspec_kw={"height_ratios": [3, 3, 1]})
    ax[0].plot(t, col(rows, "torque_cmd_nm"), "k--", lw=1, label="commanded")
    ax[0].plot(t, col(rows, "torque_nm"), lw=1, label="joint torque (sensor)")
    ax[0].set_ylabel("torque [Nm]")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].plot(t, col(rows, "angle_cmd_rad"), "k--", lw=1, label="commanded")
    ax[1].plot(t, col(rows, "angle_rad"), lw=1, label="link angle")
    ax[1].set_ylabel("angle [rad]")
    ax[1].legend(loc="upper right", fontsize=8)
    ax[2].step(t, col(rows, "state"), where="post", lw=1)
    ax[2].set_yticks(range(len(STATES)))
    ax[2].set_yticklabels(STATES, fontsize=7)
    ax[2].set_xlabel("time [s]")
    for x in ax:
        x.grid(alpha=0.3)
    fig.suptitle(a.title)
    fig.tight_layout()
    fig.savefig(a.png, dpi=90)


if __name__ == "__main__":
    main()
