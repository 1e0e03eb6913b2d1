#!/usr/bin/env python3
"""Instruction profile of one function's calls (e.g. Joint::tick_body) in a firmware image under QEMU.

Runs the image with one instruction per translation block and an execution trace limited to the
function, everything it can call and its callers (-dfilter), counts each executed instruction
from the function's entry to its return (or the first instruction outside what it can reach: an
interrupt, a tail call), and maps the
addresses to source lines (addr2line, innermost inlined frame) and functions. Stops after --calls
calls. Prints instructions per call: total, by source line, by function.

    python3 tests/qemu/profile_tick.py --machine netduinoplus2 \
        --elf build/stm32f405/firmware/targets/stm32f405/tjc_joint_stm32f405_qemu.elf \
        --function 'tick_body' --calls 200 --serial \
        --load build/stm32f405/firmware/targets/stm32f405/tjc_bootloader_stm32f405.bin@0x08000000 \
        --load build/qemu-images/confirmed.img@0x08004000

--load runs raw files (here the bootloader and the self-test image's update image, confirmed:
`tests/qemu/update_images.py variants --img ..._qemu.img --out-dir build/qemu-images`) instead of
-kernel ELF; --elf is still where the symbols
come from. An image linked at the start of flash (the target-SIL) needs only --elf.

The count is the trace's, not TIM2's: the same instructions the `tick_instructions` counter sees
minus the few outside the function (the counter reads, the call); use it to find where a tick's
instructions go, the qemu tests for the number itself.
"""
import argparse
import bisect
import collections
import os
import re
import subprocess
import sys
import tempfile


def tool(prefix, name):
    return f"{prefix}{name}"


def functions(elf, prefix):
    """(start, end, demangled name) of every function symbol, sorted by start."""
    out = subprocess.run([tool(prefix, "nm"), "-C", "-S", "--defined-only", elf],
                         check=True, capture_output=True, text=True).stdout
    funcs = []
    for line in out.splitlines():
        m = re.match(r"^([0-9a-f]+) ([0-9a-f]+) [TtWw] (.*)$", line)
        if m:
            start = int(m.group(1), 16) & ~1
            funcs.append((start, start + int(m.group(2), 16), m.group(3)))
    funcs.sort()
    return funcs


def call_graph(elf, prefix, funcs):
    """Function start -> set of function starts it branches to (bl, blx, b.w to another function),
    function start -> addresses of its return instructions, and the functions that call through
    a register (their targets are not in the graph)."""
    dis = subprocess.run([tool(prefix, "objdump"), "-d", "--no-show-raw-insn", elf],
                         check=True, capture_output=True, text=True).stdout
    starts = {f[0] for f in funcs}
    owner = None
    graph = collections.defaultdict(set)
    returns = collections.defaultdict(set)
    indirect = set()
    through_register = re.compile(r"^\s*[0-9a-f]+:\s+(blx|bx)\s+(r\d+|ip|fp|sl)\b")
    ret = re.compile(r"^\s*([0-9a-f]+):\s+(pop(\.w)?\s+\{.*pc\}|bx\s+lr|ldmia(\.w)?\s+sp!, \{.*pc\}"
                     r"|ldr(\.w)?\s+pc, \[sp\], #4)")
    for line in dis.splitlines():
        m = re.match(r"^([0-9a-f]+) <.*>:$", line)
        if m:
            owner = int(m.group(1), 16)
            continue
        r = ret.match(line)
        if r and owner is not None:
            returns[owner].add(int(r.group(1), 16))
        if owner is not None and through_register.match(line):
            indirect.add(owner)
        m = re.match(r"^\s*[0-9a-f]+:\s+(bl|blx|b\.w|b)\s+([0-9a-f]+) <", line)
        if m and owner is not None:
            target = int(m.group(2), 16)
            if target in starts and target != owner:
                graph[owner].add(target)
    return graph, returns, indirect


def reachable(graph, root):
    seen, todo = {root}, [root]
    while todo:
        for callee in graph.get(todo.pop(), ()):
            if callee not in seen:
                seen.add(callee)
                todo.append(callee)
    return seen


