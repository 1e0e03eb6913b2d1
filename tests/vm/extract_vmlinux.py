#!/usr/bin/env python3
"""Extracts the uncompressed ELF vmlinux from a bzImage (vmlinuz) for PVH boot with qemu -kernel.

usage: extract_vmlinux.py VMLINUZ OUT
Finds the compressed payload (xz, as Debian builds it; gzip and zstd-less fallbacks) and keeps the
first candidate that decompresses to an ELF file.
"""
import lzma
import sys
import zlib


def candidates(data: bytes):
    xz_magic = b"\xfd7zXZ\x00"
    pos = data.find(xz_magic)
    while pos != -1:
        try:
            yield lzma.LZMADecompressor(format=lzma.FORMAT_XZ).decompress(data[pos:])
        except lzma.LZMAError:
            pass
        pos = data.find(xz_magic, pos + 1)
    gz_magic = b"\x1f\x8b\x08"
    pos = data.find(gz_magic)
    while pos != -1:
        try:
            yield zlib.decompressobj(16 + zlib.MAX_WBITS).decompress(data[pos:])
        except zlib.error:
            pass
        pos = data.find(gz_magic, pos + 1)


def main() -> int:
    src, dst = sys.argv[1], sys.argv[2]
    data = open(src, "rb").read()
    for out in candidates(data):
        if out[:4] == b"\x7fELF":
            with open(dst, "wb") as f:
                f.write(out)
            return 0
    print(f"extract_vmlinux: no ELF kernel found in {src}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
