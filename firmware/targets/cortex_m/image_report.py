#!/usr/bin/env python3
"""Post-link check and size report of a firmware image.

Fails (exit 1) when the image links anything it must not (heap, exceptions, RTTI; semihosting
in a real image) or exceeds its flash/RAM budget, and writes a report with the sizes and the
largest static stack frames from -fstack-usage (.su files)."""
import argparse
import pathlib
import re
import subprocess
import sys

HEAP = ["malloc", "_malloc_r", "free", "_free_r", "calloc", "_calloc_r", "realloc", "_realloc_r",
        "_sbrk", "_sbrk_r", "operator new", "_Znwj", "_Znaj"]
EXCEPTIONS = ["__cxa_throw", "__cxa_allocate_exception", "__cxa_begin_catch", "_Unwind_Resume",
              "__gxx_personality_v0"]
FLASH_SECTIONS = [".isr_vector", ".text", ".ARM.exidx", ".preinit_array", ".init_array", ".data"]
RAM_SECTIONS = [".data", ".bss", ".noinit"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--elf", required=True)
    ap.add_argument("--nm", required=True)
    ap.add_argument("--size", required=True)
    ap.add_argument("--flash-limit", type=int, default=0)
    ap.add_argument("--ram-limit", type=int, default=0, help="static RAM incl. the stack")
    ap.add_argument("--real", action="store_true", help="a real image: no semihosting")
    ap.add_argument("--heap-trap-ok", action="store_true",
                    help="test image: malloc/free may be the trapping stubs of heap_trap.cpp")
    ap.add_argument("--su-dir", action="append", default=[])
    ap.add_argument("--out", required=True)
    a = ap.parse_args()

    syms = subprocess.run([a.nm, "-C", a.elf], check=True, capture_output=True, text=True).stdout
    names = set()
    for line in syms.splitlines():
        parts = line.split(maxsplit=2)
        if len(parts) == 3:
            names.add(parts[2])
        elif len(parts) == 2:
            names.add(parts[1])
    raw = subprocess.run([a.nm, a.elf], check=True, capture_output=True, text=True).stdout
    raw_names = {l.split()[-1] for l in raw.splitlines() if l.split()}
    problems = []
    trapped = a.heap_trap_ok and "tjc_heap_trap" in raw_names
    for s in HEAP:
        if trapped and s in ("malloc", "free", "calloc", "realloc"):
            continue
        if s in raw_names or any(n.startswith(s + "(") for n in names):
            problems.append(f"heap: {s} is linked")
    for s in EXCEPTIONS:
        if s in raw_names:
            problems.append(f"exceptions: {s} is linked")
    rtti = sorted(n for n in raw_names if n.startswith("_ZTI"))
    if rtti:
        problems.append(f"RTTI: {len(rtti)} typeinfo objects, e.g. {rtti[0]}")
    if a.real and "tjc_semihosting_call" in raw_names:
        problems.append("semihosting in a real image (a BKPT 0xAB locks a board without debugger)")

    out = subprocess.run([a.size, "-A", a.elf], check=True, capture_output=True, text=True).stdout
    sec = {}
    for line in out.splitlines():
        m = re.match(r"^(\.\S+)\s+(\d+)\s+(\d+)", line)
        if m:
            sec[m.group(1)] = int(m.group(2))
    flash = sum(sec.get(s, 0) for s in FLASH_SECTIONS)
    ram = sum(sec.get(s, 0) for s in RAM_SECTIONS)
    stack = sec.get(".stack", 0)
    if a.flash_limit and flash > a.flash_limit:
        problems.append(f"flash {flash} B over the budget of {a.flash_limit} B")
    if a.ram_limit and ram + stack > a.ram_limit:
        problems.append(f"static RAM {ram + stack} B (incl. {stack} B stack) over {a.ram_limit} B")

    frames = []
    for d in a.su_dir:
        for su in pathlib.Path(d).rglob("*.su"):
            for line in su.read_text(errors="replace").splitlines():
                parts = line.rsplit("\t", 2)
                if len(parts) == 3 and parts[1].isdigit():
                    frames.append((int(parts[1]), parts[2], parts[0]))
    frames.sort(reverse=True)

    lines = [f"image: {pathlib.Path(a.elf).name}",
             f"flash: {flash} B ({flash / 1024:.1f} KiB)" +
             (f" of {a.flash_limit // 1024} KiB budget" if a.flash_limit else "") +
             (f" (+ {sec['.image_header']} B update-image header before it)"
              if sec.get(".image_header") else ""),
             f"ram_static: {ram} B (.data {sec.get('.data', 0)} + .bss {sec.get('.bss', 0)} + "
             f".noinit {sec.get('.noinit', 0)}), stack reserved {stack} B, total {ram + stack} B" +
             (f" of {a.ram_limit // 1024} KiB budget" if a.ram_limit else ""),
             "sections: " + ", ".join(f"{k} {v}" for k, v in sec.items() if v and k.startswith(".")
                                      and not k.startswith(".debug") and k not in
                                      (".comment", ".ARM.attributes")),
             "heap/exceptions/RTTI: " + ("none linked" if not problems else "see problems") +
             (" (malloc/free: trapping stubs, heap_trap.cpp)" if trapped else ""),
             "largest stack frames (-fstack-usage):"]
    for size, kind, fn in frames[:8]:
        lines.append(f"  {size:5d} B {kind:8s} {fn}")
    for p in problems:
        lines.append(f"PROBLEM: {p}")
    text = "\n".join(lines) + "\n"
    pathlib.Path(a.out).write_text(text)
    sys.stdout.write(text)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
