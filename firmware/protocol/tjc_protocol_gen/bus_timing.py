"""Worst-case CAN frame lengths and the bus-load figures of the spec.

The frame lengths are hal/can_frame_time.hpp's (the project's one definition), written again here
only because the generator runs before anything is compiled; tests/protocol/check_frame_bits.py
compares the two over every message, classic and FD (11-bit identifiers, FD with bit-rate switch).
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import SpecError
from .model import FD_LENGTHS, Message, Spec


def fd_padded_length(n: int) -> int:
    for s in FD_LENGTHS:
        if n <= s:
            return s
    raise ValueError(n)


def classic_frame_bits(n: int) -> int:
    assert 0 <= n <= 8
    return 47 + 8 * n + (34 + 8 * n - 1) // 4


def fd_arbitration_bits(n: int) -> int:
    return 33


def fd_data_bits(n: int) -> int:
    n = fd_padded_length(n)
    dynamic_stuff = (22 + 8 * n - 1) // 4
    crc, fixed = (17, 6) if n <= 16 else (21, 7)
    return 5 + 8 * n + (dynamic_stuff - 3) + 4 + crc + fixed


def fd_frame_time_us(n: int, arbitration_bitrate: int, data_bitrate: int) -> float:
    return (fd_arbitration_bits(n) * 1e6 / arbitration_bitrate
            + fd_data_bits(n) * 1e6 / data_bitrate)


def _self_check_timing() -> None:
    # Hand-computed in docs/PROTOCOL.md; test_protocol checks the C++ against the same numbers.
    assert [classic_frame_bits(n) for n in (0, 1, 2, 3, 7, 8)] == [55, 65, 75, 85, 125, 135]
    for n, us in ((0, 39.8), (8, 55.8), (12, 63.8), (32, 104.8), (64, 168.8)):
        assert abs(fd_frame_time_us(n, 1_000_000, 5_000_000) - us) < 1e-9, (n, us)


@dataclass
class BusLoad:
    classic_command_bits: float
    classic_telemetry_bits: int
    classic_percent: float
    fd_command_us: float
    fd_telemetry_us: float
    fd_percent: float


def command_slots(cmd: Message) -> tuple[int, int]:
    """Joints one command frame serves: (FD, classic); the length of its array, else 1."""
    arr = next((f for f in cmd.fields if f.count), None)
    if arr is None:
        return 1, 1
    return len(arr.elements), sum(1 for s in arr.elements if not s.fd_only)


def bus_load(spec: Spec) -> BusLoad:
    b = spec.bus
    cmd, tel = spec.message(b["command_message"]), spec.message(b["telemetry_message"])
    slots, classic_slots = command_slots(cmd)
    period_us = 1e6 / b["rate_hz"]
    c_cmd = classic_frame_bits(cmd.classic_length) / classic_slots
    c_tel = classic_frame_bits(tel.classic_length)
    c_pct = 100 * (c_cmd + c_tel) * 1e6 / b["classic_bitrate"] / period_us
    arb, data = b["fd_arbitration_bitrate"], b["fd_data_bitrate"]
    joints = b["fd_joints"]
    frames = -(-joints // slots)
    f_cmd = frames * fd_frame_time_us(cmd.fd_length, arb, data)
    f_tel = joints * fd_frame_time_us(tel.fd_length, arb, data)
    f_pct = 100 * (f_cmd + f_tel) / period_us
    return BusLoad(c_cmd, c_tel, c_pct, f_cmd, f_tel, f_pct)


def check_bus_load(spec: Spec) -> None:
    bl = bus_load(spec)
    b = spec.bus
    if bl.classic_percent > b["classic_target_percent"] + 1e-9:
        raise SpecError(f"bus load: classic {bl.classic_percent:.3f} % per joint exceeds the "
                        f"target {b['classic_target_percent']} %")
    if bl.fd_percent > b["fd_target_percent"] + 1e-9:
        raise SpecError(f"bus load: FD {bl.fd_percent:.3f} % for {b['fd_joints']} joints exceeds "
                        f"the target {b['fd_target_percent']} %")
