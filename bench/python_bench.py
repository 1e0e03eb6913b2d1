#!/usr/bin/env python3
"""tjc from Python against the in-process SIL (docs/PERFORMANCE.md, "Python").

1. Six joints streamed at 1 kHz for 10 s (virtual time): torque setpoints to every joint each
   period, every telemetry_fast frame collected; counts the samples and the ones lost.
2. Echo round trips from Python and from jointctl in the same run, the same exchange (one echo
   request, wait for its answer, the next at once): a Python loop of 50000 j.echo() calls, each a
   call through the binding, against jointctl latency --interval 0 (its C++ loop; the
   difference of a 50000- and a 5000-request run takes out its start-up). Reported: the round trip
   on the bus (virtual time) and the host's time per request, wall and CPU (the process's user +
   system time: on a shared machine the wall time also counts the time other processes ran),
   interleaved, best and median of nine rounds.

    PYTHONPATH=build/host/python /usr/bin/python3 bench/python_bench.py build/host/tools/jointctl/jointctl

With --vcan IFACE, only part 2, over SocketCAN against joint_sil --can (node 1), 2000 and 200
requests, nine rounds; in the SocketCAN VM: cmake --build build/host --target run_vm_python_bench
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import time
from typing import Dict, List, Optional, Tuple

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


def python_echo(count: int, vcan: Optional[str]) -> Tuple[float, float, float]:
    """A Python loop of `count` j.echo() calls (one request and its answer each): the host's wall
    and CPU time per request in microseconds and the median round trip on the bus."""
    j = (tjc.Bus.socketcan(vcan) if vcan else tjc.Bus.sil(nodes=[1])).joint(1)
    j.echo()  # the first answer comes at another phase of the joint's tick
    rtt = []
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(count):
        rtt.append(j.echo())
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return wall / count * 1e6, cpu / count * 1e6, statistics.median(rtt)


def python_series(count: int, vcan: Optional[str]) -> Tuple[float, float, float]:
    """For comparison only: the same exchanges in one j.latency() call (the C++ loop jointctl
    runs, in the Python process), wall and CPU time per request and the median round trip."""
    j = (tjc.Bus.socketcan(vcan) if vcan else tjc.Bus.sil(nodes=[1])).joint(1)
    j.echo()
    t0, c0 = time.perf_counter(), time.process_time()
    st = j.latency(count=count, interval_s=0.0)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    assert st["received"] == count, st
    return wall / count * 1e6, cpu / count * 1e6, st["median_us"]


def jointctl_run(jointctl: str, count: int, vcan: Optional[str]) -> Tuple[float, float, float]:
    """jointctl latency: its wall and CPU time (user + system, from wait4) in seconds, whole run,
    and the median round trip."""
    bus = ["--can", vcan, "--node", "1", "--timeout", "2000"] if vcan else ["--sil", "1"]
    t0 = time.perf_counter()
    p = subprocess.Popen([jointctl, *bus, "latency", "-c", str(count), "--interval", "0"],
                         stdout=subprocess.PIPE, text=True)
    assert p.stdout is not None
    out = p.stdout.read()
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    m = re.search(r"(\d+) of (\d+) answered: .* median (\d+) us", out)
    if p.returncode != 0 or m is None or m.group(1) != m.group(2):
        raise SystemExit(f"jointctl latency: exit {p.returncode}, unexpected output: {out!r}")
    return wall, usage.ru_utime + usage.ru_stime, float(m.group(3))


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
        count, short, rounds = 2000, 200, 9
    else:
        stream_six(fd=False)
        stream_six(fd=True)
        count, short, rounds = 50000, 5000, 9
    names = ("python", "series", "jointctl")
    # per request, in microseconds: wall and CPU time of each round
    wall: Dict[str, List[float]] = {n: [] for n in names}
    cpu: Dict[str, List[float]] = {n: [] for n in names}
    jc: Dict[str, List[Tuple[float, float]]] = {"short": [], "long": []}
    median = {}
    for r in range(rounds):  # interleaved: the machine is shared
        w, c, median["python"] = python_echo(count, vcan)
        wall["python"].append(w)
        cpu["python"].append(c)
        ws, cs, _ = jointctl_run(jointctl, short, vcan)
        wl, cl, median["jointctl"] = jointctl_run(jointctl, count, vcan)
        jc["short"].append((ws, cs))
        jc["long"].append((wl, cl))
        # jointctl's time per request: the difference of a long and a short run (which takes
        # out its start-up)
        wall["jointctl"].append((wl - ws) / (count - short) * 1e6)
        cpu["jointctl"].append((cl - cs) / (count - short) * 1e6)
        w, c, median["series"] = python_series(count, vcan)
        wall["series"].append(w)
        cpu["series"].append(c)
        print(f"  echo round {r + 1} of {rounds}: " + ", ".join(
            f"{n} {wall[n][-1]:.2f} us wall / {cpu[n][-1]:.2f} us CPU" for n in names),
            file=sys.stderr)
    # Best: Python's fastest round; jointctl's fastest long run less its fastest short one.
    best_jc = {k: [min(x[i] for x in jc[k]) for i in (0, 1)] for k in jc}
    best = {
        "wall": {"python": min(wall["python"]), "series": min(wall["series"]),
                 "jointctl": (best_jc["long"][0] - best_jc["short"][0]) / (count - short) * 1e6},
        "CPU": {"python": min(cpu["python"]), "series": min(cpu["series"]),
                "jointctl": (best_jc["long"][1] - best_jc["short"][1]) / (count - short) * 1e6},
    }
    typical = {"wall": {n: statistics.median(wall[n]) for n in names},
               "CPU": {n: statistics.median(cpu[n]) for n in names}}
    labels = {"python": "python, a loop of j.echo()  ", "series": "python, one j.latency() call",
              "jointctl": "jointctl latency            "}
    for name in names:
        print(f"echo {labels[name]}: round trip on the bus (median) {median[name]:.0f} us; "
              f"host time per request, best / median of {rounds} rounds: "
              f"wall {best['wall'][name]:.2f} / {typical['wall'][name]:.2f} us, "
              f"CPU {best['CPU'][name]:.2f} / {typical['CPU'][name]:.2f} us")
    print(f"python / jointctl: bus round trip {median['python'] / median['jointctl']:.3f}x")
    for kind, times in (("CPU", cpu), ("wall", wall)):
        # each round's ratio: the two loops of one round ran under the same load
        rounds_ratio = statistics.median(p / j for p, j in zip(times["python"], times["jointctl"]))
        print(f"python / jointctl, {kind} time per request: "
              f"{best[kind]['python'] / best[kind]['jointctl']:.3f}x (best), "
              f"{typical[kind]['python'] / typical[kind]['jointctl']:.3f}x (median), "
              f"{rounds_ratio:.3f}x (median of the rounds' ratios)")
    print(f"load average (1, 5, 15 min): before {', '.join(f'{x:.1f}' for x in load_before)}, "
          f"after {', '.join(f'{x:.1f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
