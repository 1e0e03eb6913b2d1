"""Parameter backup and restore: Python and jointctl read each other's files, joint_sil's keys
load onto a joint unchanged, and a bad file is refused whole with file:line."""

import os
import re
import subprocess

import pytest

import tjc

JOINTCTL = os.environ["TJC_JOINTCTL"]
JOINT_SIL = os.environ["TJC_JOINT_SIL"]


def jointctl(*args, check=True):
    return subprocess.run([JOINTCTL, "--sil", "1", *args], capture_output=True, text=True,
                          check=check)


def test_round_trip_restores_every_changed_parameter(tmp_path):
    bus = tjc.Bus.sil(nodes=[1])
    j = bus.joint(1)
    j.set("pi_kp", 0.0123)
    j.set("command_timeout_reaction", "hold_position")
    j.set("telemetry_slow_divider", 20)
    j.set("raw_stream", True)
    backup = tmp_path / "joint.toml"
    j.save_config(backup)
    text = backup.read_text()
    assert "torque_kp = 0.0123  # Nm/Nm" in text  # [gains.dob], joint_sil's key, clean number
    assert 'command_timeout_reaction = "hold_position"' in text

    fresh = tjc.Bus.sil(nodes=[1]).joint(1)
    assert fresh.get("pi_kp") != 0.0123
    written = fresh.load_config(backup)
    assert written == text.count(" = ")
    assert fresh.config_toml().split("\n", 2)[2] == text.split("\n", 2)[2]  # all but the header


def test_jointctl_prints_what_python_saves_and_loads_it(tmp_path):
    out = jointctl("params", "--format", "toml").stdout
    py = tjc.Bus.sil(nodes=[1]).joint(1).config_toml()
    body = lambda t: [l for l in t.splitlines() if not l.startswith("#")]  # noqa: E731
    assert body(out) == body(py)
    path = tmp_path / "joint.toml"
    path.write_text(out.replace("torque_ki = 1.036", "torque_ki = 2.5"))
    r = jointctl("load", str(path), "param", "pi_ki")
    assert "loaded" in r.stdout and re.search(r"pi_ki\s+2\.5 1/s", r.stdout)


def test_joint_sil_print_config_keys_load_unchanged(tmp_path):
    tuned = tmp_path / "tuned.toml"
    tuned.write_text("[gains.dob]\ntorque_kp = 0.0151\nposition_kp = 9.5\n"
                     "[safety]\ncommand_timeout_s = 0.08\n")
    printed = subprocess.run([JOINT_SIL, "--config", str(tuned), "--print-config"],
                             capture_output=True, text=True, check=True).stdout
    # The keys a joint's file carries, taken from joint_sil's full configuration.
    board_keys = set()
    section = ""
    for line in tjc.Bus.sil(nodes=[1]).joint(1).config_toml().splitlines():
        if line.startswith("["):
            section = line.strip("[]")
        elif " = " in line and not line.startswith("#"):
            board_keys.add(f"{section}.{line.split(' = ')[0]}")
    shared, section = [], ""
    for line in printed.splitlines():
        if line.startswith("["):
            section = line.strip("[]")
            shared.append(line)
        elif " = " in line and f"{section}.{line.split(' = ')[0]}" in board_keys:
            shared.append(line)
    assert sum(" = " in l for l in shared) >= 20
    path = tmp_path / "from_sil.toml"
    path.write_text("\n".join(shared) + "\n")
    j = tjc.Bus.sil(nodes=[1]).joint(1)
    j.load_config(path)
    assert j.get("pi_kp") == 0.0151
    assert j.get("pd_kp_nm_per_rad") == 9.5
    assert j.get("command_timeout_s") == 0.08
    # The SIL started with that configuration has the same values: nothing was translated.
    sil_joint = tjc.Bus.sil(nodes=[1], config=str(tuned)).joint(1)
    for name in ("pi_kp", "pi_ki", "pd_kp_nm_per_rad", "command_timeout_s", "max_angle_rad"):
        assert j.get(name) == sil_joint.get(name), name


BAD = """[gains.dob]
torque_kp = 0.02
[board]
telemetry_slow_divider = 20
no_such_parameter = 1
[limits]
max_joint_torque_nm = 1e9
[safety]
command_timeout_reaction = "explode"
"""


def test_a_bad_file_is_refused_whole_with_file_and_line(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(BAD)
    j = tjc.Bus.sil(nodes=[1]).joint(1)
    with pytest.raises(tjc.ConfigError) as e:
        j.load_config(path)
    msg = str(e.value)
    assert f"{path}:5: unknown key 'board.no_such_parameter'" in msg
    assert f"{path}:7: limits.max_joint_torque_nm: 1e+09 is outside 0.001..10000 Nm" in msg
    assert f"{path}:9: safety.command_timeout_reaction" in msg
    assert "nothing written" in msg
    assert j.get("pi_kp") == 0.010878 and j.get("telemetry_slow_divider") == 10

    r = jointctl("load", str(path), "param", "pi_kp", check=False)
    assert r.returncode == 8
    assert f"{path}:5:" in r.stderr and "nothing written" in r.stderr
    assert r.stdout == ""  # the param read after it never ran


def test_another_compensations_gains_are_refused(tmp_path):
    path = tmp_path / "friction.toml"
    path.write_text("[gains.friction]\ntorque_kp = 0.02\n")
    with pytest.raises(tjc.ConfigError, match=r":2: unknown key 'gains.friction.torque_kp' "
                                              r"\(a board holds one gain set"):
        tjc.Bus.sil(nodes=[1]).joint(1).load_config(path)
    # With the file selecting that compensation, the same gains load.
    path.write_text('[board]\ncompensation = "friction"\n[gains.friction]\ntorque_kp = 0.02\n')
    j = tjc.Bus.sil(nodes=[1]).joint(1)
    assert j.load_config(path) == 2
    assert j.get("compensation") == "friction" and j.get("pi_kp") == 0.02


def test_store_persists_through_the_joint(tmp_path):
    path = tmp_path / "joint.toml"
    path.write_text("[gains.dob]\ntorque_kp = 0.02\n")
    r = jointctl("load", str(path), "--store", check=False)
    # The in-process SIL has no parameter store: the joint refuses to store, and says so.
    assert r.returncode == 4 and "store_parameters" in r.stderr
