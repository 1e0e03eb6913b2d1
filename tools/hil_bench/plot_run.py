#!/usr/bin/python3
"""hil_bench scenarios as PNGs: torque (measured, commanded), angle (measured, commanded) and the
drive state over time, from the CSV hil_bench writes per scenario, with each step's start, each
injection and each fault marked by name (the events CSV beside it).

    plot_run.py [--simulated] --job CSV PNG TITLE EVENTS [--job ...]   (hil_bench: all at once)
    plot_run.py CSV PNG [--title T] [--events EVENTS] [--simulated]     (one)

One process for all of a report's plots: Python and matplotlib start once. A job that fails is
reported and the others are still drawn; the exit status is 1 when any failed."""
import argparse
import csv
import math
import sys

try:
    import matplotlib
except ImportError:  # tjc-tools only recommends it
    sys.exit("plot_run.py: needs matplotlib (Debian: apt install python3-matplotlib)")

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STATES = ["disabled", "ready", "enabled", "quick_stop", "fault"]
MARK = {"step": ("0.55", ":"), "inject": ("tab:purple", "--"), "fault": ("tab:red", "-")}


def col(rows, name):
    return [float(r[name]) if r[name] != "" else math.nan for r in rows]


def read_events(path):
    if not path:
        return []
    with open(path, newline="") as f:
        return [(float(r["t_s"]), r["kind"], r["label"]) for r in csv.DictReader(f)]


def plot(csv_path, png, title, events_path, simulated):
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError("no samples")
    events = read_events(events_path)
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
    ax[2].set_xlabel("time [s, simulated]" if simulated else "time [s]")
    for x in ax:
        x.grid(alpha=0.3)
    # Every event a vertical line through all three panels, its name at the top of the first
    # (steps grey and dotted, injections purple, faults red), staggered so neighbours stay legible.
    for i, (te, kind, label) in enumerate(events):
        color, style = MARK.get(kind, ("0.3", ":"))
        for x in ax:
            x.axvline(te, color=color, ls=style, lw=0.9, alpha=0.8)
        ax[0].annotate(label, xy=(te, 1.0), xycoords=("data", "axes fraction"),
                       xytext=(2, -10 - 9 * (i % 3)), textcoords="offset points",
                       fontsize=6.5, color=color, rotation=0, va="top")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(png, dpi=90)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", nargs="?")
    ap.add_argument("png", nargs="?")
    ap.add_argument("--title", default="")
    ap.add_argument("--events", default="")
    ap.add_argument("--simulated", action="store_true", help="the times are simulated seconds (SIL)")
    ap.add_argument("--job", nargs=4, action="append", default=[],
                    metavar=("CSV", "PNG", "TITLE", "EVENTS"))
    a = ap.parse_args()
    jobs = list(a.job)
    if a.csv and a.png:
        jobs.append([a.csv, a.png, a.title, a.events])
    if not jobs:
        ap.error("nothing to plot: CSV PNG or --job")
    failed = 0
    for csv_path, png, title, events in jobs:
        try:
            plot(csv_path, png, title, events, a.simulated)
        except Exception as e:  # one bad scenario must not cost the others their plots
            print(f"plot_run: {png}: {e}", file=sys.stderr)
            failed += 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