def source_frames(elf, prefix, pcs):
    """{pc: [(function, file:line), ...]}, innermost inlined frame first (addr2line -i)."""
    a2l = subprocess.run([tool(prefix, "addr2line"), "-e", elf, "-f", "-C", "-i", "-a"]
                         + [f"0x{pc:x}" for pc in pcs], check=True, capture_output=True,
                         text=True).stdout.splitlines()
    # addr2line -a -i: the address line, then (function, file:line) pairs, innermost first.
    where = {}
    i = 0
    while i < len(a2l):
        pc = int(a2l[i], 16)
        i += 1
        frames = []
        while i + 1 < len(a2l) and not re.match(r"^0x[0-9a-f]+$", a2l[i]):
            frames.append((a2l[i], a2l[i + 1]))
            i += 2
        where[pc] = frames
    return where


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--elf", required=True)
    ap.add_argument("--load", action="append", default=[], metavar="FILE@ADDR",
                    help="run these raw files (-device loader) instead of -kernel ELF")
    ap.add_argument("--machine", required=True)
    ap.add_argument("--function", required=True, help="substring of the demangled name (unique)")
    ap.add_argument("--calls", type=int, default=100, help="profile this many calls, then stop")
    ap.add_argument("--skip", type=int, default=1, help="calls to leave out first (start-up)")
    ap.add_argument("--serial", action="store_true")
    ap.add_argument("--semihosting", action="store_true")
    ap.add_argument("--qemu", default="qemu-system-arm")
    ap.add_argument("--prefix", default="arm-none-eabi-")
    ap.add_argument("--top", type=int, default=40)
    ap.add_argument("--group", action="append", default=[],
                    help="also by the source lines of this (inlined) function: the stage costs")
    ap.add_argument("--listing", help="write the executed instructions, with counts per call and "
                                      "the innermost source line, in address order to this file")
    ap.add_argument("--include", action="append", default=[],
                    help="also trace the functions whose demangled name contains this, and their "
                         "callees: calls through a pointer (the DOB's step) are not in the static "
                         "call graph, and what it leaves out is silently not counted")
    ap.add_argument("--per-call", help="write each profiled call's instruction count, one per line "
                                       "(call number, count), to this file")
    ap.add_argument("--timeout", type=float, default=300)
    return ap.parse_args()


