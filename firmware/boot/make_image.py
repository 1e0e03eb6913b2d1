#!/usr/bin/env python3
"""Writes an update image: the 512-byte header (firmware/boot/include/boot/image_header.hpp)
followed by the application's raw binary (objcopy -O binary of an image linked at the slot's
load address). Two ways:
  --template BIN: BIN starts with the application's own header template (its `.image_header`
      section: magic, format, firmware version, spec hash, board id, load address, as the
      firmware was compiled); size and CRCs are filled in. What the build runs after each link.
  --bin BIN --firmware-version ... --board-id ... --load-address ...: BIN is the application
      alone; the header is made from the arguments (tests, other boards).
jointctl update --inspect reads the result. The output never replaces the input; a failed write
is an error (exit 1)."""
import argparse
import os
import re
import sys
import zlib

MAGIC = 0x4B4D4A54
FORMAT_VERSION = 1
HEADER_BYTES = 512
HEADER_CRC_AT = 60
CONFIRM_AT = 64
CHECKED_END = 80


def header(image: bytes, version: int, spec_hash: int, board: int, load: int) -> bytes:
    h = bytearray(b"\xff" * HEADER_BYTES)
    h[32:HEADER_CRC_AT] = bytes(HEADER_CRC_AT - 32)  # reserved: 0
    words = [MAGIC, FORMAT_VERSION | (HEADER_BYTES << 16), len(image), zlib.crc32(image),
             version, spec_hash, board, load]
    for i, w in enumerate(words):
        h[4 * i:4 * i + 4] = w.to_bytes(4, "little")
    h[HEADER_CRC_AT:HEADER_CRC_AT + 4] = zlib.crc32(bytes(h[:HEADER_CRC_AT])).to_bytes(4, "little")
    assert h[CONFIRM_AT:CHECKED_END] == b"\xff" * (CHECKED_END - CONFIRM_AT)
    return bytes(h)


def from_template(data: bytes, max_image_bytes: int):
    """The template header's fields and the image after it; SystemExit naming what is wrong."""
    if len(data) <= HEADER_BYTES:
        raise SystemExit(f"make_image.py: --template: {len(data)} bytes, no image after the "
                         f"{HEADER_BYTES}-byte header")
    words = [int.from_bytes(data[i:i + 4], "little") for i in range(0, CHECKED_END, 4)]
    if words[0] != MAGIC or words[1] != FORMAT_VERSION | (HEADER_BYTES << 16):
        raise SystemExit("make_image.py: --template: no header template (magic/format) at the "
                         "start: is the .image_header section linked first?")
    if data[CONFIRM_AT:HEADER_BYTES] != b"\xff" * (HEADER_BYTES - CONFIRM_AT):
        raise SystemExit("make_image.py: --template: confirm/trial words not erased")
    image = data[HEADER_BYTES:]
    if len(image) > max_image_bytes:
        raise SystemExit(f"make_image.py: --template: {len(image)} bytes, the slot takes "
                         f"{max_image_bytes}")
    return words[4], words[5], words[6], words[7], image


def number(text: str) -> int:
    value = int(text, 0)
    if not 0 <= value <= 0xFFFFFFFF:
        raise argparse.ArgumentTypeError(f"{text}: not a 32-bit value")
    return value


def spec_hash_of(path: str) -> int:
    with open(path, encoding="utf-8") as f:
        m = re.search(r"kSpecHash\s*=\s*(0x[0-9a-fA-F]+)u", f.read())
    if m is None:
        raise SystemExit(f"make_image.py: {path}: no kSpecHash")
    return int(m.group(1), 16)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    source = ap.add_mutually_exclusive_group(required=True)
    source.add_argument("--bin", help="the application's raw binary (header from the arguments)")
    source.add_argument("--template", help="the application's raw binary from its .image_header")
    ap.add_argument("--out", required=True, help="the update image to write")
    ap.add_argument("--firmware-version", type=number, help="major << 16 | minor << 8 | patch")
    spec = ap.add_mutually_exclusive_group()
    spec.add_argument("--spec-hash", type=number)
    spec.add_argument("--spec-header", help="the generated joint_protocol.hpp (its kSpecHash)")
    ap.add_argument("--board-id", type=number)
    ap.add_argument("--load-address", type=number)
    ap.add_argument("--max-image-bytes", type=number, default=96 * 1024)
    a = ap.parse_args()
    given = [a.firmware_version, a.spec_hash, a.spec_header, a.board_id, a.load_address]
    if a.template is not None and any(v is not None for v in given):
        ap.error("--template takes the header's fields from the template, not the arguments")
    if a.bin is not None and (a.firmware_version is None or a.board_id is None or
                              a.load_address is None or (a.spec_hash is None and
                                                         a.spec_header is None)):
        ap.error("--bin needs --firmware-version, --spec-hash/--spec-header, --board-id and "
                 "--load-address")
    src = a.bin if a.bin is not None else a.template
    if os.path.exists(a.out) and os.path.samefile(src, a.out):
        print(f"make_image.py: --out {a.out} is the input", file=sys.stderr)
        return 1
    with open(src, "rb") as f:
        image = f.read()
    if a.template is not None:
        version, spec_hash, board, load, image = from_template(image, a.max_image_bytes)
        a.firmware_version, a.board_id, a.load_address = version, board, load
    else:
        if not image:
            print(f"make_image.py: {a.bin}: empty", file=sys.stderr)
            return 1
        if len(image) > a.max_image_bytes:
            print(f"make_image.py: {a.bin}: {len(image)} bytes, the slot takes "
                  f"{a.max_image_bytes}", file=sys.stderr)
            return 1
        spec_hash = a.spec_hash if a.spec_hash is not None else spec_hash_of(a.spec_header)
    data = header(image, a.firmware_version, spec_hash, a.board_id, a.load_address) + image
    try:
        with open(a.out, "wb") as f:
            f.write(data)
    except OSError as e:
        print(f"make_image.py: {a.out}: {e}", file=sys.stderr)
        return 1
    print(f"{a.out}: {len(image)} bytes, version 0x{a.firmware_version:06X}, board "
          f"0x{a.board_id:08X}, load 0x{a.load_address:08X}, CRC-32 0x{zlib.crc32(image):08X}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
