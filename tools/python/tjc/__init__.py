"""tjc: torque-controlled joints from Python, over CAN or in the simulator.

The package wraps the project's C++ host library (tools/joint_client) and its SIL; it is not a
second implementation of the protocol. A first session, without hardware::

    import tjc
    bus = tjc.Bus.sil(nodes=[1])
    print(bus.discover())
    with bus.joint(1) as j:          # disabled again when the block ends or raises
        j.mode = "torque"
        j.enable()
        with j.stream() as s:        # telemetry into NumPy arrays
            j.hold_torque(2.0, seconds=0.5)
        print(s.data["joint_torque_nm"][-1])

On a bus: ``tjc.Bus.socketcan("can0")``. Errors are exceptions: ``FaultError`` (naming the
faults), ``JointTimeoutError``, ``RefusedError``, ``TransportError``, ``MismatchError``, all
``JointError``; a value outside a parameter's range is a ``ValueError`` naming the range.

Safety: a joint the script leaves enabled is disabled at interpreter exit, and one whose script
dies without that stops at the joint's own command timeout (command_timeout_s, 50 ms by default:
the joint faults with command_timeout and runs its reaction).
"""

from __future__ import annotations

import atexit
import os
import weakref
from typing import Any, Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _core
from ._core import (
    ConfigError,
    FaultError,
    JointError,
    JointTimeoutError,
    MismatchError,
    RefusedError,
    TransportError,
)

__all__ = [
    "Bus",
    "Joint",
    "Stream",
    "ScenarioResult",
    "Parameter",
    "parameters",
    "run_scenario",
    "scenarios",
    "JointError",
    "FaultError",
    "JointTimeoutError",
    "RefusedError",
    "TransportError",
    "MismatchError",
    "ConfigError",
]

#: A SIL configuration: None (the defaults), a path to a joint_sil TOML file, TOML text, or a
#: mapping {section: {key: value}} in joint_sil's sections (tools/joint_sil/configs/default.toml).
SilConfig = Union[None, str, os.PathLike, Mapping[str, Any]]


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    raise TypeError(f"cannot write {v!r} into a TOML configuration")


def _toml_of(mapping: Mapping[str, Any], prefix: str = "") -> str:
    lines: List[str] = []
    tables: List[Tuple[str, Mapping[str, Any]]] = []
    for key, value in mapping.items():
        if isinstance(value, Mapping):
            tables.append((f"{prefix}{key}", value))
        else:
            lines.append(f"{key} = {_toml_value(value)}")
    out = "\n".join(lines) + ("\n" if lines else "")
    for name, table in tables:
        out += f"\n[{name}]\n" + _toml_of(table, name + ".")
    return out


def _layers(config: SilConfig, plant: Optional[Mapping[str, Any]]) -> List[Tuple[str, str]]:
    """(TOML text, name) pairs layered over the SIL's defaults."""
    layers: List[Tuple[str, str]] = []
    if config is None:
        pass
    elif isinstance(config, Mapping):
        layers.append((_toml_of(config), "<config>"))
    elif isinstance(config, os.PathLike) or (isinstance(config, str) and "\n" not in config
                                             and "=" not in config):
        path = os.fspath(config)
        with open(path, encoding="utf-8") as f:
            layers.append((f.read(), path))
    else:
        layers.append((str(config), "<config>"))
    if plant:
        layers.append((_toml_of({"plant": plant}), "<plant>"))
    return layers


class Parameter:
    """One of the joint's parameters as the spec describes it (name, type, unit, range)."""

    __slots__ = ("name", "id", "type", "writable", "min", "max", "unit", "labels")

    def __init__(self, row: Mapping[str, Any]):
        self.name: str = row["name"]
        self.id: int = row["id"]
        self.type: str = row["type"]
        self.writable: bool = row["writable"]
        self.min: float = row["min"]
        self.max: float = row["max"]
        self.unit: str = row["unit"]
        #: The names of an enum-valued parameter (index = value); empty otherwise.
        self.labels: Tuple[str, ...] = tuple(row["labels"])

    def __repr__(self) -> str:
        rng = ", ".join(self.labels) if self.labels else f"{self.min:g}..{self.max:g}"
        unit = f" {self.unit}" if self.unit else ""
        ro = "" if self.writable else ", read-only"
        return f"<Parameter {self.name}: {self.type} {rng}{unit}{ro}>"


#: Every parameter of the protocol spec, by name.
parameters: Dict[str, Parameter] = {r["name"]: Parameter(r) for r in _core.parameter_table()}


