"""The command line: generate.py's main."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .bus_timing import _self_check_timing
from .cpp_codec import gen_cpp
from .dbc import gen_dbc
from .errors import SpecError
from .reference import BEGIN_MARK, END_MARK, REFRESH_HINT, extract_section, gen_reference, gen_reference_section
from .spec_loader import load_spec


def write_if_changed(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description="Generate the tjc joint protocol's C++ codec, DBC "
                                 "files and Markdown reference from its spec.")
    ap.add_argument("--spec", type=Path,
                    default=Path(__file__).resolve().parent.parent / "spec" / "joint_protocol.toml")
    ap.add_argument("--out-dir", type=Path)
    ap.add_argument("--dbc-nodes", type=int, default=6,
                    help="joints 1..N the DBC lists (the protocol allows 63)")
    ap.add_argument("--update-docs", type=Path, metavar="PROTOCOL_MD")
    ap.add_argument("--check-docs", type=Path, metavar="PROTOCOL_MD")
    args = ap.parse_args(argv)
    _self_check_timing()
    try:
        spec = load_spec(args.spec)
    except SpecError as e:
        print(f"{args.spec}: spec error: {e}", file=sys.stderr)
        return 2
    if not 1 <= args.dbc_nodes <= 63:
        print("--dbc-nodes must be 1..63", file=sys.stderr)
        return 2
    section = gen_reference_section(spec)
    if args.out_dir:
        out = args.out_dir
        write_if_changed(out / "protocol" / "joint_protocol.hpp", gen_cpp(spec))
        write_if_changed(out / "joint_protocol.dbc", gen_dbc(spec, args.dbc_nodes, fd=False))
        write_if_changed(out / "joint_protocol_fd.dbc", gen_dbc(spec, args.dbc_nodes, fd=True))
        write_if_changed(out / "PROTOCOL_REFERENCE.md", gen_reference(spec))
    if args.update_docs:
        text = args.update_docs.read_text(encoding="utf-8")
        a, b = text.find(BEGIN_MARK), text.find(END_MARK)
        if a < 0 or b < a:
            print(f"{args.update_docs}: no generated section markers", file=sys.stderr)
            return 1
        end = b + len(END_MARK)
        if text[end:end + 1] == "\n":
            end += 1
        write_if_changed(args.update_docs, text[:a] + section + text[end:])
    if args.check_docs:
        current = extract_section(args.check_docs.read_text(encoding="utf-8"))
        if current != section:
            print(f"{args.check_docs}: the generated protocol reference is stale.\n"
                  f"Refresh it with: {REFRESH_HINT}", file=sys.stderr)
            return 1
    return 0
