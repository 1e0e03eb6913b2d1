#!/usr/bin/env python3
"""A torque sine sweep and its Bode plot (measured joint torque over the setpoint).

    python3 examples/python/sine_sweep.py [--can can0] [--node 1] [--output DIR]

At each frequency the joint follows a sine torque setpoint for a few periods; gain and phase
come from the fundamental of both signals. Writes sine_sweep.png.
"""
import argparse
import os

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import tjc  # noqa: E402


def response(j: tjc.Joint, f_hz: float, amplitude: float, rate_hz: float = 1000.0):
    """Gain and phase (deg) of the joint torque at f_hz."""
    periods = max(3, int(round(f_hz * 0.3)))
    n = int(round(periods / f_hz * rate_hz))
    with j.stream() as s:
        t0 = j.bus.now()
        for i in range(n):
            j.torque(amplitude * np.sin(2 * np.pi * f_hz * i / rate_hz))
            if i % 20 == 0:
                j.heartbeat()
            j.bus.sleep(1.0 / rate_hz)
    t = s.data["time_s"] - t0
    y = s.data["joint_torque_nm"]
    keep = t > 1.0 / f_hz  # the first period is the transient
    t, y = t[keep], y[keep]
    ref = np.exp(-2j * np.pi * f_hz * t)
    y_f = np.sum(y * ref)
    # The setpoint sent for a sample seen at t was the one of the previous tick.
    u_f = np.sum(amplitude * np.sin(2 * np.pi * f_hz * (np.round(t * rate_hz) / rate_hz)) * ref)
    h = y_f / u_f
    return abs(h), np.degrees(np.angle(h))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--can", help="SocketCAN interface (default: the SIL)")
    ap.add_argument("--node", type=int, default=1)
    ap.add_argument("--amplitude", type=float, default=1.0, help="Nm")
    ap.add_argument("--output", default=".", help="directory for the PNG")
    a = ap.parse_args()
    bus = tjc.Bus.socketcan(a.can) if a.can else tjc.Bus.sil(nodes=[a.node])
    freqs = np.logspace(np.log10(1.0), np.log10(100.0), 12)
    with bus.joint(a.node) as j:
        j.mode = "torque"
        j.enable()
        gains, phases = zip(*(response(j, f, a.amplitude) for f in freqs))
    phases = np.degrees(np.unwrap(np.radians(phases)))  # continuous across -180 deg
    fig, (g, ph) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    g.semilogx(freqs, 20 * np.log10(gains), "o-")
    g.set_ylabel("gain [dB]")
    g.grid(True, which="both")
    g.set_title(f"Closed torque loop, node {a.node} on {bus.iface}")
    ph.semilogx(freqs, phases, "o-")
    ph.set_ylabel("phase [deg]")
    ph.set_xlabel("frequency [Hz]")
    ph.grid(True, which="both")
    out = os.path.join(a.output, "sine_sweep.png")
    fig.savefig(out, dpi=100)
    print(f"{out}: gain at {freqs[0]:.1f} Hz {20 * np.log10(gains[0]):.2f} dB, "
          f"at {freqs[-1]:.0f} Hz {20 * np.log10(gains[-1]):.2f} dB")


if __name__ == "__main__":
    main()
