#!/usr/bin/env python3
"""The DBC files and the C++ codec must agree on every signal, both ways.

Runs the codec's table dump (protocol_signal_dump, JSON from the compiled kSignals) and parses
the generated DBC files with a small parser of its own (BO_, SG_, VAL_, SIG_VALTYPE_, BA_
"VFrameFormat"); it shares no code with firmware/protocol/generate.py. For each message and node:
the CAN id, name, length and frame format; for each signal: start bit, length, byte order, sign,
scale, offset, min, max, unit, float type and enum values. A signal or message present on one
side only is an error.

    check_dbc.py --dump PROGRAM --dbc classic.dbc --dbc-fd fd.dbc --nodes N [--self-test]

--self-test also mutates the inputs in memory, one disagreement at a time, and fails unless the
comparison catches every one.
"""

import argparse
import json
import re
import subprocess
import sys

BO_RE = re.compile(r"^BO_\s+(\d+)\s+(\w+)\s*:\s*(\d+)\s+(\w+)\s*$")
SG_RE = re.compile(
    r'^\s+SG_\s+(\w+)\s*:\s*(\d+)\|(\d+)@([01])([+-])\s*\(\s*([^,\s]+)\s*,\s*([^)\s]+)\s*\)'
    r'\s*\[\s*([^|\s]+)\s*\|\s*([^\]\s]+)\s*\]\s*"([^"]*)"\s*(.*)$')
VAL_RE = re.compile(r"^VAL_\s+(\d+)\s+(\w+)\s+(.*?)\s*;\s*$")
VAL_PAIR_RE = re.compile(r'(-?\d+)\s+"([^"]*)"')
VALTYPE_RE = re.compile(r"^SIG_VALTYPE_\s+(\d+)\s+(\w+)\s*:\s*(\d)\s*;\s*$")
FRAME_FORMAT_RE = re.compile(r'^BA_\s+"VFrameFormat"\s+BO_\s+(\d+)\s+(\d+)\s*;\s*$')


def parse_dbc(text):
    """{id: {"name", "dlc", "tx", "signals": {name: {...}}, "format"}}"""
    messages, current = {}, None
    for lineno, line in enumerate(text.splitlines(), 1):
        if line.startswith("BO_ "):
            m = BO_RE.match(line)
            if not m:
                raise ValueError(f"line {lineno}: bad BO_ line: {line!r}")
            cid = int(m.group(1))
            if cid in messages:
                raise ValueError(f"line {lineno}: id {cid} defined twice")
            current = messages[cid] = {"name": m.group(2), "dlc": int(m.group(3)),
                                       "tx": m.group(4), "signals": {}, "format": None}
        elif re.match(r"^\s+SG_\s", line):
            m = SG_RE.match(line)
            if not m or current is None:
                raise ValueError(f"line {lineno}: bad SG_ line: {line!r}")
            name = m.group(1)
            if name in current["signals"]:
                raise ValueError(f"line {lineno}: signal {name} twice in {current['name']}")
            current["signals"][name] = {
                "start": int(m.group(2)), "length": int(m.group(3)),
                "little_endian": m.group(4) == "1", "signed": m.group(5) == "-",
                "scale": float(m.group(6)), "offset": float(m.group(7)),
                "min": float(m.group(8)), "max": float(m.group(9)), "unit": m.group(10),
                "float32": False, "values": None}
        elif line.strip() == "":
            current = None
        elif line.startswith("VAL_ "):
            m = VAL_RE.match(line)
            if not m:
                raise ValueError(f"line {lineno}: bad VAL_ line: {line!r}")
            sig = messages.get(int(m.group(1)), {}).get("signals", {}).get(m.group(2))
            if sig is None:
                raise ValueError(f"line {lineno}: VAL_ for an unknown signal")
            sig["values"] = {int(v): n for v, n in VAL_PAIR_RE.findall(m.group(3))}
        elif line.startswith("SIG_VALTYPE_"):
            m = VALTYPE_RE.match(line)
            if not m:
                raise ValueError(f"line {lineno}: bad SIG_VALTYPE_ line: {line!r}")
            sig = messages.get(int(m.group(1)), {}).get("signals", {}).get(m.group(2))
            if sig is None:
                raise ValueError(f"line {lineno}: SIG_VALTYPE_ for an unknown signal")
            sig["float32"] = m.group(3) == "1"
        elif line.startswith('BA_ "VFrameFormat"'):
            m = FRAME_FORMAT_RE.match(line)
            if not m or int(m.group(1)) not in messages:
                raise ValueError(f"line {lineno}: bad VFrameFormat line: {line!r}")
            messages[int(m.group(1))]["format"] = int(m.group(2))
    return messages