def main():
    a = parse_args()

    funcs = functions(a.elf, a.prefix)
    matches = [f for f in funcs if a.function in f[2]]
    if len(matches) != 1:
        sys.exit(f"profile_tick: --function {a.function!r} matches {len(matches)} functions: "
                 + "; ".join(f[2][:100] for f in matches[:5]))
    root = matches[0]
    graph, returns, indirect = call_graph(a.elf, a.prefix, funcs)
    root_returns = returns[root[0]]
    inside = reachable(graph, root[0])
    for pattern in a.include:
        extra = [f for f in funcs if pattern in f[2]]
        if not extra:
            sys.exit(f"profile_tick: --include {pattern!r} matches no function")
        for f in extra:
            inside |= reachable(graph, f[0])
    by_start0 = {f[0]: f for f in funcs}
    for f in sorted(inside & indirect) if not a.include else []:
        print(f"profile_tick: warning: {by_start0[f][2][:100]} calls through a register; its "
              f"targets are counted only if --include names them", file=sys.stderr)
    callers = {f for f, callees in graph.items() if root[0] in callees}
    by_start = {f[0]: f for f in funcs}
    ranges = [by_start[s] for s in sorted(inside | callers)]
    inside_starts = sorted(inside)
    inside_ends = [by_start[s][1] for s in inside_starts]

    def is_inside(pc):
        i = bisect.bisect_right(inside_starts, pc) - 1
        return i >= 0 and pc < inside_ends[i]

    dfilter = ",".join(f"0x{lo:x}..0x{hi - 1:x}" for lo, hi, _ in ranges)
    fifo_dir = tempfile.mkdtemp(prefix="tjc_profile_")
    fifo = os.path.join(fifo_dir, "trace")
    os.mkfifo(fifo)
    image = ["-kernel", a.elf]
    if a.load:
        image = []
        for item in a.load:
            path, _, addr = item.rpartition("@")
            image += ["-device", f"loader,file={path},addr={addr}"]
    cmd = [a.qemu, "-M", a.machine, "-nographic", "-monitor", "none", "-icount",
           "shift=0,sleep=off", *image, "-serial", "stdio" if a.serial else "none",
           "-singlestep", "-d", "exec,nochain", "-dfilter", dfilter, "-D", fifo]
    if a.semihosting:
        cmd += ["-semihosting-config", "enable=on,target=native"]
    print(f"profile_tick: {root[2][:120]}: {len(inside)} functions reachable, "
          f"{len(callers)} callers", file=sys.stderr)
    qemu = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            stdin=subprocess.DEVNULL)
    counts = collections.Counter()
    per_call = []  # instructions of each profiled call: the exact worst case
    calls = 0
    in_call = False
    last_pc = None
    try:
        with open(fifo) as trace:
            for line in trace:
                if not line.startswith("Trace"):
                    continue  # e.g. "cpu_io_recompile: rewound execution of TB to ..."
                pc = int(line.split("/", 2)[1], 16)
                if pc == last_pc:
                    continue  # an I/O instruction rewound and re-executed (cpu_io_recompile)
                last_pc = pc
                if pc == root[0] and not in_call:
                    in_call = True
                    calls += 1
                    if calls > a.skip + a.calls:
                        break
                    if calls > a.skip:
                        per_call.append(0)
                elif in_call and not is_inside(pc):
                    in_call = False  # back in a caller (a tail call or an interrupt also ends it)
                if in_call and calls > a.skip:
                    counts[pc] += 1
                    per_call[-1] += 1
                if in_call and pc in root_returns:
                    in_call = False
    finally:
        qemu.kill()
        qemu.wait()
        os.unlink(fifo)
        os.rmdir(fifo_dir)
    profiled = min(calls - a.skip, a.calls)
    if profiled <= 0:
        sys.exit(f"profile_tick: the function was called {calls} times")

    pcs = sorted(counts)
    where = source_frames(a.elf, a.prefix, pcs)
    root_dir = os.path.commonpath([os.path.abspath(a.elf), os.getcwd()])
    by_line = collections.Counter()
    by_func = collections.Counter()
    by_group = {g: collections.Counter() for g in a.group}

    def short(loc):
        return re.sub(r" \(discriminator \d+\)", "", loc).replace(root_dir + "/", "")

    for pc, n in counts.items():
        frames = where.get(pc) or [("?", "?")]
        func, loc = frames[0]
        by_line[f"{short(loc)}  {func[:70]}"] += n
        by_func[func[:110]] += n
        for g in a.group:
            # addr2line gives each frame's function with the line inside it that is executing
            # (the innermost) or that calls the next inner frame.
            hit = next((fl for fl in frames if g in fl[0]), None)
            by_group[g][short(hit[1]) if hit else "(outside)"] += n
    if a.listing:
        dis = subprocess.run([tool(a.prefix, "objdump"), "-d", "--no-show-raw-insn", a.elf],
                             check=True, capture_output=True, text=True).stdout
        text = {}
        for line in dis.splitlines():
            m = re.match(r"^\s*([0-9a-f]+):\s+(.*)$", line)
            if m:
                text[int(m.group(1), 16)] = m.group(2)
        with open(a.listing, "w") as out:
            for pc in pcs:
                frames = where.get(pc) or [("?", "?")]
                out.write(f"{counts[pc] / profiled:6.2f}  {pc:08x}  {text.get(pc, '?'):<44} "
                          f"{short(frames[0][1])}\n")
    if a.per_call:
        with open(a.per_call, "w") as out:
            for i, n in enumerate(per_call):
                out.write(f"{a.skip + i + 1} {n}\n")
    total = sum(counts.values())
    worst = max(range(len(per_call)), key=per_call.__getitem__)
    print(f"{root[2][:120]}\n{total / profiled:.1f} instructions per call over {profiled} calls"
          f" (min {min(per_call)}, max {per_call[worst]} at call {a.skip + worst + 1})\n")
    print("by source line (innermost inlined frame):")
    for k, n in by_line.most_common(a.top):
        print(f"  {n / profiled:7.1f}  {k}")
    print("\nby function (innermost inlined frame):")
    for k, n in by_func.most_common(a.top):
        print(f"  {n / profiled:7.1f}  {k}")
    for g, counter in by_group.items():
        print(f"\nby source line of {g}, in line order:")
        for k, n in sorted(counter.items(), key=lambda kv: (kv[0].rsplit(":", 1)[0],
                                                            int(kv[0].rsplit(":", 1)[-1])
                                                            if kv[0][-1].isdigit() else 0)):
            print(f"  {n / profiled:7.1f}  {k}")


if __name__ == "__main__":
    main()
