#!/usr/bin/env python3
"""A joint torque step, plotted: the reference and the measured joint torque.

    python3 examples/python/torque_step.py [--can can0 | --sil] [--node 1] [--output DIR]

Without --can it runs against the in-process SIL. Writes torque_step.png.
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import tjc  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--can", help="SocketCAN interface (default: the SIL)")
    ap.add_argument("--node", type=int, default=1)
    ap.add_argument("--step", type=float, default=2.0, help="step size, Nm")
    ap.add_argument("--output", default=".", help="directory for the PNG")
    a = ap.parse_args()
    bus = tjc.Bus.socketcan(a.can) if a.can else tjc.Bus.sil(nodes=[a.node])
    with bus.joint(a.node) as j:  # disabled when the block ends or raises
        j.mode = "torque"
        j.enable()
        with j.stream() as s:
            j.hold_torque(0.0, seconds=0.1)
            j.hold_torque(a.step, seconds=0.4)
    d = s.data
    t = d["time_s"] - d["time_s"][0]
    ref = (t >= 0.1) * a.step
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(t, ref, "k--", label="setpoint")
    ax.plot(t, d["joint_torque_nm"], label="joint torque (measured)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("torque [Nm]")
    ax.set_title(f"Torque step, node {a.node} on {bus.iface} ({s.lost} samples lost)")
    ax.legend()
    ax.grid(True)
    out = os.path.join(a.output, "torque_step.png")
    fig.savefig(out, dpi=100)
    print(f"{out}: final torque {d['joint_torque_nm'][-1]:.3f} Nm of {a.step} Nm")


if __name__ == "__main__":
    main()