def expected_nodes(scope, nodes):
    joints = list(range(1, nodes + 1))
    return {"unicast": joints, "broadcast": [0], "any": [0] + joints}[scope]


def compare(dump, dbc, fd, nodes):
    """All disagreements between the codec's tables and one parsed DBC, as strings."""
    errors = []
    layout = "FD" if fd else "classic"
    enum_values = {}
    for e in dump["enum_values"]:
        enum_values.setdefault(e["enum"], {})[e["value"]] = e["name"]
    by_message = {}
    for s in dump["signals"]:
        by_message.setdefault(s["message"], []).append(s)
    seen_ids = set()
    for m in dump["messages"]:
        for node in expected_nodes(m["nodes"], nodes):
            cid = (m["function"] << 6) | node
            where = f"{layout} DBC {m['name']} node {node} (id {cid})"
            seen_ids.add(cid)
            bo = dbc.get(cid)
            if bo is None:
                errors.append(f"{where}: missing from the DBC")
                continue
            if bo["name"] != f"{m['name']}_n{node}":
                errors.append(f"{where}: DBC name {bo['name']}")
            length = m["fd_length"] if fd else m["classic_length"]
            if bo["dlc"] != length:
                errors.append(f"{where}: DBC length {bo['dlc']}, codec {length}")
            tx = "host" if m["direction"] == "host->joint" else f"joint{node}"
            if bo["tx"] != tx:
                errors.append(f"{where}: DBC transmitter {bo['tx']}, expected {tx}")
            if (bo["format"] == 14) != fd:
                errors.append(f"{where}: VFrameFormat {bo['format']} for a {layout} DBC")
            codec = {s["name"]: s for s in by_message.get(m["name"], []) if fd or not s["fd_only"]}
            for name in sorted(codec.keys() - bo["signals"].keys()):
                errors.append(f"{where}: signal {name} is in the codec, not in the DBC")
            for name in sorted(bo["signals"].keys() - codec.keys()):
                errors.append(f"{where}: signal {name} is in the DBC, not in the codec")
            for name in sorted(codec.keys() & bo["signals"].keys()):
                c, d = codec[name], bo["signals"][name]
                for key in ("start", "length", "little_endian", "signed", "scale", "offset",
                            "min", "max", "unit"):
                    if c[key] != d[key]:
                        errors.append(f"{where} {name}: {key} codec {c[key]!r}, DBC {d[key]!r}")
                if (c["type"] == "float32") != d["float32"]:
                    errors.append(f"{where} {name}: float32 codec {c['type'] == 'float32'}, "
                                  f"DBC {d['float32']}")
                want = enum_values.get(c["enum"]) if c["type"] == "enum" else None
                if want != d["values"]:
                    errors.append(f"{where} {name}: enum values codec {want}, DBC {d['values']}")
    for cid in sorted(dbc.keys() - seen_ids):
        errors.append(f"{layout} DBC: message {dbc[cid]['name']} (id {cid}) is not in the codec")
    return errors


def check(dump, classic_text, fd_text, nodes):
    errors = []
    for text, fd in ((classic_text, False), (fd_text, True)):
        try:
            errors += compare(dump, parse_dbc(text), fd, nodes)
        except ValueError as e:
            errors.append(f"{'FD' if fd else 'classic'} DBC does not parse: {e}")
    return errors


