#!/usr/bin/env python3
"""Every host tool against hostile command lines (issue 19, ctest label `cli`).

NaN, inf, huge and negative numbers; outputs that cannot be written (/dev/full, /proc/...,
a directory, a missing folder); an output that is the input (also under another spelling);
quotes and $(...) in paths; FIFOs, directories and /dev/zero as configuration files or logs;
standard output on /dev/full; Ctrl-C inside a long gap of `can_replay play`.

For every case: no crash (no signal), done within a time bound, a non-zero exit whose message
names the option or the file, and the inputs unchanged (SHA-256 before and after). Cases that
must succeed (a plot path with quotes) check that nothing was injected instead.

  hostile_cli.py --bin-dir DIR [--bin-dir DIR...] --scenario SCENARIO.toml --config CONFIG.toml
                 [--work DIR] [-k SUBSTRING] [-v]

The tools are looked up by name in the --bin-dir folders (a build's tools/<name>/ folders, or
one folder holding them all, e.g. to run this against another build). Exit 0 when every case
passed; the last line is "N passed, N failed".
"""
import argparse
import hashlib
import os
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import types

TIMEOUT_S = 30  # generous for a loaded 2-core machine: the cases themselves take < 1 s
MEMORY_LIMIT = 4 << 30  # address space per tool: a runaway read fails, not the machine
SANITIZED = False  # --sanitized: the tools are built with ASan (limit_memory)


def sha256(path):
    if not os.path.isfile(path):
        return None
    h = hashlib.sha256()
    with open(path, "rb") as f:
        h.update(f.read())
    return h.hexdigest()


def limit_memory():
    # AddressSanitizer reserves terabytes of shadow address space at start, so under it the
    # bound is its own RSS limit (set in the environment by main) rather than RLIMIT_AS.
    if not SANITIZED:
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


class Case:
    def __init__(self, name, tool, args, needle=None, expect="fail", inputs=(), absent=(),
                 present=(), stdout_path=None, ok_codes=(0,), fail_codes=None, needs=None):
        self.name, self.tool, self.args = name, tool, list(args)
        self.needle = needle  # must appear in stdout+stderr (the option or the file)
        self.expect = expect  # "fail": non-zero exit; "ok": an exit in ok_codes
        self.inputs = list(inputs)  # unchanged afterwards
        self.absent = list(absent)  # must not exist afterwards (injected commands)
        self.present = list(present)  # must exist afterwards (the literal output path)
        self.stdout_path = stdout_path
        self.ok_codes = ok_codes
        self.fail_codes = fail_codes  # with expect "fail": the exit status must be one of these
        self.needs = needs  # another tool that must be built (canif: SocketCAN support)


def run_case(case, tools, work, verbose):
    exe = tools.get(case.tool)
    if exe is None or (case.needs and case.needs not in tools):
        return None  # tool not built (canif without SocketCAN)
    before = {p: sha256(p) for p in case.inputs}
    for p in case.absent + case.present:
        if os.path.lexists(p):
            os.remove(p)
    out = open(case.stdout_path, "wb") if case.stdout_path else subprocess.PIPE
    start = time.monotonic()
    problems = []
    try:
        r = subprocess.run([exe] + case.args, stdout=out, stderr=subprocess.PIPE,
                           stdin=subprocess.DEVNULL, timeout=TIMEOUT_S, preexec_fn=limit_memory,
                           cwd=work)
        rc = r.returncode
        text = (r.stdout or b"").decode(errors="replace") + r.stderr.decode(errors="replace")
    except subprocess.TimeoutExpired:
        rc, text = None, ""
        problems.append(f"still running after {TIMEOUT_S} s (killed)")
    finally:
        if case.stdout_path:
            out.close()
    elapsed = time.monotonic() - start
    if rc is not None:
        if rc < 0:
            problems.append(f"crashed with signal {-rc}")
        elif case.expect == "fail" and rc == 0:
            problems.append("exit status 0 (silent failure)")
        elif case.expect == "fail" and case.fail_codes and rc not in case.fail_codes:
            problems.append(f"exit status {rc}, wanted one of {case.fail_codes}")
        elif case.expect == "ok" and rc not in case.ok_codes:
            problems.append(f"exit status {rc}, wanted one of {case.ok_codes}")
        if case.needle and case.needle not in text:
            problems.append(f"the message does not name '{case.needle}'")
    for p, h in before.items():
        if sha256(p) != h:
            problems.append(f"input {p} was modified")
    for p in case.absent:
        if os.path.lexists(p):
            problems.append(f"{p} exists: a command was injected")
    for p in case.present:
        if not os.path.exists(p):
            problems.append(f"{p} was not written (the path was not taken literally)")
    status = "ok" if not problems else "FAIL"
    print(f"{status:4} {case.name} (rc {rc}, {elapsed:.2f} s)")
    if problems or verbose:
        print(f"     $ {case.tool} {' '.join(case.args)}")
        for p in problems:
            print(f"     - {p}")
        for line in text.strip().splitlines()[:6]:
            print(f"     | {line}")
    return not problems


