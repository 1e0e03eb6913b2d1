#!/usr/bin/env python3
"""Benchmark: `jointctl dashboard` with 4 simulated joints at 1 kHz streamed to one page.

Runs `jointctl --sil 4 --fd dashboard` for --duration seconds (default 60) with one headless
Chromium page open and the dashboard recording every frame to a candump log, and reports:
  - the server's CPU (user + sys of the jointctl process, % of one core), which includes
    simulating the four joints;
  - the page's drawn frames per second (the page's own count, dash.frames), its main-thread
    time spent drawing, and the CPU of all the browser's processes per frame drawn (on a shared
    machine the frame rate measures the scheduler; CPU per frame says what a free core draws),
    split by thread: the page's main thread, its compositor, its raster and GC workers, the
    display compositor (software: headless Chromium has no GPU here), the rest;
  - the browser's CPU with the page paused (the event stream and the status only), and from it
    what a frame costs over that and how many frames one free core would draw;
  - the page's time handling the event stream (JSON parsing), and the CPU of the renderer's
    main thread per frame when drawing every joint's four plots back to back (CPU time: what
    one frame costs, which a loaded machine does not inflate);
  - telemetry samples that reached the page against those in the recording;
  - gaps in the recording: per joint, telemetry_fast frames more than 1.5 ms apart (on the
    simulated clock) or a break in the 4-bit tick counter.
Targets: >= 30 frames/s drawn, no telemetry gap in the recording. Exit status 1 when missed.
Progress every 10 s. Numbers: docs/PERFORMANCE.md.

    /usr/bin/python3 bench/dashboard_bench.py --jointctl build/host/tools/jointctl/jointctl
"""
import argparse
import os
import sys
import tempfile
import time
import urllib.parse
import urllib.request

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests",
                                "dashboard"))
import dashboard_harness as h  # noqa: E402

TELEMETRY_FAST = 6  # function code (firmware/protocol/spec/joint_protocol.toml)