class Stream:
    """Telemetry collected while the ``with`` block runs (every telemetry_fast frame).

    After the block: ``data`` holds NumPy arrays (time_s, node, state, mode, seq,
    joint_torque_nm, link_angle_rad, link_velocity_rad_s, motor_torque_nm, dob_estimate_nm),
    ``lost`` the gaps in each joint's 4-bit telemetry sequence (a gap of 16 frames or more does
    not show there: compare the sample count with the duration too); ``dataframe()`` the same as
    a pandas DataFrame where pandas is installed. Frames are collected while the bus is waited on (any
    call that waits, ``Bus.sleep``, ``Joint.hold_torque``...).
    """

    def __init__(self, bus: "Bus", node: Optional[int]):
        self._bus = bus
        self._node = node
        self.data: Dict[str, np.ndarray] = {}
        self.lost: int = 0

    def __enter__(self) -> "Stream":
        self._bus._c.stream_start()
        return self

    def __exit__(self, *exc: Any) -> None:
        d = self._bus._c.stream_stop()
        self.lost = int(d.pop("lost"))
        if self._node is not None:
            keep = d["node"] == self._node
            d = {k: v[keep] for k, v in d.items()}
        self.data = d

    def __len__(self) -> int:
        return len(self.data.get("time_s", ()))

    def dataframe(self) -> Any:
        """The samples as a pandas DataFrame (ImportError without pandas)."""
        import pandas as pd  # optional dependency

        return pd.DataFrame(self.data)