def self_test(dump, classic_text, fd_text, nodes):
    """Each mutation must be caught."""
    def sub(pattern, repl, text):
        new, n = re.subn(pattern, repl, text, count=1, flags=re.M)
        assert n == 1, f"self-test mutation {pattern!r} did not apply"
        return new

    sg = r"^( SG_ joint_torque_nm : )0\|16@1- \(0.002,0\) \[-65.5\|65.5\] \"Nm\""
    dbc_mutations = {
        "scale": (sg, r'\g<1>0|16@1- (0.0021,0) [-65.5|65.5] "Nm"'),
        "offset": (sg, r'\g<1>0|16@1- (0.002,1) [-65.5|65.5] "Nm"'),
        "start bit": (sg, r'\g<1>1|16@1- (0.002,0) [-65.5|65.5] "Nm"'),
        "length": (sg, r'\g<1>0|15@1- (0.002,0) [-65.5|65.5] "Nm"'),
        "byte order": (sg, r'\g<1>0|16@0- (0.002,0) [-65.5|65.5] "Nm"'),
        "sign": (sg, r'\g<1>0|16@1+ (0.002,0) [-65.5|65.5] "Nm"'),
        "min": (sg, r'\g<1>0|16@1- (0.002,0) [-65.4|65.5] "Nm"'),
        "max": (sg, r'\g<1>0|16@1- (0.002,0) [-65.5|65.6] "Nm"'),
        "unit": (sg, r'\g<1>0|16@1- (0.002,0) [-65.5|65.5] "N.m"'),
        "missing signal": (r"^ SG_ link_velocity_rad_s .*\n", ""),
        "extra signal": (r"^( SG_ seq : 52\|4@1\+ .*\n)",
                         r'\g<1> SG_ spare : 56|8@1+ (1,0) [0|255] "" host\n'),
        "length of a message": (r"^(BO_ \d+ heartbeat_n1: )4", r"\g<1>5"),
        "float type": (r"^SIG_VALTYPE_ \d+ motor_torque_nm : 1;\n", ""),
        "enum values": (r'^(VAL_ \d+ state 0 "disabled") 1 "ready"', r'\g<1> 1 "readdy"'),
        "missing message": (r"^BO_ \d+ echo_reply_n1:.*\n( SG_ .*\n)*", ""),
        "extra message": (r"^(BO_ \d+ echo_reply_n1:)", r'BO_ 2047 stray: 1 host\n SG_ x : 0|8@1+ (1,0) [0|255] "" host\n\n\1'),
    }
    missed = []
    for what, (pattern, repl) in dbc_mutations.items():
        for fd in (False, True):
            text = sub(pattern, repl, fd_text if fd else classic_text)
            errors = check(dump, text if not fd else classic_text, text if fd else fd_text, nodes)
            if not errors:
                missed.append(f"{'FD' if fd else 'classic'} DBC {what}")
    # The codec side: a signal the DBC lacks, a changed value.
    codec_mutations = {
        "codec signal removed": lambda d: d["signals"].pop(0),
        "codec scale": lambda d: d["signals"][0].update(scale=d["signals"][0]["scale"] * 2),
        "codec message removed": lambda d: d["messages"].pop(),
    }
    for what, mutate in codec_mutations.items():
        d = json.loads(json.dumps(dump))
        mutate(d)
        if not check(d, classic_text, fd_text, nodes):
            missed.append(what)
    # FD frames marked as classic.
    if not check(dump, classic_text, sub(r'^BA_ "VFrameFormat" BO_ \d+ 14;\n', "", fd_text), nodes):
        missed.append("FD frame format")
    return missed


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dump", required=True, help="the protocol_signal_dump program")
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--dbc-fd", required=True)
    ap.add_argument("--nodes", type=int, required=True)
    ap.add_argument("--self-test", action="store_true")
    args = ap.parse_args()
    dump = json.loads(subprocess.run([args.dump], check=True, capture_output=True,
                                     text=True).stdout)
    with open(args.dbc, encoding="utf-8") as f:
        classic_text = f.read()
    with open(args.dbc_fd, encoding="utf-8") as f:
        fd_text = f.read()
    errors = check(dump, classic_text, fd_text, args.nodes)
    for e in errors:
        print(e, file=sys.stderr)
    if errors:
        print(f"{len(errors)} disagreement(s) between the DBC files and the codec", file=sys.stderr)
        return 1
    n_sig = len(dump["signals"])
    print(f"DBC files and codec agree: {len(dump['messages'])} messages, {n_sig} signals, "
          f"nodes 1..{args.nodes}")
    if args.self_test:
        missed = self_test(dump, classic_text, fd_text, args.nodes)
        if missed:
            print("self-test: these disagreements went unnoticed: " + ", ".join(missed),
                  file=sys.stderr)
            return 1
        print("self-test: every injected disagreement was caught")
    return 0


if __name__ == "__main__":
    sys.exit(main())
