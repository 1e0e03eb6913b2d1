#!/usr/bin/env python3
"""Benchmark: `can_replay decode` against python-can's CanutilsLogReader and can-utils' log2asc.

Generates a candump -L log of N frames (default 1,000,000: grouped torque setpoints, fast and slow
telemetry, heartbeats for a few joints, every payload encoded by the protocol codec, via
`can_replay synth`), then times in the same run, as wall time of each whole process (best of
--repeat):
  - can_replay decode LOG -o /dev/null      (every frame decoded into signals, CSV long format)
  - can_replay decode LOG --threads 2 -o /dev/null   (the same, parse | format on two threads)
  - can_replay decode LOG -o LOG.csv        (the same, written to a file; the file of the
                                             previous run is removed first)
  - can_replay decode LOG --wide -o LOG.wide.csv   (one row per frame, a column per signal, to a
                                             fresh file)
  - can_replay decode LOG --message host_heartbeat -o /dev/null   (every line read and parsed,
                                             almost nothing decoded: the parser's share)
  - python-can: every message of CanutilsLogReader(LOG) iterated (no decoding at all)
  - log2asc -I LOG -O /dev/null can0        (can-utils' format conversion)
and prints the ratios of wall time and of CPU time (user + sys; steadier on a shared machine), and
the floor of decoding to the file: the parse plus the kernel's copy of the CSV into the file.
The tools' runs are interleaved round by round (python-can's spread over the rounds), so a burst
of load from another process on a shared machine falls on all of them alike.
Targets: decoding to the wide CSV file >= 20x python-can, faster than log2asc, in CPU time (wall
time on a shared machine measures the scheduler); the long CSV's ratios are printed beside.
Exit status 1 when a target is missed.

    python3 bench/can_log_bench.py --build build/host [--frames 1000000] [--joints 4] [--fd]
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time


def find_python_can():
    for exe in (sys.executable, "/usr/bin/python3"):
        if exe and subprocess.run([exe, "-c", "import can"], capture_output=True).returncode == 0:
            return exe
    return None


def run(cmd, remove_first=None):
    """Wall seconds, (user, sys) CPU seconds (all threads) and stderr of one run of cmd."""
    if remove_first and os.path.exists(remove_first):
        os.remove(remove_first)
    t = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    err = p.stderr.read()
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t
    code = os.waitstatus_to_exitcode(status)
    if code != 0:
        sys.exit(f"{' '.join(cmd)} failed ({code}): {err[-2000:]}")
    return wall, (ru.ru_utime, ru.ru_stime), err


def timed(cmds):
    """For each (cmd, repeat, file to remove before each run): the best wall and the best CPU
    seconds of its runs (with the user and sys seconds of that run), and its last stderr. The
    runs go round by round, a command with fewer repeats spread over the rounds."""
    rounds = max(repeat for _, repeat, _ in cmds)
    best = [[None, None, None, ""] for _ in cmds]
    for r in range(rounds):
        for (cmd, repeat, remove_first), b in zip(cmds, best):
            if (r * repeat) % rounds >= repeat:
                continue
            wall, user_sys, b[3] = run(cmd, remove_first)
            b[0] = wall if b[0] is None else min(b[0], wall)
            if b[1] is None or sum(user_sys) < b[1]:
                b[1], b[2] = sum(user_sys), user_sys
    return [((w, c, us), err) for w, c, us, err in best]


PYCAN_READ = """
import sys, can
n = 0
for msg in can.CanutilsLogReader(sys.argv[1]):
    n += 1
