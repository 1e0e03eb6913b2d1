#!/usr/bin/env python3
"""Builds the initramfs (cpio newc, gzip) of one VM test.

usage: make_initramfs.py --out FILE --modules DIR --busybox PATH --init FILE --lib FILE
                         --script FILE [--program PATH]... [--tool NAME]... [--file SRC=DST]...

Layout in the guest:
  /init                 tests/vm/init.sh (busybox sh): modules, vcan0, runs /test/test.sh
  /bin/busybox          busybox-static; the applets are linked at boot (busybox --install)
  /lib/modules/*.ko     the CAN modules of the Debian kernel (fetch_kernel.sh)
  /usr/bin/NAME         --tool: a host program found on PATH (can-utils: candump, cansend, ...)
  /test/bin/NAME        --program: the project's test programs
  /test/test.sh         --script, run with sh -e;  /test/lib.sh: helpers it may source
  DST                   --file SRC=DST: any other file (data, logs)
Shared libraries of every ELF program are copied to their host paths (found with ldd), the dynamic
loader included, so programs need not be linked statically.
"""
import argparse
import gzip
import os
import shutil
import subprocess
import sys
import tempfile


class Cpio:
    def __init__(self) -> None:
        self.parts: list[bytes] = []
        self.ino = 1
        self.names: set[str] = set()

    def _entry(self, name: str, mode: int, data: bytes = b"", rdev: tuple[int, int] = (0, 0)) -> None:
        name = name.lstrip("/") or "."
        if name in self.names:
            return
        self.names.add(name)
        encoded = name.encode() + b"\0"
        fields = [self.ino, mode, 0, 0, 1, 0, len(data), 0, 0, rdev[0], rdev[1], len(encoded), 0]
        self.ino += 1
        header = b"070701" + b"".join(b"%08X" % f for f in fields)
        blob = header + encoded
        blob += b"\0" * (-len(blob) % 4)
        blob += data
        blob += b"\0" * (-len(blob) % 4)
        self.parts.append(blob)

    def directory(self, path: str) -> None:
        parts = path.strip("/").split("/")
        for i in range(1, len(parts) + 1):
            self._entry("/".join(parts[:i]), 0o040755)

    def file(self, path: str, data: bytes, executable: bool = True) -> None:
        self.directory(os.path.dirname(path.strip("/")) or ".")
        self._entry(path, 0o100755 if executable else 0o100644, data)

    def symlink(self, path: str, target: str) -> None:
        self.directory(os.path.dirname(path.strip("/")))
        self._entry(path, 0o120777, target.encode())

    def char_device(self, path: str, major: int, minor: int) -> None:
        self.directory(os.path.dirname(path.strip("/")))
        self._entry(path, 0o020600, b"", (major, minor))

    def archive(self) -> bytes:
        trailer = Cpio()
        trailer.ino = 0
        trailer._entry("TRAILER!!!", 0)
        return b"".join(self.parts + trailer.parts)


def is_elf(path: str) -> bool:
    with open(path, "rb") as f:
        return f.read(4) == b"\x7fELF"


def shared_libraries(path: str) -> list[str]:
    """The absolute paths ldd lists for an ELF program (none for a static one)."""
    result = subprocess.run(["ldd", path], capture_output=True, text=True)
    if result.returncode != 0:
        return []  # "not a dynamic executable"
    libs = []
    for line in result.stdout.splitlines():
        line = line.strip()
        if "=>" in line:
            target = line.split("=>", 1)[1].strip().split(" ")[0]
            if target.startswith("/"):
                libs.append(target)
            elif "not found" in line:
                sys.exit(f"make_initramfs: {path}: {line}")
        elif line.startswith("/"):
            libs.append(line.split(" ")[0])
    return libs


def stripped(path: str) -> bytes:
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "stripped")
        if subprocess.run(["strip", "--strip-debug", "-o", out, path]).returncode != 0:
            return open(path, "rb").read()
        return open(out, "rb").read()


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", required=True)
    ap.add_argument("--modules", required=True)
    ap.add_argument("--busybox", required=True)
    ap.add_argument("--init", required=True)
    ap.add_argument("--lib", required=True)
    ap.add_argument("--script", required=True)
    ap.add_argument("--program", action="append", default=[])
    ap.add_argument("--tool", action="append", default=[])
    ap.add_argument("--file", action="append", default=[])
    args = ap.parse_args()

    cpio = Cpio()
    for d in ("dev", "proc", "sys", "tmp", "run", "bin", "sbin", "usr/bin", "usr/sbin", "test/bin"):
        cpio.directory(d)
    cpio.char_device("dev/console", 5, 1)
    cpio.char_device("dev/null", 1, 3)
    cpio.file("bin/busybox", open(args.busybox, "rb").read())
    cpio.symlink("bin/sh", "busybox")
    cpio.file("init", open(args.init, "rb").read())
    cpio.file("test/lib.sh", open(args.lib, "rb").read(), executable=False)
    cpio.file("test/test.sh", open(args.script, "rb").read())
    for ko in sorted(os.listdir(args.modules)):
        if ko.endswith(".ko"):
            cpio.file(f"lib/modules/{ko}", open(os.path.join(args.modules, ko), "rb").read(), False)

    elves: list[tuple[str, str]] = []
    for program in args.program:
        elves.append((program, f"test/bin/{os.path.basename(program)}"))
    for tool in args.tool:
        found = shutil.which(tool)
        if not found:
            sys.exit(f"make_initramfs: '{tool}' not found on PATH (apt-get install can-utils)")
        elves.append((found, f"usr/bin/{tool}"))
    libs: set[str] = set()
    for src, dst in elves:
        # Without debug info: RelWithDebInfo programs are ten times their code, and the guest
        # unpacks the initramfs into 256 MB of RAM.
        cpio.file(dst, stripped(src) if is_elf(src) else open(src, "rb").read())
        if is_elf(src):
            libs.update(shared_libraries(src))
    for lib in sorted(libs):
        cpio.file(lib, open(os.path.realpath(lib), "rb").read())
    for spec in args.file:
        src, _, dst = spec.partition("=")
        cpio.file(dst or f"test/{os.path.basename(src)}", open(src, "rb").read(),
                  os.access(src, os.X_OK))

    data = gzip.compress(cpio.archive(), compresslevel=1, mtime=0)
    tmp = args.out + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
