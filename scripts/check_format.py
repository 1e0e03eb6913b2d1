#!/usr/bin/env python3
"""Checks that the hand-written C++ sources follow .clang-format; fails on any violation.

    scripts/check_format.py [--clang-format PATH] [--fix] [PATH ...]

Without paths it checks every .cpp/.hpp/.h under the source folders below (generated code lives
in build trees, which are skipped). With --fix it rewrites the files in place instead. Exit 0:
all clean; 1: violations (each file named, with its first differing lines); 2: usage or tool error.
"""
import argparse
import concurrent.futures
import difflib
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SOURCE_DIRS = ("firmware", "hal", "sim_hal", "tools", "tests", "bench", "fuzz")
SUFFIXES = (".cpp", ".hpp", ".h", ".cc")
SKIP_DIRS = {"build", ".git", "corpus", "__pycache__"}


def sources(paths):
    if paths:
        for p in paths:
            if os.path.isdir(p):
                yield from sources_under(p)
            else:
                yield p
        return
    for d in SOURCE_DIRS:
        yield from sources_under(os.path.join(ROOT, d))


def sources_under(top):
    for dirpath, dirnames, filenames in os.walk(top):
        dirnames[:] = sorted(d for d in dirnames if d not in SKIP_DIRS)
        for f in sorted(filenames):
            if f.endswith(SUFFIXES):
                yield os.path.join(dirpath, f)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clang-format", default="clang-format")
    ap.add_argument("--fix", action="store_true", help="rewrite the files instead of checking")
    ap.add_argument("paths", nargs="*")
    args = ap.parse_args()

    paths = list(sources(args.paths))

    def formatted(path):
        with open(path, encoding="utf-8") as f:
            original = f.read()
        # --style=file finds the repository's .clang-format from the file's folder upwards.
        done = subprocess.run([args.clang_format, "--style=file", "--assume-filename=" + path],
                              input=original, capture_output=True, text=True, check=False)
        return original, done

    bad = 0
    checked = 0
    with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
        try:
            results = list(pool.map(formatted, paths))
        except OSError as e:
            print(f"check_format: {e} (running {args.clang_format})", file=sys.stderr)
            return 2
    for path, (original, done) in zip(paths, results):
        checked += 1
        if done.returncode != 0:
            print(f"check_format: {args.clang_format} failed on {path}: {done.stderr.strip()}",
                  file=sys.stderr)
            return 2
        if done.stdout == original:
            continue
        bad += 1
        rel = os.path.relpath(path, ROOT)
        if args.fix:
            with open(path, "w", encoding="utf-8") as f:
                f.write(done.stdout)
            print(f"formatted {rel}")
            continue
        diff = list(difflib.unified_diff(original.splitlines(), done.stdout.splitlines(),
                                         rel, rel + " (clang-format)", n=0, lineterm=""))
        print(f"{rel}: not formatted")
        for line in diff[2:14]:
            print("    " + line)
    if checked == 0:
        print("check_format: no sources found", file=sys.stderr)
        return 2
    if bad and not args.fix:
        print(f"check_format: {bad} of {checked} files differ from .clang-format "
              f"(scripts/check_format.py --fix rewrites them)")
        return 1
    print(f"check_format: {checked} files checked, {bad} rewritten" if args.fix
          else f"check_format: {checked} files follow .clang-format")
    return 0


if __name__ == "__main__":
    sys.exit(main())
