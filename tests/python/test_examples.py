"""The examples in examples/python/ run against the SIL and plot what they claim."""

import os
import re
import subprocess
import sys

import pytest

EXAMPLES = os.environ["TJC_EXAMPLES"]
OUT = os.environ["TJC_OUTPUT_DIR"]


def run(name, *args):
    png = os.path.join(OUT, name.replace(".py", ".png"))
    if os.path.exists(png):
        os.remove(png)
    r = subprocess.run([sys.executable, os.path.join(EXAMPLES, name), "--output", OUT, *args],
                       capture_output=True, text=True, check=True, timeout=240)
    with open(png, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    return r.stdout


def test_torque_step_reaches_the_step():
    out = run("torque_step.py", "--step", "2.0")
    final = float(re.search(r"final torque (\S+) Nm", out).group(1))
    assert final == pytest.approx(2.0, abs=0.3)


def test_sine_sweep_gain_is_unity_at_low_frequency_and_falls_off():
    out = run("sine_sweep.py")
    m = re.search(r"gain at \S+ Hz (\S+) dB, at \S+ Hz (\S+) dB", out)
    low, high = float(m.group(1)), float(m.group(2))
    assert abs(low) < 1.0  # the torque loop follows a slow setpoint
    assert high < low - 3.0  # and not a fast one


def test_two_joints_reach_their_targets():
    out = run("two_joints.py")
    q = [float(x) for x in re.search(r"final angles (.+) rad", out).group(1).split(", ")]
    assert q == pytest.approx([0.4, -0.3], abs=0.05)
