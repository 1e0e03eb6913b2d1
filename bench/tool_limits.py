#!/usr/bin/env python3
"""Memory and interrupt latency of the host tools (issue 19; numbers in docs/PERFORMANCE.md).

1. `joint_sil --quiet --duration 1000000`: max RSS (getrusage of the child) and VmRSS sampled
   through the run; it must stay <= 100 MB however long the run (the samples are streamed).
   --max-seconds bounds the wall time (SIGTERM then): the max RSS is then the one up to there.
2. `can_replay play --dry-run` on a log with a 1000 s gap: SIGINT after 0.3 s, time until it has
   exited (must be <= 100 ms), and that no frame after the gap went out; --sigint-runs times.

  bench/tool_limits.py --build build/host [--max-seconds S] [--duration S] [--sigint-runs N]
"""
import argparse
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time


def rss_mb(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


def joint_sil_memory(exe, duration, max_seconds):
    cmd = [exe, "--quiet", "--duration", f"{duration:g}"]
    print(f"$ {' '.join(cmd)}", flush=True)
    start = time.monotonic()
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    samples = []
    bounded = False
    # wait4 with WNOHANG (not Popen.poll, which would reap the child and lose its rusage).
    while True:
        pid, status, usage = os.wait4(p.pid, os.WNOHANG)
        if pid != 0:
            break
        time.sleep(1.0)
        r = rss_mb(p.pid)
        if r is not None:
            samples.append((time.monotonic() - start, r))
            if len(samples) % 60 == 1:
                print(f"  {samples[-1][0]:5.0f} s: VmRSS {r:.1f} MB", flush=True)
        if max_seconds and time.monotonic() - start > max_seconds and not bounded:
            p.send_signal(signal.SIGTERM)
            bounded = True
    p.returncode = os.waitstatus_to_exitcode(status)
    wall = time.monotonic() - start
    max_rss = usage.ru_maxrss / 1024.0  # KiB on Linux
    if bounded:
        print(f"  stopped by SIGTERM after {wall:.0f} s of wall time (--max-seconds)")
    else:
        print(f"  exit {p.returncode} after {wall:.0f} s of wall time")
    if samples:
        first, last = samples[0], samples[-1]
        print(f"  VmRSS at {first[0]:.0f} s: {first[1]:.1f} MB; at {last[0]:.0f} s: {last[1]:.1f} MB"
              f" ({len(samples)} samples, max {max(s[1] for s in samples):.1f} MB)")
    print(f"  max RSS (getrusage): {max_rss:.1f} MB (limit 100 MB)")
    return max_rss <= 100.0 and (bounded or p.returncode == 0)


def play_sigint(exe, runs):
    work = tempfile.mkdtemp(prefix="tjc-play-sigint-")
    log = os.path.join(work, "gap.log")
    with open(log, "w") as f:
        f.write("(1000.000000) can0 181#0102 R\n(2000.000000) can0 182#0304 R\n")
    latencies = []
    ok = True
    for _ in range(runs):
        p = subprocess.Popen([exe, "play", log, "--dry-run"], stdout=subprocess.PIPE,
                             stderr=subprocess.DEVNULL)
        time.sleep(0.3)
        t0 = time.monotonic()
        p.send_signal(signal.SIGINT)
        try:
            out, _ = p.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.communicate()
            print("  play did not stop within 10 s of SIGINT")
            return False
        latencies.append((time.monotonic() - t0) * 1000.0)
        frames = [l for l in out.decode().splitlines() if l.startswith("(")]
        ok = ok and len(frames) == 1
    latencies.sort()
    print(f"$ can_replay play gap.log --dry-run (a 1000 s gap), SIGINT after 0.3 s, {runs} runs")
    print(f"  SIGINT to exit: median {latencies[len(latencies) // 2]:.1f} ms, "
          f"max {latencies[-1]:.1f} ms (limit 100 ms); frames after the signal: "
          f"{'none' if ok else 'SOME'}", flush=True)
    return ok and latencies[-1] <= 100.0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build/host")
    ap.add_argument("--duration", type=float, default=1e6)
    ap.add_argument("--max-seconds", type=float, default=0, help="bound on joint_sil's wall time")
    ap.add_argument("--sigint-runs", type=int, default=20)
    a = ap.parse_args()
    sil = os.path.join(a.build, "tools/joint_sil/joint_sil")
    replay = os.path.join(a.build, "tools/can_replay/can_replay")
    print(f"load average: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores", flush=True)
    ok_play = play_sigint(replay, a.sigint_runs)
    ok_mem = joint_sil_memory(sil, a.duration, a.max_seconds)
    return 0 if ok_play and ok_mem else 1


if __name__ == "__main__":
    sys.exit(main())
