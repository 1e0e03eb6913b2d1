#!/usr/bin/env python3
"""docs/PROTOCOL.md must carry the reference the spec generates now.

Compares the section between the generator's markers in the committed document with the same
section of the freshly generated PROTOCOL_REFERENCE.md, and prints a diff and the command that
refreshes it when they differ.

    check_docs.py --doc docs/PROTOCOL.md --reference build/.../PROTOCOL_REFERENCE.md
"""

import argparse
import difflib
import sys

BEGIN = "<!-- BEGIN GENERATED PROTOCOL REFERENCE"
END = "<!-- END GENERATED PROTOCOL REFERENCE -->"
REFRESH = ("cmake --build --preset host --target protocol_update_docs\n"
           "  (or: python3 firmware/protocol/generate.py --update-docs docs/PROTOCOL.md)")


def section(text):
    a = text.find(BEGIN)
    b = text.find(END)
    if a < 0 or b < a:
        return None
    return text[a:b + len(END)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--doc", required=True)
    ap.add_argument("--reference", required=True)
    args = ap.parse_args()
    with open(args.reference, encoding="utf-8") as f:
        want = section(f.read())
    with open(args.doc, encoding="utf-8") as f:
        have = section(f.read())
    if want is None:
        print(f"{args.reference}: no generated section (generator broken?)", file=sys.stderr)
        return 1
    if have is None:
        print(f"{args.doc}: the markers of the generated section are missing.\n"
              f"Put them back and refresh it with:\n  {REFRESH}", file=sys.stderr)
        return 1
    if have != want:
        diff = list(difflib.unified_diff(have.splitlines(), want.splitlines(),
                                         "docs/PROTOCOL.md (committed)",
                                         "generated from the spec now", lineterm="", n=1))
        print("\n".join(diff[:60]), file=sys.stderr)
        if len(diff) > 60:
            print(f"... {len(diff) - 60} more diff lines", file=sys.stderr)
        print(f"\n{args.doc} is stale: its generated protocol reference differs from what "
              f"firmware/protocol/spec/joint_protocol.toml gives now.\nRefresh it with:\n  "
              f"{REFRESH}", file=sys.stderr)
        return 1
    print(f"{args.doc}: the generated reference is up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