def cpu_seconds(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def tree_cpu_seconds(root):
    """CPU seconds of every process under `root` (the browser's processes under chromedriver)."""
    children = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as f:
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
        except OSError:
            continue
        children.setdefault(ppid, []).append(int(d))
    total, todo = 0.0, list(children.get(root, []))
    while todo:
        pid = todo.pop()
        try:
            total += cpu_seconds(pid)
        except OSError:
            continue
        todo.extend(children.get(pid, []))
    return total


def process_type(pid):
    """Chromium's --type= of a process ("browser" for the browser process itself); Chromium
    rewrites its command line with spaces between the arguments."""
    with open(f"/proc/{pid}/cmdline") as f:
        cmd = f.read().replace("\0", " ")
    for arg in cmd.split():
        if arg.startswith("--type="):
            return arg[len("--type="):]
    return "browser"


def renderer_main_threads(root):
    """pids of the renderer processes under `root` (their main thread has the process's id)."""
    out = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            if process_type(int(d)) == "renderer":
                out.append(int(d))
        except OSError:
            continue
    return [pid for pid in out if is_under(pid, root)]


def is_under(pid, root):
    while pid > 1:
        try:
            with open(f"/proc/{pid}/stat") as f:
                pid = int(f.read().rsplit(")", 1)[1].split()[1])
        except OSError:
            return False
        if pid == root:
            return True
    return False


def thread_cpu_seconds(pid, tid=None):
    with open(f"/proc/{pid}/task/{tid or pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


# The browser's threads by what they do (thread names as Chromium sets them).
THREAD_GROUPS = (
    ("renderer", "chromium", "page main thread (script, canvas drawing, layout)"),
    ("renderer", "Compositor", "page compositor"),
    ("renderer", "ThreadPoolForeg", "page raster and GC workers"),
    ("gpu-process", "VizCompositorTh", "display compositor (software)"),
)


def browser_threads(root):
    """{(process type, thread name): CPU s} of every thread of the processes under `root`."""
    out = {}
    for d in os.listdir("/proc"):
        if not d.isdigit() or not is_under(int(d), root):
            continue
        try:
            kind = process_type(int(d))
            for tid in os.listdir(f"/proc/{d}/task"):
                with open(f"/proc/{d}/task/{tid}/comm") as f:
                    name = f.read().strip()
                key = (kind, name)
                out[key] = out.get(key, 0.0) + thread_cpu_seconds(int(d), int(tid))
        except OSError:
            continue
    return out


def thread_report(before, after, frames):
    """Lines: CPU ms per frame drawn of each group of THREAD_GROUPS and of the rest."""
    used = {k: after[k] - before.get(k, 0.0) for k in after}
    lines, rest = [], sum(used.values())
    for kind, name, what in THREAD_GROUPS:
        ms = 1000 * used.get((kind, name), 0.0) / max(frames, 1)
        rest -= used.get((kind, name), 0.0)
        lines.append(f"  {what}: {ms:.1f} ms")
    lines.append(f"  the other threads: {1000 * rest / max(frames, 1):.1f} ms")
    return lines


# Draws `n` frames of every plot back to back (the window moved 33 ms each, the canvases
# flushed), the page's own drawing paused meanwhile.
FORCED_FRAMES = """
paused = true;
for (const j of Object.values(joints)) j.frozen = j.fast.last('t') - 10;
const canvases = [...document.querySelectorAll('.plots canvas')];
for (let i = 0; i < arguments[0]; ++i) {
  for (const j of Object.values(joints)) j.frozen += 0.033;
  dirty = true;
  drawFrame(performance.now());
  for (const c of canvases) c.getContext('2d').getImageData(0, 0, 1, 1);
}
paused = false;
return canvases.length;
"""


def idle_cpu_ms_per_s(driver, browser_pid, seconds=5.0):
    """CPU ms per s of the browser's processes with the page paused: the cost of the event
    stream, the status and the display's frames, drawing nothing."""
    driver.execute_script("document.getElementById('pause').click()")
    time.sleep(0.5)
    before, t0 = tree_cpu_seconds(browser_pid), time.monotonic()
    time.sleep(seconds)
    used = tree_cpu_seconds(browser_pid) - before
    elapsed = time.monotonic() - t0
    driver.execute_script("document.getElementById('pause').click()")
    return 1000 * used / elapsed


def forced_frame_cpu_ms(driver, browser_pid, n=200):
    """CPU ms of the renderer's main thread per frame drawn back to back: the cost of a frame in
    CPU time, which a loaded machine does not inflate the way it does wall time."""
    pids = renderer_main_threads(browser_pid)
    before = {pid: thread_cpu_seconds(pid) for pid in pids}
    plots = driver.execute_script(FORCED_FRAMES, n)
    used = max(thread_cpu_seconds(pid) - before[pid] for pid in pids)
    return 1000 * used / n, plots


def post(url, **args):
    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
    body = urllib.parse.urlencode(args).encode()
    with opener.open(url, data=body, timeout=10) as r:
        return r.read().decode()


def recording_gaps(path):
    """{node: (frames, gaps)} of telemetry_fast in a candump -L log."""
    last = {}
    out = {}
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) < 3:
                continue
            t = float(parts[0].strip("()"))
            ident, _, data = parts[2].partition("#")
            can_id = int(ident, 16)
            if can_id >> 6 != TELEMETRY_FAST:
                continue
            node = can_id & 0x3F
            payload = bytes.fromhex(data[2:] if data.startswith("#") else data)
            seq = payload[6] >> 4  # signal seq: bits 52..55
            frames, gaps = out.get(node, (0, 0))
            if node in last:
                t0, s0 = last[node]
                if t - t0 > 0.0015 or seq != (s0 + 1) % 16:
                    gaps += 1
            last[node] = (t, seq)
            out[node] = (frames + 1, gaps)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jointctl", required=True)
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--joints", type=int, default=4)
    a = ap.parse_args()
    if not (1 <= a.joints <= 8) or not (5 <= a.duration <= 3600):
        sys.exit("dashboard_bench: --joints 1..8, --duration 5..3600 s")
    h.need_browser()
    work = tempfile.mkdtemp(prefix="dashboard_bench.")
    server = h.Server(os.path.abspath(a.jointctl), joints=a.joints, cwd=work)
    driver = h.browser(1400, 300 + 440 * a.joints)
    try:
        driver.get(server.url)
        h.wait("the page is live", lambda: h.text(driver, "conn") == "live", timeout=60)
        h.wait("telemetry on the page", lambda: h.js(driver, "dash.samples[1]"), timeout=30)
        answer = post(server.url + "api/record", op="start", path="bench.log")
        if '"ok":true' not in answer:
            h.fail("cannot start recording: " + answer)
        start = time.monotonic()
        cpu0 = cpu_seconds(server.proc.pid)
        browser_pid = driver.service.process.pid
        browser0 = tree_cpu_seconds(browser_pid)
        threads0 = browser_threads(browser_pid)
        page0 = h.js(driver, "[dash.frames, dash.drawMs, Object.values(dash.samples), "
                     "dash.eventMs]")
        load0 = os.getloadavg()[0]
        next_report = start + 10
        while time.monotonic() - start < a.duration:
            time.sleep(0.5)
            if time.monotonic() >= next_report:
                next_report += 10
                print(f"{time.monotonic() - start:5.0f} s  {h.js(driver, 'dash.fps'):.1f} frames/s",
                      flush=True)
        elapsed = time.monotonic() - start
        cpu = cpu_seconds(server.proc.pid) - cpu0
        browser_cpu = tree_cpu_seconds(browser_pid) - browser0
        threads1 = browser_threads(browser_pid)
        page1 = h.js(driver, "[dash.frames, dash.drawMs, Object.values(dash.samples), "
                     "dash.eventMs]")
        answer = post(server.url + "api/record", op="stop")
        if '"ok":true' not in answer:
            h.fail("cannot stop recording: " + answer)
        load1 = os.getloadavg()[0]
        idle_ms = idle_cpu_ms_per_s(driver, browser_pid)
        forced_ms, plots = forced_frame_cpu_ms(driver, browser_pid)
    finally:
        driver.quit()
        server.stop()
    frames = page1[0] - page0[0]
    draw_ms = page1[1] - page0[1]
    event_ms = page1[3] - page0[3]
    samples = sum(page1[2]) - sum(page0[2])
    fps = frames / elapsed
    gaps = recording_gaps(os.path.join(work, "bench.log"))
    recorded = sum(f for f, _ in gaps.values())
    total_gaps = sum(g for _, g in gaps.values())
    print(f"{a.joints} joints, {elapsed:.1f} s, load average {load0:.1f} -> {load1:.1f}")
    print(f"server CPU: {100 * cpu / elapsed:.1f} % of one core (simulation included)")
    # What a frame costs beyond the page's upkeep (the event stream, the status, idle display
    # frames), and so what one free core's worth of CPU would draw.
    per_frame = (1000 * browser_cpu - idle_ms * elapsed) / max(frames, 1)
    print(f"page: {fps:.1f} frames/s drawn, {draw_ms / max(frames, 1):.1f} ms (wall) per frame "
          f"drawing; the browser's processes: {100 * browser_cpu / elapsed:.0f} % of one core, "
          f"{1000 * browser_cpu / max(frames, 1):.1f} ms CPU per frame drawn, of it by thread:")
    for line in thread_report(threads0, threads1, frames):
        print(line)
    print(f"page paused (events and status only): the browser's processes {idle_ms:.0f} ms CPU "
          f"per s; so a frame costs {per_frame:.1f} ms CPU over that, and one free core draws "
          f"{(1000 - idle_ms) / max(per_frame, 0.1):.0f} frames/s (the page's cap: 40)")
    print(f"page: the event stream (JSON parsing into the sample buffers) {event_ms / elapsed:.0f} "
          f"ms per s; {plots} plots drawn back to back: {forced_ms:.1f} ms CPU per frame on the "
          f"renderer's main thread")
    print(f"telemetry: {samples} samples reached the page, {recorded} recorded "
          f"({recorded / elapsed / a.joints:.0f} per joint per s), gaps in the recording: "
          f"{total_gaps} " + " ".join(f"node {n}: {g}" for n, (_, g) in sorted(gaps.items())))
    print("recording:", os.path.join(work, "bench.log"))
    ok = fps >= 30 and total_gaps == 0 and len(gaps) == a.joints
    print("targets (>= 30 frames/s, no gap):", "met" if ok else "NOT met")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
