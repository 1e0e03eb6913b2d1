#!/usr/bin/env python3
"""Generate the tjc joint protocol's C++ codec, DBC files and Markdown reference from its spec.

    generate.py --spec spec/joint_protocol.toml --out-dir DIR [--dbc-nodes N]
        writes DIR/protocol/joint_protocol.hpp, DIR/joint_protocol.dbc (classic CAN),
        DIR/joint_protocol_fd.dbc (CAN FD layouts) and DIR/PROTOCOL_REFERENCE.md
    generate.py --spec ... --update-docs docs/PROTOCOL.md
        rewrites the generated section of the hand-written protocol document
    generate.py --spec ... --check-docs docs/PROTOCOL.md
        exits 1 if that section differs from what the spec gives now

The work is done by the tjc_protocol_gen package beside this file. Every rule the spec must follow
is checked there; a spec error names the message and signal and exits with status 2.
"""

import sys
from pathlib import Path

sys.dont_write_bytecode = True  # keep the source tree clean: the build runs this
sys.path.insert(0, str(Path(__file__).resolve().parent))

from tjc_protocol_gen.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
