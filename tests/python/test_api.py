"""The tjc API against the in-process SIL: what a script sees."""

import os
import sys
import threading
import time

import numpy as np
import pytest

import tjc


@pytest.fixture
def bus():
    return tjc.Bus.sil(nodes=[1, 2])


def test_discover_finds_every_simulated_joint(bus):
    found = bus.discover()
    assert [n["node"] for n in found] == [1, 2]
    assert all(n["compatible"] and n["spec_hash"] == tjc._core.spec_hash for n in found)


def test_enable_mode_torque_and_disable(bus):
    j = bus.joint(1)
    assert j.state == "disabled"
    j.mode = "torque"
    j.enable()
    assert j.state == "enabled"
    j.hold_torque(2.0, seconds=0.5)
    t = j.telemetry()
    assert t["mode"] == "torque"
    assert t["joint_torque_nm"] == pytest.approx(2.0, abs=0.3)
    j.disable()
    assert j.state == "disabled"


def test_position_mode_moves_the_link():
    # The PD alone leaves a gravity sag of m g lc / Kp: the board's feed-forward removes it.
    bus = tjc.Bus.sil(nodes=[2], config={"controller": {"gravity_feedforward": True}})
    j = bus.joint(2)
    j.mode = "position"
    assert j.mode == "position"
    j.enable()
    j.hold_position(0.3, seconds=3.0)
    assert j.telemetry()["link_angle_rad"] == pytest.approx(0.3, abs=0.05)
    j.disable()


def test_unknown_mode_is_a_value_error(bus):
    with pytest.raises(ValueError, match="'torque', 'position'"):
        bus.joint(1).mode = "velocity"


def test_parameters_by_name_with_units_and_enum_labels(bus):
    j = bus.joint(1)
    assert j.params["pi_kp"] == 0.010878  # the shortest float32 decimal, not 0.0108779...
    assert tjc.parameters["pi_kp"].unit == "Nm/Nm"
    assert j.params["command_timeout_reaction"] == "damp"
    assert j.params["compensation"] == "dob"
    assert j.set("pi_kp", 0.02) == 0.02
    assert j.get("pi_kp") == 0.02
    j.params["limit_fault_reaction"] = "quick_stop"
    assert j.params["limit_fault_reaction"] == "quick_stop"
    assert j.params["raw_stream"] is False


def test_out_of_range_is_a_value_error_naming_the_range(bus):
    j = bus.joint(1)
    with pytest.raises(ValueError, match=r"outside its range 0\.\.100 Nm/Nm"):
        j.set("pi_kp", 1000.0)
    with pytest.raises(ValueError, match="'zero_torque', 'damp', 'hold_position', 'quick_stop'"):
        j.set("command_timeout_reaction", "explode")
    with pytest.raises(ValueError, match="integer"):
        j.set("telemetry_fast_divider", 1.5)
    with pytest.raises(ValueError, match="read-only"):
        j.set("uptime_ms", 0)
    with pytest.raises(KeyError, match="no parameter 'pi_kq'"):
        j.get("pi_kq")
    assert j.get("pi_kp") == 0.010878  # nothing was written


def test_a_joint_enabled_while_enabled_refuses_a_parameter_write(bus):
    j = bus.joint(1)
    j.enable()
    with pytest.raises(tjc.RefusedError):
        j.set("compensation", "friction")
    j.disable()


def test_silence_faults_the_joint_and_the_fault_is_named(bus):
    j = bus.joint(1)
    j.enable()
    bus.sleep(0.2)  # no setpoint for longer than command_timeout_s (0.05 s)
    assert j.state == "fault"
    assert j.faults() == ["command_timeout"]
    with pytest.raises(tjc.FaultError, match="command_timeout") as e:
        j.torque(1.0)
    assert e.value.faults == ["command_timeout"]
    assert isinstance(e.value, tjc.JointError)
    with pytest.raises(tjc.FaultError, match="command_timeout"):
        j.enable()
    j.clear_faults()
    assert j.state == "disabled"
    assert j.faults() == []


