#!/usr/bin/env python3
"""Compares the target-SIL's metrics (the 'metric <name> <decimal> <bits>' lines of a QEMU run)
with the host joint_sil's --summary-json for the same configuration.

Tolerances (docs/PERFORMANCE.md, "Target-SIL agreement"): the plant's discretisation matrices
differ from the host's in the last bit (Eigen's SSE2 kernels on the host sum in another order than
the scalar code on the MCU), and the encoder and torque-sensor quantisation turn such a difference
into an occasional one-count difference, after which the two runs are different realisations of
the same experiment. Measured on the host, a 1e-15 rad change of the initial motor angle moves the
RMS errors by up to 2.4e-4 and the peak errors by up to 3.6e-3 (relative). The test allows
--rms-tol for RMS metrics, --peak-tol for peaks, --pos-tol for the position metrics (smooth, not
noise-driven) and exact agreement for fault ticks and saturation; a defect in the target build
(a wrong gain, a wrong conversion) moves them by far more: DOB vs friction compensation is 2x."""
import argparse
import json
import math
import re
import struct
import sys

RMS = {"rms_torque_error_nm", "rms_torque_error_measured_nm", "oscillation_rms_nm"}
PEAK = {"max_torque_error_nm", "oscillation_peak_nm"}
POS = {"rms_position_error_rad", "max_position_error_rad"}
EXACT = {"fault_ticks", "saturation_fraction"}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--target-log", required=True)
    ap.add_argument("--host-json", required=True)
    ap.add_argument("--controller", default="dob")
    ap.add_argument("--rms-tol", type=float, default=0.02)
    ap.add_argument("--peak-tol", type=float, default=0.05)
    ap.add_argument("--pos-tol", type=float, default=1e-3)
    a = ap.parse_args()
    host = json.load(open(a.host_json))["controllers"][a.controller]
    target = {}
    for line in open(a.target_log, errors="replace"):
        m = re.match(r"^metric (\S+) \S+ 0x([0-9a-f]{16})", line.strip())
        if m:
            target[m.group(1)] = struct.unpack(">d", bytes.fromhex(m.group(2)))[0]
    if not target:
        print("FAIL: no metric lines in the target log")
        return 1
    bad = 0
    print(f"{'metric':30s} {'host':>14s} {'target':>14s} {'rel.diff':>10s} {'tol':>8s}")
    for name, hv in host.items():
        if name not in target:
            print(f"FAIL: {name} missing from the target")
            bad += 1
            continue
        tv = target[name]
        if hv is None:
            ok = math.isnan(tv)
            print(f"{name:30s} {'null':>14s} {tv:14.9g} {'':>10s} {'nan':>8s} {'ok' if ok else 'FAIL'}")
            bad += 0 if ok else 1
            continue
        tol = a.rms_tol if name in RMS else a.peak_tol if name in PEAK else a.pos_tol if name in POS else 0.0
        scale = max(abs(hv), 1e-12)
        rel = abs(tv - hv) / scale
        ok = rel <= tol if name not in EXACT else abs(tv - hv) <= 1e-9
        print(f"{name:30s} {hv:14.9g} {tv:14.9g} {rel:10.2e} {tol:8.0e} {'ok' if ok else 'FAIL'}")
        bad += 0 if ok else 1
    print("agreement: " + ("ok" if not bad else f"{bad} metric(s) outside tolerance"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
