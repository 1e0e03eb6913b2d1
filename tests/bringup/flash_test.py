#!/usr/bin/env python3
"""The `flash` target's script (firmware/targets/stm32f405/flash.cmake) against fake programmers:
it finds the programmer on PATH when it runs (not at configure time), passes the image and the
probe configuration (the bootloader at 0x08000000 and the update image at the slot, 0x08004000),
and turns the usual failures - no probe, no udev permission, no power - into
a hint besides the tool's own message; a missing tool names `scripts/bootstrap.sh --bench`."""
import argparse
import os
import stat
import subprocess
import sys
import tempfile

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL:", what)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cmake", required=True)
    ap.add_argument("--script", required=True)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="flash_test_") as d:
        bindir = os.path.join(d, "bin")
        os.makedirs(bindir)
        args_file = os.path.join(d, "args")
        for tool in ("openocd", "st-flash"):
            path = os.path.join(bindir, tool)
            with open(path, "w") as f:
                f.write('#!/bin/sh\nprintf "%s\\n" "$@" -- >> "$FAKE_ARGS"\n'
                        'printf "%s\\n" "$FAKE_MSG" >&2\nexit "$FAKE_RC"\n')
            os.chmod(path, stat.S_IRWXU)

        def flash(tool, msg, rc, path=bindir):
            env = {"PATH": path, "FAKE_MSG": msg, "FAKE_RC": str(rc), "FAKE_ARGS": args_file,
                   "HOME": d}
            if os.path.exists(args_file):
                os.remove(args_file)
            p = subprocess.run([a.cmake, f"-DTOOL={tool}", "-DBOOT_BIN=/img/boot.bin",
                                "-DIMAGE=/img/joint.img", "-DOPENOCD_INTERFACE=interface/stlink.cfg",
                                "-DOPENOCD_TARGET=target/stm32f4x.cfg", "-P", a.script],
                               capture_output=True, text=True, env=env)
            return p.returncode, " ".join((p.stdout + p.stderr).split())  # cmake wraps lines

        rc, out = flash("openocd", "", 0, path=os.path.join(d, "empty"))
        check(rc != 0 and "bootstrap.sh --bench" in out and "openocd not found" in out,
              f"missing openocd: {rc}: {out}")
        rc, out = flash("openocd", "** Programming Finished **", 0)
        argv = open(args_file).read().split("\n")
        check(rc == 0, f"openocd ok: exit {rc}: {out}")
        check(argv.count("--") == 1 and "program /img/boot.bin verify 0x08000000" in argv and
              "program /img/joint.img verify reset exit 0x08004000" in argv and
              argv.index("program /img/boot.bin verify 0x08000000") <
              argv.index("program /img/joint.img verify reset exit 0x08004000") and
              "interface/stlink.cfg" in argv, f"openocd argv: {argv}")
        cases = [
            ("openocd", "Error: open failed", "no probe found on USB"),
            ("openocd", "Error: libusb_open() failed with LIBUSB_ERROR_ACCESS", "udev"),
            ("openocd", "Error: init mode failed (unable to connect to the target)",
             "is the board powered"),
            ("openocd", "Warn : target voltage may be too low for reliable debugging",
             "is the board powered"),
            ("st-flash", "Couldn't find any ST-Link devices", "no probe found on USB"),
            ("st-flash", "WARN usb.c: Couldn't open device: LIBUSB_ERROR_ACCESS", "udev"),
            ("st-flash", "Failed to enter SWD mode", "is the board powered"),
        ]
        for tool, msg, hint in cases:
            rc, out = flash(tool, msg, 1)
            check(rc != 0 and msg in out and hint in out, f"{tool} '{msg}': want '{hint}': {out}")
        rc, out = flash("openocd", "Error: something else entirely", 1)
        check(rc != 0 and "its messages are above" in out and "Likely" not in out,
              f"unknown failure: {out}")
        rc, out = flash("st-flash", "", 0)
        argv = open(args_file).read().split("\n")
        check(rc == 0 and argv == ["write", "/img/boot.bin", "0x08000000", "--", "--reset",
                                   "write", "/img/joint.img", "0x08004000", "--", ""],
              f"st-flash argv: {argv}")
        # A failed first write (the bootloader) stops there: the slot is not written.
        rc, out = flash("st-flash", "Failed to enter SWD mode", 1)
        argv = open(args_file).read().split("\n")
        check(rc != 0 and argv.count("--") == 1, f"st-flash after a failed write: {argv}")
    print(f"{len(FAILURES)} failures")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