def test_over_speed_fault_raises_naming_it(bus):
    j = bus.joint(1)
    j.set("max_link_velocity_rad_s", 0.2)
    j.enable()
    with pytest.raises(tjc.FaultError, match=r"in fault \(over_speed\)") as e:
        j.hold_torque(3.0, seconds=1.0)
    assert e.value.faults == ["over_speed"]


def test_with_block_disables_at_the_end(bus):
    with bus.joint(1) as j:
        j.enable()
        j.hold_torque(1.0, seconds=0.05)
        assert j.state == "enabled"
    assert j.state == "disabled"


def test_with_block_disables_when_it_raises(bus):
    j = bus.joint(2)
    with pytest.raises(ZeroDivisionError):
        with j:
            j.enable()
            j.hold_torque(1.0, seconds=0.05)
            _ = 1 / 0
    assert j.state == "disabled"


def test_exit_handler_disables_what_the_script_enabled(bus):
    bus.joint(1).enable()
    bus.joint(2).enable()
    tjc._disable_at_exit()  # what atexit runs
    assert bus.joint(1).state == "disabled" and bus.joint(2).state == "disabled"


def test_stream_collects_numpy_arrays_without_loss():
    bus = tjc.Bus.sil(nodes=[1, 2, 3])
    with bus.stream() as s:
        bus.sleep(0.5)
    assert s.lost == 0
    assert len(s) == 1500
    assert isinstance(s.data["joint_torque_nm"], np.ndarray)
    for n in (1, 2, 3):
        t = s.data["time_s"][s.data["node"] == n]
        # One per tick; the first frames of the three joints queue behind each other.
        assert np.allclose(np.diff(t), 1e-3, atol=2e-4)


def test_joint_stream_keeps_that_joints_samples(bus):
    j = bus.joint(2)
    with j.stream() as s:
        bus.sleep(0.1)
    assert len(s) == 100 and set(s.data["node"]) == {2}


def test_dataframe_where_pandas_is_installed(bus):
    pd = pytest.importorskip("pandas")
    with bus.stream() as s:
        bus.sleep(0.01)
    assert isinstance(s.dataframe(), pd.DataFrame)


def test_record_writes_a_candump_log(bus, tmp_path):
    path = tmp_path / "run.log"
    with bus.record(path) as r:
        bus.joint(1).enable()
        bus.sleep(0.02)
    lines = path.read_text().splitlines()
    assert r.frames == len(lines) > 20
    assert all(line.startswith("(") and " sil " in line for line in lines)
    assert any(line.endswith(" T") for line in lines)  # sent frames are marked
    assert any(line.endswith(" R") for line in lines)


def test_latency_echo_round_trip(bus):
    st = bus.joint(1).latency(count=50, interval_s=0.002)
    assert st["sent"] == st["received"] == 50
    assert 0 < st["min_us"] <= st["median_us"] <= st["max_us"] < 5000


def test_echo_is_one_exchange_timed_as_latency_times_it(bus):
    j = bus.joint(1)
    single = [j.echo() for _ in range(20)]
    series = j.latency(count=20, interval_s=0.0)  # the same exchanges, back to back, in C++
    assert all(0 < rtt < 5000 for rtt in single)
    assert sorted(single)[10] == series["median_us"]


def test_echo_without_an_answer_raises_a_timeout(bus):
    with pytest.raises(tjc.JointTimeoutError, match="node 9"):
        bus.joint(9).echo()


def test_waits_release_the_gil():
    bus = tjc.Bus.sil(nodes=list(range(1, 7)))
    done = threading.Event()
    counted = []

    def wait():
        bus.sleep(30.0)
        done.set()

    t = threading.Thread(target=wait)
    t.start()
    n = 0
    while not done.is_set():
        n += 1
    t.join()
    counted.append(n)
    assert counted[0] > 1000  # the main thread ran while the other waited in C++


