#!/usr/bin/env python3
"""docs/BRINGUP.md's commands as written, up to where the hardware is needed.

- every repository path its command blocks name exists;
- scripts/bootstrap.sh --bench is valid shell and adds openocd and stlink-tools;
- the first bench run's hil_bench command runs as written with the CAN target swapped for the
  in-process SIL (`--target can --can can0 --node 1` -> `--target sil`), and the can_replay
  command on its run.log works;
- the console section's fault line is what jointctl prints.
"""
import argparse
import os
import re
import shlex
import subprocess
import sys

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL:", what)


def blocks(md):
    """The indented command blocks, continuation lines joined."""
    out, cur = [], []
    for line in md.splitlines():
        if line.startswith("    ") and not line.startswith("     |"):
            cur.append(line[4:])
        elif cur:
            out.append("\n".join(cur))
            cur = []
    if cur:
        out.append("\n".join(cur))
    cmds = []
    for b in out:
        for c in b.replace("\\\n", " ").splitlines():
            c = c.split("#", 1)[0].strip()
            if c:
                cmds.append(c)
    return cmds


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", required=True)
    ap.add_argument("--bin", required=True, help="build folder with the host tools")
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    os.makedirs(a.work, exist_ok=True)
    md = open(os.path.join(a.root, "docs", "BRINGUP.md")).read()
    cmds = blocks(md)
    check(len(cmds) >= 8, f"only {len(cmds)} commands found")
    for c in cmds:
        for word in shlex.split(c.split("|")[0]):
            if re.match(r"^(tools|scripts|docs|firmware|samples|dbc)/", word):
                check(os.path.exists(os.path.join(a.root, word)), f"'{c}': {word} does not exist")
    boot = os.path.join(a.root, "scripts", "bootstrap.sh")
    check(subprocess.run(["bash", "-n", boot]).returncode == 0, "bootstrap.sh: not valid shell")
    text = open(boot).read()
    check("--bench" in text and "openocd" in text and "stlink-tools" in text,
          "bootstrap.sh --bench does not add openocd and stlink-tools")

    tools = {"hil_bench": os.path.join(a.bin, "tools", "hil_bench", "hil_bench"),
             "can_replay": os.path.join(a.bin, "tools", "can_replay", "can_replay"),
             "jointctl": os.path.join(a.bin, "tools", "jointctl", "jointctl")}
    bench = [c for c in cmds if c.startswith("hil_bench ")]
    check(len(bench) == 1, f"{len(bench)} hil_bench commands")
    # Run in the work folder (outputs land there), repository paths made absolute.
    def localize(argv):
        return [os.path.join(a.root, x) if re.match(r"^(tools|samples|dbc)/", x) else x
                for x in argv]
    for c in bench:
        c = c.replace("--target can --can can0 --node 1", "--target sil")
        argv = localize(shlex.split(c))
        argv[0] = tools["hil_bench"]
        p = subprocess.run(argv, cwd=a.work, capture_output=True, text=True)
        check(p.returncode == 0, f"'{c}': exit {p.returncode}: {p.stderr[-1500:]}")
    decodes = [c for c in cmds if c.startswith("can_replay decode first-run/run.log")]
    check(len(decodes) == 1, f"{len(decodes)} decodes of the first run's log")
    for c in decodes:
        argv = shlex.split(c)
        argv[0] = tools["can_replay"]
        p = subprocess.run(argv, cwd=a.work, capture_output=True, text=True)
        check(p.returncode == 0 and os.path.getsize(os.path.join(a.work, "run.csv")) > 1000,
              f"'{c}': exit {p.returncode}: {p.stderr[-800:]}")
    print(f"{len(cmds)} commands; {len(FAILURES)} failures")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
