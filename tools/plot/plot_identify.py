#!/usr/bin/python3
"""Plots of jointctl identify's report: the locked joint's frequency response tau / u measured at
the excitation's lines against the identified model (bode.png), the drive's torque over the last
excitation period as measured and as the fitted motor equation gives it (time_fit.png), and the
residuals of both (residuals.png).

usage: plot_identify.py --bode BODE.csv --time TIME.csv --out-dir DIR
"""
import argparse
import os

from plot_common import load_csv, plt, save

BODE = ["f_hz", "measured_db", "measured_deg", "model_db", "model_deg", "error_pct"]
TIME = ["t_s", "u_measured_nm", "u_model_nm"]


def measured_vs_model(ax, b, quantity, ylabel, labels=False):
    """One Bode panel: the measured lines as dots, the model as a line."""
    ax.semilogx(b["f_hz"], b[f"measured_{quantity}"], "o", ms=4,
                label="measured (excitation lines)" if labels else None)
    ax.semilogx(b["f_hz"], b[f"model_{quantity}"], "-", label="identified model" if labels else None)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bode", required=True)
    ap.add_argument("--time", required=True)
    ap.add_argument("--out-dir", required=True)
    args = ap.parse_args()
    b = load_csv(args.bode, BODE)
    t = load_csv(args.time, TIME)

    fig, (mag, ph) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    measured_vs_model(mag, b, "db", "|tau / u| [dB]", labels=True)
    mag.set_title("Locked joint: joint torque per motor torque")
    mag.legend(fontsize=8)
    measured_vs_model(ph, b, "deg", "phase [deg]")
    ph.set_xlabel("frequency [Hz]")
    save(fig, os.path.join(args.out_dir, "bode.png"))

    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t["t_s"], t["u_measured_nm"], lw=0.8, label="measured (drive reply)")
    ax.plot(t["t_s"], t["u_model_nm"], lw=0.8, label="model (fitted motor equation)")
    ax.set_xlabel("time in the period [s]")
    ax.set_ylabel("motor torque [Nm]")
    ax.set_title("Time-domain fit, the last excitation period")
    ax.legend(fontsize=8)
    save(fig, os.path.join(args.out_dir, "time_fit.png"))

    fig, (rt, rf) = plt.subplots(2, 1, figsize=(8, 5.5))
    resid = [m - p for m, p in zip(t["u_measured_nm"], t["u_model_nm"])]
    rt.plot(t["t_s"], resid, lw=0.6)
    rt.set_xlabel("time in the period [s]")
    rt.set_ylabel("u measured - model [Nm]")
    rt.set_title("Residuals")
    rf.semilogx(b["f_hz"], b["error_pct"], "o-", ms=4)
    rf.set_xlabel("frequency [Hz]")
    rf.set_ylabel("|measured - model| / |model| [%]")
    rf.grid(True, which="both", alpha=0.3)
    save(fig, os.path.join(args.out_dir, "residuals.png"))


if __name__ == "__main__":
    main()
