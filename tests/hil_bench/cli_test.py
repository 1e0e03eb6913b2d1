#!/usr/bin/env python3
"""hil_bench's command line and reports as a CI keeps them.

1. a target that cannot be reached (--target can on an interface that does not exist: the host
   has no CAN) still writes JUnit, every scenario a failed test naming the error, and the
   report; the exit status says the target did not answer;
2. -q prints exactly one line, the summary;
3. a SIL report records the commit, the firmware version, the spec hash and the parameters the
   joint ran with, says its times are simulated seconds, writes paths relative to the report and
   the JUnit file, and its events CSV names the steps, the injection and the fault.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

FAILURES = []


def check(cond, what):
    if not cond:
        FAILURES.append(what)
        print("FAIL:", what)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hil-bench", required=True)
    ap.add_argument("--scenarios", required=True)
    ap.add_argument("--work", required=True)
    a = ap.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    s1 = os.path.join(a.scenarios, "torque-step-locked.toml")
    s2 = os.path.join(a.scenarios, "fault-torque-sensor-stuck.toml")

    # 1. unreachable
    junit = os.path.join(a.work, "unreachable", "junit.xml")
    os.makedirs(os.path.dirname(junit))
    p = subprocess.run([a.hil_bench, "--target", "can", "--can", "nosuchcan0", "--junit", junit,
                        "--report", os.path.join(a.work, "unreachable", "report"), s1, s2],
                       capture_output=True, text=True)
    check(p.returncode in (3, 6), f"unreachable: exit {p.returncode} (3 or 6): {p.stderr}")
    check(os.path.exists(junit), "unreachable: no JUnit file")
    if os.path.exists(junit):
        suite = ET.parse(junit).getroot().find("testsuite")
        cases = suite.findall("testcase")
        check(len(cases) == 2, f"unreachable: {len(cases)} testcases, 2 scenarios")
        for c in cases:
            err = c.find("error")
            check(err is not None and "target not reachable" in err.get("message", ""),
                  f"unreachable: testcase {c.get('name')} has no error naming the target")
        check(suite.get("errors") == "2", f"unreachable: errors={suite.get('errors')}")
    report = os.path.join(a.work, "unreachable", "report", "report.md")
    check(os.path.exists(report) and "not reached" in open(report).read(),
          "unreachable: the report is missing or does not say the joint was not reached")

    # 2. -q: one line
    p = subprocess.run([a.hil_bench, "--target", "sil", "-q", s1], capture_output=True, text=True)
    lines = p.stderr.strip().splitlines()
    check(p.returncode == 0 and len(lines) == 1, f"-q: exit {p.returncode}, lines {lines}")
    check(bool(lines) and re.search(r"1 scenario\(s\), 1 passed, 0 failed, 0 skipped "
                                    r"\([0-9.]+ s simulated", lines[0]), f"-q line: {lines}")

    # 3. a SIL report
    rdir = os.path.join(a.work, "sil", "report")
    junit = os.path.join(a.work, "sil", "junit.xml")
    p = subprocess.run([a.hil_bench, "--target", "sil", "--report", rdir, "--junit", junit, s1, s2],
                       capture_output=True, text=True)
    check(p.returncode == 0, f"sil: exit {p.returncode}: {p.stderr}")
    check("s simulated)" in p.stderr, f"sil: console times do not say simulated: {p.stderr}")
    md = open(os.path.join(rdir, "report.md")).read()
    check(re.search(r"built from commit `[0-9a-f]{7,}", md) is not None, "report: no commit")
    check(re.search(r"firmware version 0x[0-9A-F]{8}, protocol \d+\.\d+, spec hash 0x[0-9A-F]{8}",
                    md) is not None, "report: no firmware version / spec hash")
    check("time (simulated s)" in md, "report: times not marked simulated")
    check("| pi_kp |" in md and "| torque_ref_limit_nm |" in md, "report: no parameters")
    rel = os.path.relpath(s1, rdir)
    check(f"`{rel}`" in md, f"report: scenario path not relative to the report ({rel})")
    check(os.path.abspath(rdir) not in md, "report: an absolute path into the report folder")
    root = ET.parse(junit).getroot().find("testsuite")
    props = {q.get("name"): q.get("value") for q in root.find("properties")}
    for key in ("commit", "firmware_version", "spec_hash", "time"):
        check(props.get(key), f"junit: no {key} property ({props})")
    check(props.get("time", "").startswith("simulated"), f"junit: time {props.get('time')}")
    case = root.findall("testcase")[0]
    check(case.get("file") == os.path.relpath(s1, os.path.dirname(junit)),
          f"junit: file {case.get('file')} not relative to the JUnit file")
    params = {q.get("name"): q.get("value") for q in case.find("properties")}
    check("pi_kp" in params, f"junit: no parameters in the testcase ({list(params)[:5]})")
    events = open(os.path.join(rdir, "fault-torque-sensor-stuck.events.csv")).read()
    for needle in (",step,healthy (torque_sine)", ",inject,torque_sensor_stuck",
                   ",fault,torque_sensor_stuck"):
        check(needle in events, f"events: no '{needle}' in\n{events}")
    for png in ("torque-step-locked.png", "fault-torque-sensor-stuck.png"):
        check(os.path.getsize(os.path.join(rdir, png)) > 10000, f"{png} missing or empty")
    print(f"{len(FAILURES)} failures")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
