#!/usr/bin/env python3
"""Runs a firmware image in QEMU for a ctest: a hard timeout, the console echoed, the run stopped
at a done marker (images without semihosting cannot exit QEMU themselves), required lines
checked, and the numbers the image prints compared with their budgets.

  run_qemu.py --machine netduinoplus2 (--elf X.elf | --load FILE@ADDR ...) [--semihosting] [--serial]
              --done 'TJC_DONE' --expect REGEX ... [--max tick_instructions=500 ...]
              [--timeout 60] [--out log.txt]
Exit 0 only if the done marker came, every --expect matched, no --reject matched, every --max held and (with
--semihosting) QEMU's exit status was 0. --load puts raw files into memory (flash) at their
addresses instead of an ELF (-device loader): the bootloader and an update image, for one."""
import argparse
import os
import re
import subprocess
import sys
import threading
import time


def loader_args(ap, loads):
    """-device loader arguments for FILE@ADDR items (each file must exist, ADDR a number)."""
    out = []
    for item in loads:
        path, sep, addr = item.rpartition("@")
        try:
            value = int(addr, 0) if sep else -1
        except ValueError:
            value = -1
        if not path or not 0 <= value <= 0xFFFFFFFF:
            ap.error(f"--load {item}: expected FILE@ADDR")
        if not os.path.isfile(path):
            ap.error(f"--load {item}: no such file")
        out += ["-device", f"loader,file={path},addr=0x{value:08x}"]
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--qemu", default="qemu-system-arm")
    ap.add_argument("--machine", required=True)
    ap.add_argument("--elf", help="an image that starts at the reset vector (-kernel)")
    ap.add_argument("--load", action="append", default=[], metavar="FILE@ADDR",
                    help="a raw file at an address (-device loader), e.g. boot.bin@0x08000000")
    ap.add_argument("--semihosting", action="store_true")
    ap.add_argument("--serial", action="store_true", help="console on the first UART")
    ap.add_argument("--done", default="TJC_DONE")
    ap.add_argument("--expect", action="append", default=[])
    ap.add_argument("--reject", action="append", default=[],
                    help="a line matching this fails the run (e.g. a refused image that started)")
    ap.add_argument("--max", action="append", default=[], help="name=limit for 'name: N' lines")
    ap.add_argument("--timeout", type=float, default=60)
    ap.add_argument("--out")
    ap.add_argument("--icount-shift", type=int, default=0,
                    help="2^N ns of virtual time per instruction (mps2: 6 makes the 25 MHz "
                         "timer count 1.6 per instruction, an exact instruction counter)")
    a = ap.parse_args()
    if (a.elf is None) == (not a.load):
        ap.error("give --elf or --load")

    cmd = [a.qemu, "-M", a.machine, "-nographic", "-monitor", "none",
           "-icount", f"shift={a.icount_shift},sleep=off"]
    cmd += ["-kernel", a.elf] if a.elf else []
    cmd += loader_args(ap, a.load)
    cmd += ["-serial", "stdio" if a.serial else "none"]
    if a.semihosting:
        cmd += ["-semihosting-config", "enable=on,target=native"]
    print("+ " + " ".join(cmd), flush=True)
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    lines = []
    done = threading.Event()

    def reader():
        buf = b""
        while True:
            chunk = p.stdout.read1(4096) if hasattr(p.stdout, "read1") else p.stdout.read(1)
            if not chunk:
                break
            buf += chunk
            while b"\n" in buf:
                raw, buf = buf.split(b"\n", 1)
                line = raw.decode(errors="replace").rstrip("\r")
                lines.append(line)
                print(line, flush=True)
                if a.done in line:
                    done.set()
        if buf:
            lines.append(buf.decode(errors="replace"))
        done.set()

    t = threading.Thread(target=reader, daemon=True)
    t.start()
    start = time.monotonic()
    finished = done.wait(a.timeout)
    if a.semihosting and finished:
        try:
            p.wait(timeout=max(1.0, a.timeout - (time.monotonic() - start)))
        except subprocess.TimeoutExpired:
            pass
    if p.poll() is None:  # the image does not exit QEMU itself (serial images), or it hangs
        p.kill()
        p.wait()
    t.join(timeout=2)
    elapsed = time.monotonic() - start
    problems = []
    if not any(a.done in l for l in lines):
        problems.append(f"no '{a.done}' within {a.timeout:.0f} s (hung or crashed image)")
    for rx in a.expect:
        if not any(re.search(rx, l) for l in lines):
            problems.append(f"missing a line matching {rx!r}")
    for rx in a.reject:
        hits = [l for l in lines if re.search(rx, l)]
        if hits:
            problems.append(f"a line matching {rx!r}: {hits[0]!r}")
    for m in a.max:
        name, limit = m.split("=")
        vals = [int(x.group(1)) for l in lines for x in [re.search(rf"^{re.escape(name)}: (\d+)", l)] if x]
        if not vals:
            problems.append(f"no '{name}: N' line")
        elif max(vals) > int(limit):
            problems.append(f"{name} {max(vals)} over its budget of {limit}")
    if a.semihosting and p.returncode not in (0, None):
        problems.append(f"qemu exit status {p.returncode} (the image's exit code)")
    if a.out:
        with open(a.out, "w") as f:
            f.write("\n".join(lines) + "\n")
    for pr in problems:
        print("FAIL: " + pr, flush=True)
    print(f"qemu run: {elapsed:.1f} s, {'ok' if not problems else 'FAILED'}", flush=True)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