def wait_until_sleeping_with_handler(pid, signum, timeout_s):
    """True once `pid` catches `signum` (SigCgt in /proc) and is asleep (state S)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            with open(f"/proc/{pid}/status") as f:
                fields = dict(l.split(":", 1) for l in f if ":" in l)
            caught = int(fields["SigCgt"].strip(), 16) & (1 << (signum - 1))
            if caught and fields["State"].strip().startswith("S"):
                time.sleep(0.2)  # asleep after the handler: the first frame went out before
                return True
        except (OSError, KeyError, ValueError):
            return False
        time.sleep(0.02)
    return False


def play_interrupt_case(tools, work, verbose):
    """SIGINT inside a 1000 s gap stops `can_replay play` at once, sending nothing more."""
    exe = tools.get("can_replay")
    log = os.path.join(work, "gap.log")
    with open(log, "w") as f:
        f.write("(1000.000000) can0 181#0102 R\n(2000.000000) can0 182#0304 R\n")
    p = subprocess.Popen([exe, "play", log, "--dry-run"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, preexec_fn=limit_memory)
    problems = []
    # The first frame is out and the second waits 1000 s once play has its SIGINT handler and
    # sleeps; a fixed delay is not enough on a loaded machine (ASan start-up can take seconds).
    if not wait_until_sleeping_with_handler(p.pid, signal.SIGINT, timeout_s=60):
        problems.append("never caught SIGINT and slept within 60 s")
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    try:
        out, err = p.communicate(timeout=5)
        elapsed = time.monotonic() - sent
        # The bound here is loose (a loaded machine); bench/tool_limits.sh measures the latency.
        if elapsed > 2.0:
            problems.append(f"stopped {elapsed:.2f} s after SIGINT")
        frames = [l for l in out.decode().splitlines() if l.startswith("(")]
        if len(frames) != 1:
            problems.append(f"{len(frames)} frames sent, wanted only the first: {frames}")
        if "interrupted" not in err.decode():
            problems.append("no '(interrupted)' in the summary")
        rc = p.returncode
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        rc = None
        problems.append("still waiting 5 s after SIGINT (the gap is 1000 s)")
    status = "ok" if not problems else "FAIL"
    print(f"{status:4} can_replay.play_sigint_in_a_gap (rc {rc})")
    for q in problems:
        print(f"     - {q}")
    return not problems


def numbers(c, prefix, tool, base, option, values, needle=None):
    """A case per value of a number option: each must be refused, naming the option."""
    for v in values:
        tag = {"nan": "nan", "inf": "inf", "-inf": "minus_inf"}.get(v, v.replace("-", "minus_"))
        c.append(Case(f"{prefix}.{option.strip('-')}_{tag}", tool, base + [option, v],
                      needle or option))


BAD = ["nan", "inf", "-1", "1e300"]


def paths(work):
    """The scratch files the cases use (main() creates them in `work`)."""
    return types.SimpleNamespace(
        work=work, d=os.path.join(work, "a_directory"), fifo=os.path.join(work, "a_fifo"),
        missing=os.path.join(work, "no_such_folder", "out.csv"),
        cfg=os.path.join(work, "config.toml"), log=os.path.join(work, "session.log"),
        raw=os.path.join(work, "raw.log"), sc=os.path.join(work, "scenario.toml"),
        injected=os.path.join(work, "INJECTED"),
        # The tools run in `work`, so an injected `touch INJECTED` would create `injected`.
        quoted=os.path.join(work, "b'$(touch INJECTED)'"),
        dollar_dir=os.path.join(work, "r$(touch INJECTED)"),
        short_store=os.path.join(work, "short_store.bin"))

def joint_sil_cases(p):
    """joint_sil: numbers, outputs, configurations and parameter stores."""
    work, d, fifo, missing = p.work, p.d, p.fifo, p.missing
    cfg, injected, quoted, short_store = p.cfg, p.injected, p.quoted, p.short_store
    c = []
    js = ["--quiet", "--duration", "0.05"]
    numbers(c, "joint_sil", "joint_sil", ["--quiet"], "--duration", BAD + ["-inf"])
    numbers(c, "joint_sil", "joint_sil", js, "--seed", ["-3", "1e30"])
    for name, path in [("dev_full", "/dev/full"), ("proc", "/proc/x.csv"), ("directory", d),
                       ("missing_folder", missing)]:
        c.append(Case(f"joint_sil.csv_{name}", "joint_sil", js + ["--csv", path], path))
        c.append(Case(f"joint_sil.summary_{name}", "joint_sil", js + ["--summary-json", path],
                      path))
    c.append(Case("joint_sil.summary_nonexistent", "joint_sil",
                  js + ["--summary-json", "/nonexistent/m.json"], "/nonexistent/m.json"))
    for name, path in [("directory", d), ("dev_zero", "/dev/zero"), ("fifo", fifo)]:
        c.append(Case(f"joint_sil.config_{name}", "joint_sil", js + ["--config", path], path))
    c.append(Case("joint_sil.csv_is_the_config", "joint_sil", js + ["--config", cfg, "--csv", cfg],
                  cfg, inputs=[cfg]))
    c.append(Case("joint_sil.summary_is_the_config", "joint_sil",
                  js + ["--config", cfg, "--summary-json", os.path.join(work, ".", "config.toml")],
                  "config.toml", inputs=[cfg]))
    c.append(Case("joint_sil.plot_path_with_quotes", "joint_sil", js + ["--plot", quoted + ".png"],
                  expect="ok", absent=[injected], present=[quoted + ".png"]))
    c.append(Case("joint_sil.stdout_dev_full", "joint_sil", ["--duration", "0.05"],
                  "standard output", stdout_path="/dev/full"))
    # A parameter store that is no flash image: refused as an input (8) before any socket opens,
    # so no CAN interface is needed (but joint_sil must be built with SocketCAN: canif is then).
    for name, path in [("directory", d), ("dev_zero", "/dev/zero"), ("fifo", fifo),
                       ("wrong_size", short_store)]:
        c.append(Case(f"joint_sil.param_store_{name}", "joint_sil",
                      js + ["--can", "vcan_none", "--node", "1", "--param-store", path], path,
                      inputs=[short_store], fail_codes=(8,), needs="canif"))
    return c


def jointctl_cases(p):
    """jointctl on simulated joints: numbers, outputs and configurations."""
    work, d, fifo, missing = p.work, p.d, p.fifo, p.missing
    cfg = p.cfg
    c = []
    sil = ["--sil", "1"]
    numbers(c, "jointctl", "jointctl", sil + ["record", "-o", os.path.join(work, "r.log")], "-d",
            BAD, "duration")
    numbers(c, "jointctl", "jointctl", sil + ["stream", "-o", os.path.join(work, "t.csv")],
            "--duration", ["nan", "inf"])
    numbers(c, "jointctl", "jointctl", sil + ["mode", "torque", "enable", "torque", "1"], "--hold",
            BAD)
    numbers(c, "jointctl", "jointctl", sil + ["torque", "1", "--hold", "0.05"], "--rate",
            ["nan", "inf", "-5", "1e300"])
    numbers(c, "jointctl", "jointctl", sil + ["position", "0.1", "--hold", "0.05"], "--rate",
            ["nan"])
    numbers(c, "jointctl", "jointctl", sil + ["position", "0.1"], "--velocity", ["nan", "inf"])
    numbers(c, "jointctl", "jointctl", sil + ["list"], "--timeout", ["nan", "inf", "-1"])
    numbers(c, "jointctl", "jointctl", sil + ["latency", "-c", "3"], "--interval", ["nan", "-1"])
    numbers(c, "jointctl.dashboard", "jointctl", sil + ["dashboard"], "--port",
            ["nan", "-1", "70000", "1e300"])
    c.append(Case("jointctl.torque_value_nan", "jointctl", sil + ["torque", "nan"], "torque_nm"))
    c.append(Case("jointctl.torque_value_inf", "jointctl", sil + ["torque", "--", "-inf"],
                  "torque_nm"))
    for name, path in [("dev_full", "/dev/full"), ("proc", "/proc/x.csv"), ("directory", d),
                       ("missing_folder", missing)]:
        c.append(Case(f"jointctl.stream_{name}", "jointctl",
                      sil + ["enable", "stream", "-d", "0.05", "-o", path], path))
        c.append(Case(f"jointctl.telemetry_{name}", "jointctl",
                      sil + ["--telemetry", path, "enable", "stream", "-d", "0.05", "-o",
                             "/dev/null"], path))
        c.append(Case(f"jointctl.record_{name}", "jointctl",
                      sil + ["record", "-d", "0.05", "-o", path], path))
        c.append(Case(f"jointctl.run_record_{name}", "jointctl",
                      sil + ["--record", path, "enable"], path))
    for name, path in [("directory", d), ("dev_zero", "/dev/zero"), ("fifo", fifo)]:
        c.append(Case(f"jointctl.sil_config_{name}", "jointctl",
                      sil + ["--sil-config", path, "list"], path))
    c.append(Case("jointctl.record_is_the_config", "jointctl",
                  sil + ["--sil-config", cfg, "--record", cfg, "list"], cfg, inputs=[cfg]))
    c.append(Case("jointctl.stream_is_the_config", "jointctl",
                  sil + ["--sil-config", cfg, "stream", "-d", "0.05", "-o", cfg], cfg,
                  inputs=[cfg]))
    c.append(Case("jointctl.stdout_dev_full", "jointctl", sil + ["list"], "standard output",
                  stdout_path="/dev/full"))
    return c


def can_replay_cases(p):
    """can_replay: outputs that are inputs, unreadable logs, numbers."""
    work, d, fifo, missing = p.work, p.d, p.fifo, p.missing
    cfg, log, raw, injected = p.cfg, p.log, p.raw, p.injected
    quoted = p.quoted
    c = []
    c.append(Case("can_replay.decode_output_is_the_input", "can_replay",
                  ["decode", log, "-o", log], log, inputs=[log]))
    c.append(Case("can_replay.decode_output_is_the_input_spelled_otherwise", "can_replay",
                  ["decode", log, "-o", os.path.join(work, ".", "session.log"), "--format", "csv"],
                  "session.log", inputs=[log]))
    for name, path in [("dev_full", "/dev/full"), ("proc", "/proc/x.csv"), ("directory", d),
                       ("missing_folder", missing)]:
        c.append(Case(f"can_replay.decode_output_{name}", "can_replay",
                      ["decode", log, "-q", "-o", path], path, inputs=[log]))
        c.append(Case(f"can_replay.synth_output_{name}", "can_replay",
                      ["synth", "--frames", "100", "-o", path], path))
        c.append(Case(f"can_replay.firmware_report_{name}", "can_replay",
                      ["firmware", raw, "-q", "--report", path], path, inputs=[raw]))
    for name, path in [("directory", d), ("dev_zero", "/dev/zero")]:
        c.append(Case(f"can_replay.decode_log_{name}", "can_replay", ["decode", path, "-q"], path))
        c.append(Case(f"can_replay.play_log_{name}", "can_replay", ["play", path, "--dry-run"],
                      path))
    for name, path in [("directory", d), ("dev_zero", "/dev/zero"), ("fifo", fifo)]:
        c.append(Case(f"can_replay.firmware_config_{name}", "can_replay",
                      ["firmware", raw, "-q", "--config", path], path, inputs=[raw]))
    c.append(Case("can_replay.firmware_report_is_the_log", "can_replay",
                  ["firmware", raw, "-q", "--report", raw], raw, inputs=[raw]))
    c.append(Case("can_replay.firmware_report_is_the_config", "can_replay",
                  ["firmware", raw, "-q", "--config", cfg, "--report", cfg], cfg,
                  inputs=[raw, cfg]))
    c.append(Case("can_replay.firmware_plot_path_with_quotes", "can_replay",
                  ["firmware", raw, "-q", "--plot", quoted + "-fw.png"], expect="ok",
                  ok_codes=(0, 1), inputs=[raw], absent=[injected], present=[quoted + "-fw.png"]))
    numbers(c, "can_replay", "can_replay", ["decode", log, "-q", "-o", "/dev/null"], "--from",
            ["nan", "inf", "-1"])
    numbers(c, "can_replay", "can_replay", ["decode", log, "-q", "-o", "/dev/null"], "--to",
            ["nan", "-inf"])
    numbers(c, "can_replay", "can_replay", ["decode", log, "-q", "-o", "/dev/null"],
            "--show-errors", ["-1", "nan"])
    numbers(c, "can_replay", "can_replay", ["play", log, "--dry-run"], "--speed",
            ["nan", "inf", "-1", "0", "1e300"])
    numbers(c, "can_replay", "can_replay", ["firmware", raw, "-q"], "--tolerance",
            ["nan", "inf", "-1"])
    numbers(c, "can_replay", "can_replay", ["synth", "-o", os.path.join(work, "synth.log")],
            "--frames", ["-1", "1e30", "nan"])
    c.append(Case("can_replay.decode_stdout_dev_full", "can_replay", ["decode", log, "-q"],
                  "standard output", stdout_path="/dev/full", inputs=[log]))
    c.append(Case("can_replay.play_stdout_dev_full", "can_replay",
                  ["play", log, "--dry-run", "--speed", "1000"], "standard output",
                  stdout_path="/dev/full", inputs=[log]))
    return c


def hil_bench_cases(p):
    """hil_bench: outputs, scenarios and configurations."""
    d, fifo, missing, cfg = p.d, p.fifo, p.missing, p.cfg
    sc, injected, dollar_dir = p.sc, p.injected, p.dollar_dir
    c = []
    hb = ["--quiet"]
    for name, path in [("dev_full", "/dev/full"), ("proc", "/proc/x.xml"), ("directory", d),
                       ("missing_folder", missing)]:
        c.append(Case(f"hil_bench.junit_{name}", "hil_bench", hb + ["--junit", path, sc], path,
                      inputs=[sc]))
        c.append(Case(f"hil_bench.log_{name}", "hil_bench", hb + ["--log", path, sc], path,
                      inputs=[sc]))
    c.append(Case("hil_bench.report_folder_is_a_file", "hil_bench",
                  hb + ["--report", "/dev/full", sc], "/dev/full", inputs=[sc]))
    c.append(Case("hil_bench.junit_is_the_scenario", "hil_bench", hb + ["--junit", sc, sc], sc,
                  inputs=[sc]))
    c.append(Case("hil_bench.log_is_the_config", "hil_bench",
                  hb + ["--sil-config", cfg, "--log", cfg, sc], cfg, inputs=[sc, cfg]))
    for name, path in [("directory", d), ("dev_zero", "/dev/zero"), ("fifo", fifo)]:
        c.append(Case(f"hil_bench.scenario_{name}", "hil_bench", hb + [path], path))
        c.append(Case(f"hil_bench.sil_config_{name}", "hil_bench", hb + ["--sil-config", path, sc],
                      path, inputs=[sc]))
    numbers(c, "hil_bench", "hil_bench", hb + [sc], "--node", ["nan", "-1", "1e30"])
    c.append(Case("hil_bench.report_folder_with_dollar", "hil_bench",
                  hb + ["--report", dollar_dir, sc], expect="ok", inputs=[sc], absent=[injected],
                  present=[os.path.join(dollar_dir, "report.md")]))
    return c


def busload_cases(p):
    """busload: numbers and standard output."""
    c = []
    numbers(c, "busload", "busload", [], "--bitrate", BAD + ["-inf"])
    numbers(c, "busload", "busload", ["--fd"], "--data-bitrate", ["nan", "inf", "-1"])
    numbers(c, "busload", "busload", [], "--joints", ["-1", "0", "1e30", "nan"])
    c.append(Case("busload.rate_nan", "busload", ["--rate", "telemetry_fast=nan"],
                  "telemetry_fast=nan"))
    c.append(Case("busload.rate_inf", "busload", ["--rate", "telemetry_fast=inf"],
                  "telemetry_fast=inf"))
    c.append(Case("busload.stdout_dev_full", "busload", ["--json"], "standard output",
                  stdout_path="/dev/full"))
    return c


def canif_cases(p):
    """canif: numbers are checked before the interface is looked at."""
    c = []
    numbers(c, "canif", "canif", ["tjc-no-such-can", "--bitrate", "500000"], "--sample-point",
            ["nan", "inf", "-1", "2"])
    numbers(c, "canif", "canif", ["tjc-no-such-can"], "--bitrate", ["nan", "-1", "1e30"])
    numbers(c, "canif", "canif", ["tjc-no-such-can"], "--restart-ms", ["nan", "-1", "1e30"])
    return c


def cases(work):
    p = paths(work)
    tools = (joint_sil_cases, jointctl_cases, can_replay_cases, hil_bench_cases, busload_cases,
             canif_cases)
    return [case for f in tools for case in f(p)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin-dir", action="append", required=True)
    ap.add_argument("--scenario", required=True, help="a short hil_bench scenario (copied)")
    ap.add_argument("--config", required=True, help="a valid joint_sil configuration (copied)")
    ap.add_argument("--work", help="scratch folder (default: a new temporary one)")
    ap.add_argument("-k", help="only cases whose name contains this")
    ap.add_argument("-v", action="store_true", help="show every case's command and output")
    ap.add_argument("--sanitized", action="store_true",
                    help="the tools are built with AddressSanitizer: bound their memory by its "
                         "hard_rss_limit_mb instead of the address-space limit")
    a = ap.parse_args()
    if a.sanitized:
        global SANITIZED
        SANITIZED = True
        options = os.environ.get("ASAN_OPTIONS", "")
        os.environ["ASAN_OPTIONS"] = (options + ":" if options else "") + \
            f"hard_rss_limit_mb={MEMORY_LIMIT >> 20}"

    tools = {}
    for name in ["joint_sil", "jointctl", "can_replay", "hil_bench", "busload", "canif"]:
        for d in a.bin_dir:
            for p in (os.path.join(d, name), os.path.join(d, name, name)):
                if os.path.isfile(p) and os.access(p, os.X_OK):
                    tools.setdefault(name, os.path.abspath(p))
    for name in ["joint_sil", "jointctl", "can_replay", "hil_bench", "busload"]:
        if name not in tools:
            print(f"hostile_cli: {name} not found in {a.bin_dir}")
            return 2

    work = a.work or tempfile.mkdtemp(prefix="tjc-hostile-")
    os.makedirs(work, exist_ok=True)
    os.makedirs(os.path.join(work, "a_directory"), exist_ok=True)
    fifo = os.path.join(work, "a_fifo")
    if not os.path.exists(fifo):
        os.mkfifo(fifo)
    with open(os.path.join(work, "short_store.bin"), "wb") as f:
        f.write(bytes(100))  # not the 32 KiB of two 16 KiB sectors
    shutil.copy(a.config, os.path.join(work, "config.toml"))
    shutil.copy(a.scenario, os.path.join(work, "scenario.toml"))
    cr = tools["can_replay"]
    subprocess.run([cr, "synth", "-o", os.path.join(work, "session.log"), "--frames", "400"],
                   check=True, stderr=subprocess.DEVNULL)
    subprocess.run([cr, "synth", "--fd", "-o", os.path.join(work, "raw.log"), "--frames", "3000"],
                   check=True, stderr=subprocess.DEVNULL)

    # Pristine copies: a tool that destroyed an input must not change the cases after it.
    pristine = os.path.join(work, "pristine")
    os.makedirs(pristine, exist_ok=True)
    inputs = ["config.toml", "scenario.toml", "session.log", "raw.log"]
    for f in inputs:
        shutil.copy(os.path.join(work, f), pristine)

    passed = failed = 0
    for case in cases(work):
        if a.k and a.k not in case.name:
            continue
        for f in inputs:
            shutil.copy(os.path.join(pristine, f), work)
        r = run_case(case, tools, work, a.v)
        if r is None:
            continue
        passed, failed = (passed + 1, failed) if r else (passed, failed + 1)
    if not a.k or a.k in "can_replay.play_sigint_in_a_gap":
        if play_interrupt_case(tools, work, a.v):
            passed += 1
        else:
            failed += 1
    if not a.work:
        shutil.rmtree(work, ignore_errors=True)
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
