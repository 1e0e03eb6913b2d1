#!/usr/bin/env python3
"""The generator's frame lengths (its Markdown tables and bus-load check) agree with
hal/can_frame_time.hpp, the project's one definition: for every message of the spec, classic and
FD (11-bit identifiers, FD with bit-rate switch), and for every payload length.

    check_frame_bits.py --generator firmware/protocol/generate.py --spec spec.toml --dump EXE
"""

import argparse
import json
import subprocess
import sys
from pathlib import Path


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--generator", required=True, type=Path)
    ap.add_argument("--spec", required=True, type=Path)
    ap.add_argument("--dump", required=True, help="protocol_frame_bits_dump")
    args = ap.parse_args()
    sys.path.insert(0, str(args.generator.resolve().parent))
    from tjc_protocol_gen import bus_timing as bt
    from tjc_protocol_gen.spec_loader import load_spec

    cpp = json.loads(subprocess.run([args.dump], check=True, capture_output=True, text=True).stdout)
    spec = load_spec(args.spec)
    failures = []

    def compare(what, classic_length, fd_length, c):
        py = {"classic_bits": bt.classic_frame_bits(classic_length),
              "fd_nominal_bits": bt.fd_arbitration_bits(fd_length),
              "fd_data_bits": bt.fd_data_bits(fd_length)}
        for key, value in py.items():
            if c[key] != value:
                failures.append(f"{what}: {key} is {value} in the generator, {c[key]} in C++")

    by_name = {m["name"]: m for m in cpp["messages"]}
    if sorted(by_name) != sorted(m.name for m in spec.messages):
        failures.append("the codec's messages are not the spec's")
    for m in spec.messages:
        if m.name in by_name:
            compare(m.name, m.classic_length, m.fd_length, by_name[m.name])
    for entry in cpp["lengths"]:
        n = entry["length"]
        compare(f"{n} bytes", min(n, 8), n, entry)
    if len(cpp["lengths"]) != 65:
        failures.append(f"{len(cpp['lengths'])} payload lengths dumped, expected 0..64")
    for f in failures:
        print(f, file=sys.stderr)
    if failures:
        return 1
    print(f"frame bits agree for {len(spec.messages)} messages and 65 payload lengths")
    return 0


if __name__ == "__main__":
    sys.exit(main())