def test_a_call_waiting_for_a_busy_bus_lets_other_threads_run():
    # SIL exchanges keep the GIL, but not one that waits for another thread's hold on the bus.
    bus = tjc.Bus.sil(nodes=list(range(1, 7)))
    j = bus.joint(1)
    stop = threading.Event()
    ran = []  # when the counter ran

    def counter():
        n = 0
        while not stop.is_set():
            n += 1
            if n % 1000 == 0:
                ran.append(time.monotonic())

    sleeper = threading.Thread(target=bus.sleep, args=(60.0,))
    sleeper.start()
    time.sleep(0.1)  # the sleeper is in its wait (60 s of six joints take ~0.5 s or more)
    c = threading.Thread(target=counter)
    c.start()
    time.sleep(0.01)
    t0 = time.monotonic()
    j.echo()  # waits for the sleeper's bus.sleep to end
    t1 = time.monotonic()
    stop.set()
    c.join()
    sleeper.join()
    during = [t for t in ran if t0 < t < t1]
    assert t1 - t0 > 0.2  # the echo waited for the sleep
    # The counter ran through the wait, not only in the switch interval (5 ms) after the echo
    # came back (when a thread holding the GIL waits, the others stop).
    assert during and during[-1] - during[0] > 0.5 * (t1 - t0)


def test_joint_calls_hold_their_bus():
    core = tjc._core.Bus.sil([1], [])
    refs = sys.getrefcount(core)
    calls = core.joint_calls(1)
    assert sys.getrefcount(core) == refs + 1
    assert 0 < calls.echo() < 5000
    del calls
    assert sys.getrefcount(core) == refs
    with pytest.raises(ValueError, match="outside 1..63"):
        core.joint_calls(64)
    with pytest.raises(TypeError):
        tjc._core.JointCalls()


def test_setpoints_refuse_what_is_not_a_finite_number(bus):
    j = bus.joint(1)
    j.enable()
    with pytest.raises(TypeError):
        j.torque("1.0")
    with pytest.raises(ValueError, match="not a finite number"):
        j.torque(float("nan"))
    with pytest.raises(ValueError, match="finite numbers"):
        j.position(float("inf"))
    j.torque(1)  # an int is a number
    assert j.state == "enabled"


def test_sil_configuration_and_plant_overrides():
    bus = tjc.Bus.sil(nodes=[1], config={"gains": {"dob": {"torque_kp": 0.02}}},
                      plant={"link_locked": True})
    assert bus.joint(1).params["pi_kp"] == 0.02
    with pytest.raises(tjc.ConfigError, match=r"<plant>:\d+: .*no_such_key"):
        tjc.Bus.sil(nodes=[1], plant={"no_such_key": 1.0})
    with pytest.raises(ValueError, match="outside 1..63"):
        tjc.Bus.sil(nodes=[0])


def test_scenario_run_matches_joint_sil(tmp_path):
    import json
    import subprocess

    r = tjc.run_scenario("torque-step", compensation="dob", duration_s=1.0)
    assert len(r.data["time_s"]) == 1000
    summary = tmp_path / "summary.json"
    subprocess.run([os.environ["TJC_JOINT_SIL"], "--scenario", "torque-step", "--duration", "1",
                    "--quiet", "--summary-json", str(summary)], check=True)
    sil = json.loads(summary.read_text())["controllers"]["dob"]
    # The same deterministic run: joint_sil's JSON (9 significant digits) has the same metrics.
    for name, value in sil.items():
        if value is None:
            assert np.isnan(r.metrics[name]), name
        else:
            assert r.metrics[name] == pytest.approx(value, rel=1e-8, abs=1e-12), name
    assert r.metrics["rise_time_s"] > 0
    with pytest.raises(ValueError, match="one of paper"):
        tjc.run_scenario("nope")


def test_help_reads_well():
    assert "Enable the drive" in tjc.Joint.enable.__doc__
    assert "ValueError" in tjc.Joint.set.__doc__
    assert tjc.FaultError.__module__ == "tjc"