class Joint:
    """One joint on a bus: state, mode, setpoints, parameters, telemetry.

    Use it in a ``with`` block to have it disabled when the block ends or raises.
    """

    def __init__(self, bus: "Bus", node: int):
        if not 1 <= node <= 63:
            raise ValueError(f"node {node} is outside 1..63")
        self.bus = bus
        self.node = node
        # echo, torque, heartbeat without pybind11's dispatch (per-period calls; tjc_module.cpp)
        self._calls = bus._c.joint_calls(node)

    def __repr__(self) -> str:
        return f"<tjc.Joint node {self.node} on {self.bus.iface}>"

    # -- state ----------------------------------------------------------------------------------
    def enable(self) -> None:
        """Enable the drive (disabled/ready/quick_stop -> enabled); waits for the joint to show it.

        Raises FaultError when the joint is in fault (clear_faults() first)."""
        self.bus._c.enable(self.node)
        self.bus._enabled.add(self.node)

    def disable(self) -> None:
        """Disable the drive (the link is free)."""
        self.bus._c.disable(self.node)
        self.bus._enabled.discard(self.node)

    def quick_stop(self) -> None:
        """Damp the link, then hold it where it stops."""
        self.bus._c.quick_stop(self.node)

    def clear_faults(self) -> None:
        """Unlatch the faults (fault -> disabled)."""
        self.bus._c.clear_faults(self.node)

    @property
    def mode(self) -> str:
        """The control mode, "torque" or "position" (as the joint's telemetry shows it)."""
        return str(self.telemetry()["mode"])

    @mode.setter
    def mode(self, mode: str) -> None:
        self.bus._c.select_mode(self.node, mode)

    @property
    def state(self) -> str:
        """The drive state: disabled, ready, enabled, quick_stop or fault."""
        return str(self.telemetry()["state"])

    def faults(self) -> List[str]:
        """The latched faults by name (empty when the joint is not in fault)."""
        return list(self.bus._c.faults(self.node)[1])

    # -- setpoints ------------------------------------------------------------------------------
    def torque(self, torque_nm: float) -> None:
        """Send one joint torque setpoint (Nm). The joint holds it for command_timeout_s; use
        hold_torque() or repeat it faster than that. FaultError if the joint is in fault."""
        self._calls.torque(torque_nm)

    def position(self, angle_rad: float, velocity: float = 0.0, torque_ff: float = 0.0) -> None:
        """Send one position setpoint: link angle (rad), velocity feed-forward (rad/s), torque
        feed-forward (Nm)."""
        self.bus._c.position(self.node, float(angle_rad), float(velocity), float(torque_ff))

    def heartbeat(self) -> None:
        """Send one host heartbeat (the joint's heartbeat_timeout_s watches them)."""
        self._calls.heartbeat()

    def hold_torque(self, torque_nm: float, seconds: float, rate_hz: float = 1000.0) -> None:
        """Send the torque setpoint at rate_hz for `seconds` (with host heartbeats)."""
        self._hold(lambda: self.torque(torque_nm), seconds, rate_hz)

    def hold_position(self, angle_rad: float, seconds: float, rate_hz: float = 1000.0) -> None:
        """Send the position setpoint at rate_hz for `seconds` (with host heartbeats)."""
        self._hold(lambda: self.position(angle_rad), seconds, rate_hz)

    def _hold(self, send: Any, seconds: float, rate_hz: float) -> None:
        if not 1.0 <= rate_hz <= 10000.0:
            raise ValueError(f"rate_hz {rate_hz} is outside 1..10000")
        steps = max(1, int(round(seconds * rate_hz)))
        for i in range(steps):
            send()
            if i % max(1, int(rate_hz / 50)) == 0:
                self.heartbeat()
            self.bus._c.sleep(1.0 / rate_hz)

    # -- telemetry ------------------------------------------------------------------------------
    def telemetry(self) -> Dict[str, Any]:
        """The next telemetry_fast frame as a dict (state, mode, joint_torque_nm, link_angle_rad,
        link_velocity_rad_s, motor_torque_nm, dob_estimate_nm, time_s, ...)."""
        return self.bus._c.telemetry(self.node)

    def stream(self) -> Stream:
        """A context collecting this joint's telemetry into NumPy arrays (see Stream)."""
        return Stream(self.bus, self.node)

    def echo(self) -> float:
        """One echo request and its answer: the round trip in microseconds on the bus's clock.
        JointTimeoutError if the joint does not answer."""
        return self._calls.echo()

    def latency(self, count: int = 100, interval_s: float = 0.002) -> Dict[str, float]:
        """Round trip of `count` echo requests: min/median/p99/max/mean in microseconds."""
        return self.bus._c.latency(self.node, int(count), float(interval_s))

    # -- parameters -----------------------------------------------------------------------------
    def get(self, name: str) -> Any:
        """A parameter's value: float in its unit, int, bool, or an enum's label."""
        return self.bus._c.get_param(self.node, name)

    def set(self, name: str, value: Any) -> Any:
        """Write a parameter; returns the value the joint now has. ValueError (naming the range)
        for a value outside the parameter's range, RefusedError when the joint says no."""
        return self.bus._c.set_param(self.node, name, value)

    @property
    def params(self) -> "_Params":
        """Parameters by name: ``j.params["pi_kp"]``, ``j.params["pi_kp"] = 0.02``."""
        return _Params(self)

    def config_toml(self) -> str:
        """Every parameter a file carries, as the TOML `jointctl params --format toml` prints."""
        return self.bus._c.config_toml(self.node)

    def save_config(self, path: Union[str, os.PathLike]) -> None:
        """Back the parameters up into a TOML file (jointctl load reads it)."""
        text = self.config_toml()
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)

    def load_config(self, path: Union[str, os.PathLike], store: bool = False) -> int:
        """Write a parameter file onto the joint (then store it when `store`). A file with an
        unknown key or a value out of range raises ConfigError (file:line) and writes nothing.
        Returns the number of parameters written."""
        path = os.fspath(path)
        with open(path, encoding="utf-8") as f:
            text = f.read()
        return self.bus._c.load_config(self.node, text, path, bool(store))

    def store(self) -> None:
        """Store the parameters in the joint's non-volatile memory."""
        self.set("store_parameters", True)

    # -- with -----------------------------------------------------------------------------------
    def __enter__(self) -> "Joint":
        return self

    def __exit__(self, *exc: Any) -> None:
        try:
            self.disable()
        except FaultError:
            pass  # a joint in fault is not driving: its reaction runs until clear_faults
        except JointError:
            if exc[0] is None:
                raise


class _Params(Mapping[str, Any]):
    """A joint's parameters as a mapping (reads and writes go to the joint)."""

    def __init__(self, joint: Joint):
        self._joint = joint

    def __getitem__(self, name: str) -> Any:
        return self._joint.get(name)

    def __setitem__(self, name: str, value: Any) -> None:
        self._joint.set(name, value)

    def __iter__(self) -> Iterator[str]:
        return iter(parameters)

    def __len__(self) -> int:
        return len(parameters)


_buses: "weakref.WeakSet[Bus]" = weakref.WeakSet()


