#!/usr/bin/env python3
"""The generator refuses specs that break the protocol's rules, and says where.

Applies one mutation at a time to the real spec (overlapping signals, a signal straddling the
classic length, a min that is not a multiple of the scale, a scaled signal too wide to decode to
float exactly, a missed bus-load target, ...) and checks that generate.py rejects it with a
message naming the problem; the unmodified spec must load.

    check_generator.py --generator firmware/protocol/generate.py --spec spec.toml
"""

import argparse
import contextlib
import io
import sys
import tempfile
from pathlib import Path

# (what, old text, new text, expected part of the error message)
MUTATIONS = [
    ("overlapping signals", 'name = "seq"\n  start = 52', 'name = "seq"\n  start = 51',
     "is also used by"),
    ("signal straddling the classic length",
     'name = "raw_tick"\nfunction = 10\ndirection = "joint->host"\nnodes = "unicast"\nclassic_length = 8',
     'name = "raw_tick"\nfunction = 10\ndirection = "joint->host"\nnodes = "unicast"\nclassic_length = 7',
     "straddles"),
    ("min/max not a multiple of the scale",
     'scale = 0.002\n  min = -65.5\n  max = 65.5\n  unit = "Nm"\n  description = "joint torque reference (joint side)"',
     'scale = 0.002\n  min = -65.5\n  max = 65.501\n  unit = "Nm"\n  description = "joint torque reference (joint side)"',
     "is not offset + k * scale"),
    ("scaled signal too wide for an exact float",
     'scale = 0.0002\n  min = -800.0', 'scale = 0.0001\n  min = -800.0', "exceeds 2^22"),
    ("raw range beyond the field",
     'name = "torque_nm"\n  start = 0\n  length = 16', 'name = "torque_nm"\n  start = 0\n  length = 15',
     "does not fit in 15 signed bits"),
    ("enum value beyond the field", 'name = "state"\n  start = 48\n  length = 3',
     'name = "state"\n  start = 48\n  length = 2', "do not fit in 2 bits"),
    ("missed classic bus-load target", "classic_target_percent = 16.0",
     "classic_target_percent = 15.0", "exceeds the target"),
    ("missed FD bus-load target", "fd_target_percent = 50.0", "fd_target_percent = 45.0",
     "exceeds the target"),
    ("duplicate function code", 'name = "heartbeat"\nfunction = 9', 'name = "heartbeat"\nfunction = 8',
     "function 8 is also"),
    ("invalid FD length", "classic_length = 7\nfd_length = 12", "classic_length = 7\nfd_length = 10",
     "not a CAN FD payload length"),
    ("joint->host broadcast", 'name = "telemetry_fast"\nfunction = 6\ndirection = "joint->host"\nnodes = "unicast"',
     'name = "telemetry_fast"\nfunction = 6\ndirection = "joint->host"\nnodes = "any"', "unicast"),
    ("unknown key", 'name = "seq"\n  start = 52', 'name = "seq"\n  scal = 1\n  start = 52',
     "unknown key(s) scal"),
    ("C++ keyword as a name", 'name = "counter"\n  start = 0', 'name = "switch"\n  start = 0',
     "keyword"),
    ("signal beyond the FD length", 'name = "dob_saturated"\n  start = 90',
     'name = "dob_saturated"\n  start = 96', "beyond the FD length"),
    ("undefined enum", 'enum = "error_reason"', 'enum = "error_reasons"', "is not defined"),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--generator", required=True, type=Path)
    ap.add_argument("--spec", required=True, type=Path)
    args = ap.parse_args()
    # generate.py is the entry point of the tjc_protocol_gen package beside it.
    sys.path.insert(0, str(args.generator.resolve().parent))
    from tjc_protocol_gen.cli import main as generator_main
    from tjc_protocol_gen.errors import SpecError
    from tjc_protocol_gen.spec_loader import load_spec
    text = args.spec.read_text(encoding="utf-8")
    load_spec(args.spec)  # the real spec is fine
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mutated.toml"
        for what, old, new, expected in MUTATIONS:
            if text.count(old) != 1:
                failures.append(f"{what}: the text to mutate occurs {text.count(old)} times")
                continue
            path.write_text(text.replace(old, new), encoding="utf-8")
            try:
                load_spec(path)
                failures.append(f"{what}: accepted")
            except SpecError as e:
                if expected not in str(e):
                    failures.append(f"{what}: rejected, but with {str(e)!r}")
        # The command line reports a spec error with status 2 and the file name.
        path.write_text(text.replace("classic_target_percent = 16.0",
                                     "classic_target_percent = 15.0"), encoding="utf-8")
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            status = generator_main(["--spec", str(path), "--out-dir", tmp])
        if status != 2 or "mutated.toml: spec error: bus load" not in err.getvalue():
            failures.append(f"command line: status {status}, stderr {err.getvalue()!r}")
    for f in failures:
        print(f, file=sys.stderr)
    if failures:
        return 1
    print(f"generator rejects all {len(MUTATIONS)} broken specs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
