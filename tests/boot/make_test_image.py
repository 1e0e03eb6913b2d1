#!/usr/bin/env python3
"""A test update image: N deterministic payload bytes (a seed) wrapped by make_image.py's header,
for the VM test's joint_sil joints (board id 0x51110001)."""
import argparse
import importlib.util
import random
import re
import sys

ap = argparse.ArgumentParser(description=__doc__)
ap.add_argument("--make-image", required=True, help="firmware/boot/make_image.py")
ap.add_argument("--spec-header", required=True, help="the generated joint_protocol.hpp")
ap.add_argument("--bytes", type=int, required=True)
ap.add_argument("--seed", type=int, required=True)
ap.add_argument("--version", type=lambda t: int(t, 0), required=True)
ap.add_argument("--out", required=True)
a = ap.parse_args()
spec = importlib.util.spec_from_file_location("make_image", a.make_image)
mi = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mi)
with open(a.spec_header, encoding="utf-8") as f:
    spec_hash = int(re.search(r"kSpecHash\s*=\s*(0x[0-9a-fA-F]+)u", f.read()).group(1), 16)
payload = random.Random(a.seed).randbytes(a.bytes)
try:
    with open(a.out, "wb") as f:
        f.write(mi.header(payload, a.version, spec_hash, 0x51110001, 0x08004200) + payload)
except OSError as e:
    sys.exit(f"make_test_image.py: {a.out}: {e}")