class Bus:
    """A CAN bus with joints: ``Bus.socketcan("can0")`` or simulated ``Bus.sil(nodes=[1, 2])``.

    Calls that wait on a device (SocketCAN), and the SIL's long ones (sleep, latency, discover),
    release Python's GIL; so does a call waiting for another thread's use of the bus. The SIL's
    clock is virtual: it moves while the host waits, so scripts run as fast as the machine allows
    and deterministically.
    """

    def __init__(self, core: Any):
        self._c = core
        self._enabled: set = set()
        _buses.add(self)

    @classmethod
    def socketcan(cls, iface: str, fd: bool = False) -> "Bus":
        """Joints on a SocketCAN interface (e.g. "can0", "vcan0"); fd for CAN FD layouts."""
        return cls(_core.Bus.socketcan(iface, fd))

    @classmethod
    def sil(cls, nodes: Sequence[int] = (1,), config: SilConfig = None,
            plant: Optional[Mapping[str, Any]] = None, fd: bool = False) -> "Bus":
        """Simulated joints in-process, one per node, configured as joint_sil is.

        config: None (defaults), a joint_sil TOML path or text, or {section: {key: value}};
        plant: [plant] keys over that (e.g. {"link_locked": True}). ConfigError names any key
        refused (file:line)."""
        return cls(_core.Bus.sil(list(nodes), _layers(config, plant), fd))

    @property
    def iface(self) -> str:
        """The interface name ("sil" for the simulator)."""
        return self._c.iface

    @property
    def is_sil(self) -> bool:
        return self._c.is_sil

    def discover(self, window_s: float = 0.05) -> List[Dict[str, Any]]:
        """Every joint answering a version request within window_s: node, protocol, spec_hash,
        fd_capable, compatible."""
        return self._c.discover(float(window_s))

    def joint(self, node: int) -> Joint:
        """The joint with this node id."""
        return Joint(self, node)

    def joints(self, nodes: Iterable[int]) -> List[Joint]:
        return [Joint(self, n) for n in nodes]

    def sleep(self, seconds: float) -> None:
        """Wait on the bus (the SIL runs meanwhile; telemetry and streams stay current)."""
        self._c.sleep(float(seconds))

    def now(self) -> float:
        """The bus clock in seconds (virtual in the SIL, CLOCK_REALTIME on SocketCAN)."""
        return self._c.now()

    def stream(self) -> Stream:
        """A context collecting every joint's telemetry into NumPy arrays (see Stream)."""
        return Stream(self, None)

    def record(self, path: Union[str, os.PathLike]) -> "_Recording":
        """A context writing every frame sent and received to a candump -L log."""
        return _Recording(self, os.fspath(path))

    def disable_all(self) -> None:
        """Disable every joint this script enabled (what interpreter exit does)."""
        for node in sorted(self._enabled):
            try:
                self._c.disable(node)
            except JointError:
                pass
        self._enabled.clear()


class _Recording:
    def __init__(self, bus: Bus, path: str):
        self._bus = bus
        self._path = path
        self.frames = 0

    def __enter__(self) -> "_Recording":
        self._bus._c.record_start(self._path)
        return self

    def __exit__(self, *exc: Any) -> None:
        self.frames = self._bus._c.record_stop()


@atexit.register
def _disable_at_exit() -> None:
    for bus in list(_buses):
        bus.disable_all()


class ScenarioResult:
    """A joint_sil scenario run: ``data`` (every tick: time_s, q_rad, q_ref_rad, dq_rad_s,
    theta_m_rad, tau_nm, tau_true_nm, tau_ref_nm, tau_m_nm, tau_e_nm, fault as NumPy arrays)
    and ``metrics`` (what joint_sil prints: rms_torque_error_nm, overshoot_pct, ...)."""

    def __init__(self, scenario: str, compensation: str, data: Dict[str, np.ndarray],
                 metrics: Dict[str, float]):
        self.scenario = scenario
        self.compensation = compensation
        self.data = data
        self.metrics = metrics

    def __repr__(self) -> str:
        n = len(self.data["time_s"])
        return f"<ScenarioResult {self.scenario} ({self.compensation}), {n} ticks>"


def scenarios() -> Dict[str, str]:
    """joint_sil's scenarios: name -> description."""
    return dict(_core.scenarios())


def run_scenario(scenario: str, compensation: str = "dob", duration_s: float = 0.0,
                 config: SilConfig = None,
                 plant: Optional[Mapping[str, Any]] = None) -> ScenarioResult:
    """Run one joint_sil scenario (as `joint_sil --scenario`): the firmware's joint against the
    simulated plant. duration_s 0 is the scenario's default."""
    data, metrics = _core.run_scenario(scenario, compensation, float(duration_s),
                                       _layers(config, plant))
    return ScenarioResult(scenario, compensation, data, metrics)
