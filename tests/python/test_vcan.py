"""The tjc package over the Linux CAN stack: vcan0 in the test VM (vm_python.sh), node 1 being
`joint_sil --can vcan0 --node 1`. The host's python3 and this build's tjc module, in a chroot
over the host's read-only folders (cmake/VmTest.cmake HOST_FS). Short: the guest is emulated
(TCG) and runs joint_sil beside Python on one CPU; the API itself is tested against the SIL in
test_api.py."""

import os

import pytest

import tjc

IFACE = os.environ["TJC_VCAN"]  # set by vm_python.sh only: this file runs in the VM


@pytest.fixture(scope="module")
def bus():
    return tjc.Bus.socketcan(IFACE)


def test_tjc_is_this_builds():
    assert tjc.__file__.startswith(os.environ["PYTHONPATH"] + "/"), tjc.__file__


def test_the_bus_is_the_kernels(bus):
    assert bus.iface == IFACE
    assert not bus.is_sil


def test_discover_finds_joint_sil(bus):
    found = bus.discover(window_s=1.0)
    assert [n["node"] for n in found] == [1]
    assert found[0]["compatible"] and found[0]["spec_hash"] == tjc._core.spec_hash


def test_parameters_by_name_and_range_checked(bus):
    j = bus.joint(1)
    assert j.params["command_timeout_s"] == 5.0  # vm_joint.toml, not the 0.05 s default
    assert j.params["compensation"] == "dob"
    with pytest.raises(ValueError, match=r"outside its range 0\.\.100 Nm/Nm"):
        j.set("pi_kp", 1000.0)


def test_with_block_enables_then_disables(bus):
    with bus.joint(1) as j:
        j.mode = "torque"
        j.enable()
        assert j.state == "enabled"
        j.hold_torque(1.0, seconds=0.5)
        t = j.telemetry()
        assert t["mode"] == "torque" and t["state"] == "enabled"
    assert bus.joint(1).state == "disabled"
