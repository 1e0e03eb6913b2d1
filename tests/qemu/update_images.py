#!/usr/bin/env python3
"""The built update images (issue 20), for the ctests:
  update_images.py inspect --jointctl J --img X.img
      `jointctl update --inspect` passes the build's .img (the header complete, the image's CRC,
      the STM32F405 board, the slot's load address, this jointctl's protocol spec) and refuses
      it with one image byte flipped (exit 8, bad_crc).
  update_images.py variants --img X.img --out-dir D
      what the QEMU bootloader tests load at the slot (0x08004000), from the build's .img:
      confirmed.img (the confirm word programmed, as after a first boot: QEMU cannot program the
      trial word), flipped.img (confirmed, one image byte flipped), wrong_board.img (confirmed,
      another board id, the header's CRC recomputed so only the board check can refuse it),
      trials_used.img (unconfirmed, its three trial words programmed: started three times without
      confirming)."""
import argparse
import os
import subprocess
import sys
import tempfile
import zlib

HEADER_BYTES = 512
BOARD_AT = 24
HEADER_CRC_AT = 60
CONFIRM_AT = 64
TRIAL_AT = 68


def le32(b: bytes, at: int) -> int:
    return int.from_bytes(b[at:at + 4], "little")


def put32(b: bytearray, at: int, v: int) -> None:
    b[at:at + 4] = v.to_bytes(4, "little")


def inspect(a) -> int:
    failures = []
    r = subprocess.run([a.jointctl, "update", "--inspect", a.img], capture_output=True, text=True,
                       check=False)
    with open(a.img, "rb") as f:
        data = f.read()
    image = data[HEADER_BYTES:]
    expect = [f"{len(image)} bytes, CRC-32 0x{zlib.crc32(image):08X} (ok)",
              "board:         0x0F405001 (STM32F405 joint board)",
              "load address:  0x08004200", "(this jointctl's)"]
    print(r.stdout + r.stderr, end="")
    if r.returncode != 0:
        failures.append(f"inspect of the build's image: exit {r.returncode}")
    failures += [f"inspect: no {e!r}" for e in expect if e not in r.stdout]
    bad = bytearray(data)
    bad[HEADER_BYTES + (len(data) - HEADER_BYTES) // 2] ^= 0x01
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "flipped.img")
        with open(path, "wb") as f:
            f.write(bad)
        r = subprocess.run([a.jointctl, "update", "--inspect", path], capture_output=True,
                           text=True, check=False)
    if r.returncode != 8 or "bad_crc" not in r.stderr:
        failures.append(f"flipped byte: exit {r.returncode} {r.stderr.strip()}")
    for f in failures:
        print("FAIL: " + f)
    return 1 if failures else 0


def variants(a) -> int:
    with open(a.img, "rb") as f:
        data = bytearray(f.read())
    if len(data) <= HEADER_BYTES or le32(data, 0) != 0x4B4D4A54:
        print(f"{a.img}: not an update image", file=sys.stderr)
        return 1
    trials = bytearray(data)
    for t in range(3):
        put32(trials, TRIAL_AT + 4 * t, 0)
    put32(data, CONFIRM_AT, 0)
    flipped = bytearray(data)
    flipped[HEADER_BYTES + 1000] ^= 0x01  # in .text, past the vectors
    wrong = bytearray(data)
    put32(wrong, BOARD_AT, 0x0F405002)
    put32(wrong, HEADER_CRC_AT, zlib.crc32(bytes(wrong[:HEADER_CRC_AT])))
    os.makedirs(a.out_dir, exist_ok=True)
    for name, content in (("confirmed", data), ("flipped", flipped), ("wrong_board", wrong),
                          ("trials_used", trials)):
        path = os.path.join(a.out_dir, name + ".img")
        if os.path.exists(path) and os.path.samefile(path, a.img):
            print(f"{path} is the input", file=sys.stderr)
            return 1
        try:
            with open(path, "wb") as f:
                f.write(content)
        except OSError as e:
            print(f"{path}: {e}", file=sys.stderr)
            return 1
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    i = sub.add_parser("inspect")
    i.add_argument("--jointctl", required=True)
    i.add_argument("--img", required=True)
    v = sub.add_parser("variants")
    v.add_argument("--img", required=True)
    v.add_argument("--out-dir", required=True)
    a = ap.parse_args()
    return inspect(a) if a.cmd == "inspect" else variants(a)


if __name__ == "__main__":
    sys.exit(main())
