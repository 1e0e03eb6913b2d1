#!/usr/bin/env python3
"""tjc from Python against the in-process SIL (docs/PERFORMANCE.md, "Python").

1. Six joints streamed at 1 kHz for 10 s (virtual time): torque setpoints to every joint each
   period, every telemetry_fast frame collected; counts the samples and the ones lost.
2. Echo round trips from Python and from jointctl in the same run: the round trip on the bus
   (virtual time, the same protocol exchange) and the host's wall time per request, from the
   difference of a long and a short run (which takes out jointctl's start-up), interleaved, the best of seven each.

    PYTHONPATH=build/host/python /usr/bin/python3 bench/python_bench.py build/host/tools/jointctl/jointctl
"""
import re
import subprocess
import sys
import time

import tjc


def stream_six(fd: bool, seconds: float = 10.0) -> None:
    nodes = list(range(1, 7))
    # CAN FD (5 Mbit/s data phase): six telemetry frames and six setpoints a millisecond
    # need ~1.3 ms of a classic 1 Mbit/s bus, which cannot carry them (samples are lost).
    bus = tjc.Bus.sil(nodes=nodes, fd=fd)
    joints = bus.joints(nodes)
    for j in joints:
        j.enable()
    periods = int(seconds * 1000)
    t0 = time.perf_counter()
    with bus.stream() as s:
        for i in range(periods):
            for j in joints:
                j.torque(0.5)
            if i % 20 == 0:
                for j in joints:
                    j.heartbeat()
            bus.sleep(0.001)
            if i % 1000 == 999:
                print(f"  streamed {(i + 1) / 1000:.0f} of {seconds:.0f} s", file=sys.stderr)
    wall = time.perf_counter() - t0
    per_node = [int((s.data["node"] == n).sum()) for n in nodes]
    states = set(s.data["state"][-6:].tolist())
    print(f"stream ({'CAN FD' if fd else 'classic CAN'}): 6 joints x {seconds:.0f} s at 1 kHz: samples per joint {per_node}, "
          f"lost {s.lost}, all enabled at the end: {states == {2}}, wall {wall:.2f} s "
          f"({seconds / wall:.1f}x real time)")


def python_echo(count: int) -> float:
    j = tjc.Bus.sil(nodes=[1]).joint(1)
    t0 = time.perf_counter()
    st = j.latency(count=count, interval_s=0.001)
    wall = time.perf_counter() - t0
    assert st["received"] == count
    return wall, st["median_us"]


def jointctl_echo(jointctl: str, count: int) -> float:
    t0 = time.perf_counter()
    out = subprocess.run([jointctl, "--sil", "1", "latency", "-c", str(count), "--interval", "1"],
                         capture_output=True, text=True, check=True).stdout
    wall = time.perf_counter() - t0
    median = float(re.search(r"median (\d+) us", out).group(1))
    return wall, median


def main() -> None:
    jointctl = sys.argv[1]
    stream_six(fd=False)
    stream_six(fd=True)
    short, long_ = 2000, 20000
    tools = (("python", python_echo), ("jointctl", lambda n: jointctl_echo(jointctl, n)))
    best = {name: float("inf") for name, _ in tools}
    median = {}
    for _ in range(7):  # interleaved, the best of seven each: the machine is shared
        for name, f in tools:
            (ws, _), (wl, median[name]) = f(short), f(long_)
            best[name] = min(best[name], (wl - ws) / (long_ - short) * 1e6)
    rows = [(name, median[name], best[name]) for name, _ in tools]
    for name, median, per in rows:
        print(f"echo {name:8s}: round trip on the bus (median) {median:.0f} us, "
              f"host wall time per request {per:.2f} us")
    print(f"python / jointctl: bus round trip {rows[0][1] / rows[1][1]:.3f}x, "
          f"wall per request {rows[0][2] / rows[1][2]:.3f}x")


if __name__ == "__main__":
    main()