if n != int(sys.argv[2]):
    sys.exit(f"python-can read {n} messages, expected {sys.argv[2]}")
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build/host", help="CMake build directory with tools/can_replay")
    ap.add_argument("--frames", type=int, default=1_000_000)
    ap.add_argument("--joints", type=int, default=4)
    ap.add_argument("--fd", action="store_true", help="CAN FD layouts and the raw_tick stream")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each fast tool (best is kept)")
    ap.add_argument("--pycan-repeat", type=int, default=1, help="runs of python-can")
    ap.add_argument("--work", help="directory for the log (default: a temporary one)")
    args = ap.parse_args()

    can_replay = os.path.join(args.build, "tools", "can_replay", "can_replay")
    if not os.access(can_replay, os.X_OK):
        sys.exit(f"{can_replay} not found: cmake --build {args.build} --target can_replay")
    pycan = find_python_can()
    if pycan is None:
        sys.exit("python-can not found (apt-get install python3-can)")
    if shutil.which("log2asc") is None:
        sys.exit("log2asc not found (apt-get install can-utils)")

    work = args.work or tempfile.mkdtemp(prefix="can_log_bench_")
    os.makedirs(work, exist_ok=True)
    log = os.path.join(work, "bench.log")
    synth = [can_replay, "synth", "-o", log, "--frames", str(args.frames), "--joints", str(args.joints)]
    if args.fd:
        synth.append("--fd")
    subprocess.run(synth, check=True, stderr=subprocess.DEVNULL)
    size_mb = os.path.getsize(log) / 1e6
    print(f"log: {args.frames} frames, {args.joints} joints, {'FD' if args.fd else 'classic'}, "
          f"{size_mb:.1f} MB ({log})")

    csv_path = os.path.join(work, "bench.csv")
    wide_path = os.path.join(work, "bench.wide.csv")
    (ours, summary), (ours_2, _), (ours_csv, _), (ours_wide, wide_summary), (parse, _), (l2a, _), \
        (pyc, _) = timed([
            ([can_replay, "decode", log, "-o", "/dev/null"], args.repeat, None),
            ([can_replay, "decode", log, "--threads", "2", "-o", "/dev/null"], args.repeat, None),
            ([can_replay, "decode", log, "-o", csv_path], args.repeat, csv_path),
            ([can_replay, "decode", log, "--wide", "-o", wide_path], args.repeat, wide_path),
            # Every line read and parsed, almost none decoded: what the reader and parser cost.
            ([can_replay, "decode", log, "--message", "host_heartbeat", "-o", "/dev/null"],
             args.repeat, None),
            (["log2asc", "-I", log, "-O", "/dev/null", "can0"], args.repeat, None),
            ([pycan, "-c", PYCAN_READ, log, str(args.frames)], args.pycan_repeat, None),
        ])
    for s in (summary, wide_summary):
        if f"{args.frames} decoded" not in s:
            sys.exit(f"can_replay did not decode every frame:\n{s}")
    csv_mb = os.path.getsize(csv_path) / 1e6
    wide_mb = os.path.getsize(wide_path) / 1e6
    os.remove(csv_path)
    os.remove(wide_path)

    rows = [
        ("can_replay decode -o /dev/null", ours),
        ("can_replay decode --threads 2 -o /dev/null", ours_2),
        (f"can_replay decode -o bench.csv ({csv_mb:.0f} MB)", ours_csv),
        (f"can_replay decode --wide -o bench.wide.csv ({wide_mb:.0f} MB)", ours_wide),
        ("can_replay decode --message host_heartbeat", parse),
        ("log2asc -O /dev/null", l2a),
        ("python-can CanutilsLogReader (iterate)", pyc),
    ]
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    print(f"{'tool':46s} {'wall s':>8s} {'CPU s':>8s} {'user':>6s} {'sys':>6s} "
          f"{'frames/s (wall)':>16s}")
    for name, (wall, cpu, (user, sys_s)) in rows:
        print(f"{name:46s} {wall:8.3f} {cpu:8.3f} {user:6.3f} {sys_s:6.3f} "
              f"{args.frames / wall:16,.0f}")
    # What no decoder or formatter can save: reading and parsing the log, and the kernel's copy
    # of the CSV into the file (the CPU time to the file beyond that to /dev/null; the kernel
    # splits user from sys by sampling, so the totals are compared, not the sys times).
    floor = parse[1] + max(0.0, ours_csv[1] - ours[1])
    print(f"floor of the CSV file (parse + the file's extra CPU time): {floor:.3f} s CPU, "
          f"{pyc[1] / floor:.1f}x python-can at most")
    for label, i in (("wall", 0), ("CPU", 1)):
        print(f"{label:4s} ratio python-can / can_replay decode --wide to the CSV file: "
              f"{pyc[i] / ours_wide[i]:6.1f}x (target >= 20x); log2asc / the same: "
              f"{l2a[i] / ours_wide[i]:5.1f}x (target > 1x)")
    for label, i in (("wall", 0), ("CPU", 1)):
        print(f"{label:4s} ratio python-can / can_replay decode to the long CSV file: "
              f"{pyc[i] / ours_csv[i]:6.1f}x; log2asc / the same: "
              f"{l2a[i] / ours_csv[i]:5.1f}x; to /dev/null: {pyc[i] / ours[i]:.1f}x "
              f"and {l2a[i] / ours[i]:.1f}x; two threads to /dev/null: {pyc[i] / ours_2[i]:.1f}x")
    if not args.work:
        shutil.rmtree(work)
    ok = pyc[1] / ours_wide[1] >= 20 and l2a[1] / ours_wide[1] > 1
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
