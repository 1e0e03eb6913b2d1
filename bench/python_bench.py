#!/usr/bin/env python3
"""tjc from Python against the in-process SIL (docs/PERFORMANCE.md, "Python").

1. Six joints streamed at 1 kHz for 10 s (virtual time): torque setpoints to every joint each
   period, every telemetry_fast frame collected; counts the samples and the ones lost.
2. Echo round trips from Python and from jointctl in the same run, the same exchange (one echo
   request, wait for its answer, the next at once): a Python loop of 50000 j.echo() calls, each a
   call through the binding, against jointctl latency --interval 0 (its C++ loop; the wall-time
   difference of a 50000- and a 5000-request run takes out its start-up). Reported: the round trip
   on the bus (virtual time) and the host's wall time per request, interleaved, best of nine.

    PYTHONPATH=build/host/python /usr/bin/python3 bench/python_bench.py build/host/tools/jointctl/jointctl

With --vcan IFACE, only part 2, over SocketCAN against joint_sil --can (node 1), 2000 and 200
requests, best of five; in the SocketCAN VM: cmake --build build/host --target run_vm_python_bench
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import time
from typing import Optional, Tuple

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


def python_echo(count: int, vcan: Optional[str]) -> Tuple[float, float]:
    """A Python loop of `count` j.echo() calls (one request and its answer each): the host's wall
    time per request in microseconds and the median round trip on the bus."""
    j = (tjc.Bus.socketcan(vcan) if vcan else tjc.Bus.sil(nodes=[1])).joint(1)
    j.echo()  # the first answer comes at another phase of the joint's tick
    rtt = []
    t0 = time.perf_counter()
    for _ in range(count):
        rtt.append(j.echo())
    wall = time.perf_counter() - t0
    return wall / count * 1e6, statistics.median(rtt)


def python_series(count: int, vcan: Optional[str]) -> Tuple[float, float]:
    """For comparison only: the same exchanges in one j.latency() call (the C++ loop jointctl
    runs, in the Python process), wall time per request and the median round trip."""
    j = (tjc.Bus.socketcan(vcan) if vcan else tjc.Bus.sil(nodes=[1])).joint(1)
    j.echo()
    t0 = time.perf_counter()
    st = j.latency(count=count, interval_s=0.0)
    wall = time.perf_counter() - t0
    assert st["received"] == count, st
    return wall / count * 1e6, st["median_us"]


def jointctl_run(jointctl: str, count: int, vcan: Optional[str]) -> Tuple[float, float]:
    bus = ["--can", vcan, "--node", "1", "--timeout", "2000"] if vcan else ["--sil", "1"]
    t0 = time.perf_counter()
    out = subprocess.run([jointctl, *bus, "latency", "-c", str(count), "--interval", "0"],
                         capture_output=True, text=True, check=True).stdout
    wall = time.perf_counter() - t0
    m = re.search(r"(\d+) of (\d+) answered: .* median (\d+) us", out)
    if m is None or m.group(1) != m.group(2):
        raise SystemExit(f"jointctl latency: unexpected output: {out!r}")
    return wall, float(m.group(3))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("jointctl", help="the jointctl to compare with")
    ap.add_argument("--vcan", metavar="IFACE",
                    help="echo over this SocketCAN interface (node 1, joint_sil --can) instead of "
                         "the SIL; no stream part (tests/python/vm_python_bench.sh)")
    args = ap.parse_args()
    jointctl, vcan = args.jointctl, args.vcan
    load_before = os.getloadavg()
    if vcan:  # real time: each round trip waits for the joint's tick
        count, short, rounds = 2000, 200, 5
    else:
        stream_six(fd=False)
        stream_six(fd=True)
        count, short, rounds = 50000, 5000, 9
    py, series, jc_short, jc_long = [], [], [], []
    median = {}
    for r in range(rounds):  # interleaved, the best of each: the machine is shared
        p, median["python"] = python_echo(count, vcan)
        ws, _ = jointctl_run(jointctl, short, vcan)
        wl, median["jointctl"] = jointctl_run(jointctl, count, vcan)
        q, median["series"] = python_series(count, vcan)
        py.append(p)
        series.append(q)
        jc_short.append(ws)
        jc_long.append(wl)
        print(f"  echo round {r + 1} of {rounds}: python {p:.2f} us, series {q:.2f} us, "
              f"jointctl {(wl - ws) / (count - short) * 1e6:.2f} us", file=sys.stderr)
    # jointctl's time per request: the difference of its fastest long and fastest short run
    # (which takes out its start-up); the median of the rounds' differences beside it.
    per_round = [(wl - ws) / (count - short) * 1e6 for ws, wl in zip(jc_short, jc_long)]
    best = {"python": min(py), "series": min(series),
            "jointctl": (min(jc_long) - min(jc_short)) / (count - short) * 1e6}
    typical = {"python": statistics.median(py), "series": statistics.median(series),
               "jointctl": statistics.median(per_round)}
    labels = {"python": "python, a loop of j.echo()  ", "series": "python, one j.latency() call",
              "jointctl": "jointctl latency            "}
    for name in best:
        print(f"echo {labels[name]}: round trip on the bus (median) {median[name]:.0f} us, "
              f"host wall time per request: best {best[name]:.2f} us, "
              f"median of {rounds} rounds {typical[name]:.2f} us")
    print(f"python / jointctl: bus round trip {median['python'] / median['jointctl']:.3f}x, "
          f"wall per request {best['python'] / best['jointctl']:.3f}x (best), "
          f"{typical['python'] / typical['jointctl']:.3f}x (median)")
    print(f"load average (1, 5, 15 min): before {', '.join(f'{x:.1f}' for x in load_before)}, "
          f"after {', '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
