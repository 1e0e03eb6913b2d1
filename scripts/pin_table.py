#!/usr/bin/env python3
"""The joint board's pin map as a Markdown table, from the one place the board code sets the
pins: tjc::board::enable_peripherals() in firmware/targets/stm32f405/board.hpp (each
`f4::configure_pin(port, pin, mode, af[, pull[, high]]);  // what`).

    scripts/pin_table.py                       print the table
    scripts/pin_table.py --check docs/BRINGUP.md    exit 1 when the doc's table differs
    scripts/pin_table.py --update docs/BRINGUP.md   rewrite the doc's table

The doc's table sits between <!-- pin-map begin --> and <!-- pin-map end -->."""
import argparse
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BOARD = os.path.join(ROOT, "firmware", "targets", "stm32f405", "board.hpp")
BEGIN, END = "<!-- pin-map begin -->", "<!-- pin-map end -->"


def table(board_text):
    body = board_text[board_text.index("inline void enable_peripherals()"):]
    ports = dict(re.findall(r"auto& (\w+) = f4::mmio::gpio<f4::addr::kGpio([A-K])>\(\);", body))
    rows = []
    for m in re.finditer(r"f4::configure_pin\((\w+), (\d+), M::(\w+)(?:, (\d+))?"
                         r"(?:, f4::gpio::Pull::(\w+))?(?:, (true|false))?\);\s*//\s*(.*)", body):
        var, pin, mode, af, pull, high, what = m.groups()
        if var not in ports:
            raise SystemExit(f"{BOARD}: configure_pin on '{var}', not a GPIO port of the function")
        how = {"alternate": f"alternate function AF{af}", "output": "output (push-pull)",
               "analog": "analog", "input": "input"}.get(mode, mode)
        if pull and pull != "none":
            how += f", pull-{pull}"
        if high == "true":
            how += ", driven high at start"
        rows.append((ports[var], int(pin), how, what.strip()))
    if not rows:
        raise SystemExit(f"{BOARD}: no configure_pin calls found")
    rows.sort()
    out = ["| pin | function | configured as |", "|---|---|---|"]
    out += [f"| P{p}{n} | {w} | {h} |" for p, n, h, w in rows]
    return "\n".join(out) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--check", metavar="DOC")
    g.add_argument("--update", metavar="DOC")
    a = ap.parse_args()
    with open(BOARD) as f:
        t = table(f.read())
    doc = a.check or a.update
    if not doc:
        sys.stdout.write(t)
        return 0
    with open(doc) as f:
        text = f.read()
    if BEGIN not in text or END not in text:
        print(f"{doc}: no {BEGIN} ... {END} section", file=sys.stderr)
        return 1
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    new = f"{head}{BEGIN}\n{t}{END}{tail}"
    if a.check:
        if new != text:
            print(f"{doc}: the pin map differs from {BOARD}; refresh it with "
                  f"scripts/pin_table.py --update {doc}", file=sys.stderr)
            return 1
        print(f"{doc}: the pin map matches {os.path.relpath(BOARD, ROOT)}")
        return 0
    with open(doc, "w") as f:
        f.write(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
