#!/usr/bin/env python3
"""The build step's image writer and `jointctl update --inspect` together: make_image.py wraps a
raw binary in the header, jointctl reads it back field by field; a truncated, an oversized, a
flipped-byte and a random file are refused before any bus is opened (exit 8, the reason named);
the build's --template mode writes the same image from a linked header template."""
import os
import random
import subprocess
import sys
import tempfile
import zlib


def run(argv):
    return subprocess.run(argv, capture_output=True, text=True, check=False)


def template_cases(d, make_image, jointctl, good, payload):
    """--template (the build's step): a .bin that starts with the application's header template
    (size and CRCs zero) becomes the same image as from the arguments; a .bin without the template,
    with programmed trial words or with nothing after the header is refused."""
    failures = []
    template = bytearray(good[:512])
    for at in (8, 12, 60):  # size, image CRC, header CRC: what the template leaves to the step
        template[at:at + 4] = bytes(4)
    src = os.path.join(d, "linked.bin")
    out = os.path.join(d, "linked.img")
    with open(src, "wb") as f:
        f.write(bytes(template) + payload)
    r = run([sys.executable, make_image, "--template", src, "--out", out])
    if r.returncode != 0 or open(out, "rb").read() != good:
        failures.append(f"--template: rc {r.returncode} {r.stderr.strip()}, not the same image")
    r = run([jointctl, "update", "--inspect", out])
    if r.returncode != 0:
        failures.append(f"--template image inspect: rc {r.returncode} {r.stdout}")
    trial = bytearray(template)
    trial[68:72] = bytes(4)
    bad = {"no template": (payload, "no header template"),
           "trial word": (bytes(trial) + payload, "confirm/trial words not erased"),
           "header only": (bytes(template), "no image after")}
    for name, (data, reason) in bad.items():
        with open(src, "wb") as f:
            f.write(data)
        r = run([sys.executable, make_image, "--template", src, "--out", out])
        if r.returncode == 0 or reason not in r.stderr:
            failures.append(f"--template {name}: rc {r.returncode} {r.stderr.strip()}")
    r = run([sys.executable, make_image, "--template", src, "--out", out, "--board-id", "1"])
    if r.returncode == 0:
        failures.append("--template with a header field given: accepted")
    return failures


def main() -> int:
    make_image, jointctl = sys.argv[1], sys.argv[2]
    failures = []
    with tempfile.TemporaryDirectory() as d:
        raw = os.path.join(d, "app.bin")
        img = os.path.join(d, "app.update.bin")
        payload = bytes(random.Random(1).randrange(256) for _ in range(5000))
        with open(raw, "wb") as f:
            f.write(payload)
        r = run([sys.executable, make_image, "--bin", raw, "--out", img, "--firmware-version",
                 "0x010203", "--spec-hash", "0x12345678", "--board-id", "0x0F405001",
                 "--load-address", "0x08004200"])
        if r.returncode != 0:
            print(r.stderr)
            return 1
        r = run([jointctl, "update", "--inspect", img])
        expect = ["5000 bytes, CRC-32 0x%08X (ok)" % zlib.crc32(payload), "firmware:      1.2.3",
                  "protocol spec: 0x12345678 (differs", "board:         0x0F405001 (STM32F405",
                  "load address:  0x08004200"]
        if r.returncode != 0 or any(e not in r.stdout for e in expect):
            failures.append(f"inspect: rc {r.returncode}\n{r.stdout}{r.stderr}")
        with open(img, "rb") as f:
            good = f.read()
        flipped = bytearray(good)
        flipped[2000] ^= 1
        cases = {"truncated": (good[:-1], "truncated (5511 bytes, the header says 5512)"),
                 "oversized": (good + b"\0", "oversized"),
                 "flipped": (bytes(flipped), "bad_crc"),
                 "random": (bytes(random.Random(2).randrange(256) for _ in range(4096)),
                            "bad_magic")}
        for name, (data, reason) in cases.items():
            path = os.path.join(d, name + ".bin")
            with open(path, "wb") as f:
                f.write(data)
            # With joints to talk to (--sil): the file is refused before anything is sent.
            for argv in ([jointctl, "update", "--inspect", path],
                         [jointctl, "--sil", "1", "update", path, "--node", "1"]):
                r = run(argv)
                if r.returncode != 8 or reason not in r.stderr:
                    failures.append(f"{name} {argv[1:]}: rc {r.returncode} {r.stderr.strip()}")
        # The writer never replaces its input.
        r = run([sys.executable, make_image, "--bin", raw, "--out", raw, "--firmware-version", "1",
                 "--spec-hash", "1", "--board-id", "1", "--load-address", "1"])
        if r.returncode == 0:
            failures.append("make_image.py overwrote its input")
        failures += template_cases(d, make_image, jointctl, good, payload)
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
