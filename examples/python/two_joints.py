#!/usr/bin/env python3
"""Two joints moved together: both follow one smooth position trajectory, in step.

    python3 examples/python/two_joints.py [--can can0] [--nodes 1 2] [--output DIR]

Writes two_joints.png (both link angles and their references).
"""
import argparse
import os

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import tjc  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--can", help="SocketCAN interface (default: the SIL)")
    ap.add_argument("--nodes", type=int, nargs=2, default=[1, 2])
    ap.add_argument("--output", default=".", help="directory for the PNG")
    a = ap.parse_args()
    bus = tjc.Bus.socketcan(a.can) if a.can else tjc.Bus.sil(
        nodes=a.nodes, config={"controller": {"gravity_feedforward": True}})
    joints = bus.joints(a.nodes)
    targets = [0.4, -0.3]
    rate, duration = 500.0, 3.5
    for j in joints:
        j.mode = "position"
        j.enable()
    try:
        with bus.stream() as s:
            for i in range(int(duration * rate)):
                x = min(1.0, i / rate / 1.5)
                shape = x * x * (3 - 2 * x)  # smoothstep: zero velocity at both ends
                for j, target in zip(joints, targets):
                    j.position(target * shape)
                    if i % 10 == 0:
                        j.heartbeat()
                bus.sleep(1.0 / rate)
    finally:
        for j in joints:
            j.disable()
    fig, ax = plt.subplots(figsize=(8, 4))
    for j, target in zip(joints, targets):
        keep = s.data["node"] == j.node
        t = s.data["time_s"][keep] - s.data["time_s"][0]
        ax.plot(t, s.data["link_angle_rad"][keep], label=f"node {j.node}")
        ax.axhline(target, color="gray", ls=":")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("link angle [rad]")
    ax.set_title(f"Two joints moved together on {bus.iface}")
    ax.legend()
    ax.grid(True)
    out = os.path.join(a.output, "two_joints.png")
    fig.savefig(out, dpi=100)
    finals = [s.data["link_angle_rad"][s.data["node"] == j.node][-1] for j in joints]
    print(f"{out}: final angles " + ", ".join(f"{q:.3f}" for q in finals) + " rad")


if __name__ == "__main__":
    main()
