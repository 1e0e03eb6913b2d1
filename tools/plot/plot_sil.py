#!/usr/bin/python3
"""Plots joint_sil CSV logs in the style of the paper's Fig. 5 and 6: for each controller the
reference and measured joint torque, then the torque errors of all controllers together (and the
link angle against its reference for position scenarios).

usage: plot_sil.py --out OUT.png [--title T] LABEL=FILE.csv [LABEL=FILE.csv ...]
"""
import argparse

from plot_common import load_csv, plt

COLUMNS = ["t", "q", "q_ref", "dq", "theta_m", "tau", "tau_true", "tau_ref", "tau_m", "tau_e",
           "mode", "fault", "status"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--title", default="")
    ap.add_argument("--metrics-from", type=float, default=0.0,
                    help="RMS in the legend from this time on (joint_sil's metrics window)")
    ap.add_argument("runs", nargs="+", help="LABEL=FILE.csv")
    args = ap.parse_args()
    runs = []
    for spec in args.runs:
        label, _, path = spec.partition("=")
        runs.append((label, load_csv(path, COLUMNS)))

    position = any(max(abs(v) for v in d["q_ref"]) > 0 for _, d in runs)
    rows = len(runs) + 1 + (1 if position else 0)
    fig, axes = plt.subplots(rows, 1, figsize=(10, 2.6 * rows), sharex=True, squeeze=False)
    axes = axes[:, 0]
    names = {"dob": "PI + disturbance observer", "friction": "PI + friction compensator",
             "none": "PI only"}
    colours = {"dob": "tab:blue", "friction": "tab:red", "none": "tab:green"}
    for ax, (label, d) in zip(axes, runs):
        ax.plot(d["t"], d["tau_ref"], "k--", lw=1.2, label="reference torque")
        ax.plot(d["t"], d["tau"], color=colours.get(label, "tab:blue"), lw=0.8,
                label="measured torque")
        ax.set_ylabel("torque [Nm]")
        ax.set_title(names.get(label, label))
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    ax = axes[len(runs)]
    for label, d in runs:
        err = [r - m for r, m in zip(d["tau_ref"], d["tau_true"])]
        window = [e for t, e in zip(d["t"], err) if t >= args.metrics_from] or err
        rms = (sum(e * e for e in window) / len(window)) ** 0.5
        since = f" from {args.metrics_from:g} s" if args.metrics_from > 0 else ""
        ax.plot(d["t"], err, color=colours.get(label, None), lw=0.8,
                label=f"{names.get(label, label)} (RMS{since} {rms:.4f} Nm)")
    if args.metrics_from > 0:
        ax.axvspan(d["t"][0], args.metrics_from, color="0.9", zorder=0, label="start-up transient")
    ax.set_ylabel("torque error [Nm]")
    ax.set_title("torque error (reference - joint torque)")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    if position:
        ax = axes[-1]
        ax.plot(runs[0][1]["t"], runs[0][1]["q_ref"], "k--", lw=1.2, label="q_ref")
        for label, d in runs:
            ax.plot(d["t"], d["q"], color=colours.get(label, None), lw=0.8, label=f"q ({label})")
        ax.set_ylabel("link angle [rad]")
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    if args.title:
        fig.suptitle(f"joint_sil: {args.title}")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)


if __name__ == "__main__":
    main()
