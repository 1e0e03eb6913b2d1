#!/usr/bin/env python3
"""Generate the tjc joint protocol's C++ codec, DBC files and Markdown reference from its spec.

    generate.py --spec spec/joint_protocol.toml --out-dir DIR [--dbc-nodes N]
        writes DIR/protocol/joint_protocol.hpp, DIR/joint_protocol.dbc (classic CAN),
        DIR/joint_protocol_fd.dbc (CAN FD layouts) and DIR/PROTOCOL_REFERENCE.md
    generate.py --spec ... --update-docs docs/PROTOCOL.md
        rewrites the generated section of the hand-written protocol document
    generate.py --spec ... --check-docs docs/PROTOCOL.md
        exits 1 if that section differs from what the spec gives now

Python 3.11 standard library only (tomllib). Every rule the spec must follow is checked here; a
spec error names the message and signal and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import keyword
import re
import struct
import sys
import tomllib
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path

BEGIN_MARK = "<!-- BEGIN GENERATED PROTOCOL REFERENCE (firmware/protocol/generate.py) -->"
END_MARK = "<!-- END GENERATED PROTOCOL REFERENCE -->"
REFRESH_HINT = ("cmake --build --preset host --target protocol_update_docs   (or: python3 "
                "firmware/protocol/generate.py --update-docs docs/PROTOCOL.md)")

FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)
SIGNAL_TYPES = ("scaled", "integer", "enum", "bool", "float32")
NODE_SCOPES = ("unicast", "broadcast", "any")
DIRECTIONS = {"host->joint": "host_to_joint", "joint->host": "joint_to_host"}
FLOAT_EXACT_LIMIT = 1 << 22  # |raw| of a float-decoded signal: raw -> float -> raw stays exact

CPP_KEYWORDS = set("""
alignas alignof and and_eq asm auto bitand bitor bool break case catch char char8_t char16_t
char32_t class compl concept const consteval constexpr constinit const_cast continue co_await
co_return co_yield decltype default delete do double dynamic_cast else enum explicit export extern
false float for friend goto if inline int long mutable namespace new noexcept not not_eq nullptr
operator or or_eq private protected public register reinterpret_cast requires return short signed
sizeof static static_assert static_cast struct switch template this thread_local throw true try
typedef typeid typename union unsigned using virtual void volatile wchar_t while xor xor_eq
""".split())
# Names the generated structs use themselves.
RESERVED_FIELDS = {"fd", "can_id"}


class SpecError(Exception):
    pass


# ------------------------------------------------------------------------------------------------
# Numbers
# ------------------------------------------------------------------------------------------------

def dec(x) -> Decimal:
    """The decimal the spec author wrote (TOML floats come back as their shortest repr)."""
    if isinstance(x, bool):
        raise SpecError(f"number expected, got {x!r}")
    return Decimal(repr(x)) if isinstance(x, float) else Decimal(x)


def fmt_num(x) -> str:
    """Plain decimal text without exponent: the same string goes to C++, DBC and Markdown."""
    d = dec(x).normalize()
    if d == d.to_integral_value():
        return str(int(d))
    return format(d, "f")


def cpp_double(x) -> str:
    s = fmt_num(x)
    return s if "." in s else s + ".0"


def cpp_float(x) -> str:
    return cpp_double(x) + "f"


def cpp_int(n: int) -> str:
    if n < -(2**31) or n > 2**31 - 1:
        return f"{n}LL"
    if n == -(2**31):
        return "(-2147483647 - 1)"
    return str(n)


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def camel(name: str) -> str:
    return "".join(p.capitalize() for p in name.split("_"))


def fnv1a32(data: bytes) -> int:
    h = 0x811C9DC5
    for b in data:
        h ^= b
        h = (h * 0x01000193) & 0xFFFFFFFF
    return h


# ------------------------------------------------------------------------------------------------
# Bus timing (the same formulas as protocol/bus_timing.hpp; docs/PROTOCOL.md derives them)
# ------------------------------------------------------------------------------------------------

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


# ------------------------------------------------------------------------------------------------
# The spec model
# ------------------------------------------------------------------------------------------------

@dataclass
class EnumValue:
    name: str
    value: int
    description: str


@dataclass
class Enum:
    name: str
    description: str
    values: list[EnumValue]

    @property
    def cpp(self) -> str:
        return camel(self.name)


@dataclass
class Signal:
    """One signal as the DBC and kSignals see it (arrays are expanded)."""
    message: "Message"
    field: "Field"
    index: int | None
    name: str
    start: int
    fd_only: bool

    @property
    def length(self) -> int:
        return self.field.length

    @property
    def access(self) -> str:
        f = self.field
        return f"m.{f.name}" + (f"[{self.index}]" if self.index is not None else "")

    @property
    def description(self) -> str:
        """An array's description with {k} replaced by the element's index."""
        d = self.field.description
        return d.replace("{k}", str(self.index)) if self.index is not None else d


@dataclass
class Field:
    """One struct member: a signal, or an array of signals."""
    name: str
    start: int
    length: int
    type: str
    signed: bool
    scale: float
    offset: float
    min: object
    max: object
    unit: str
    enum: Enum | None
    count: int | None
    stride: int
    description: str
    raw_min: int = 0
    raw_max: int = 0
    elements: list[Signal] = field(default_factory=list)

    def field_min(self) -> int:
        return -(1 << (self.length - 1)) if self.signed else 0

    def field_max(self) -> int:
        return (1 << (self.length - 1)) - 1 if self.signed else (1 << self.length) - 1

    @property
    def cpp_type(self) -> str:
        if self.type in ("scaled", "float32"):
            return "float"
        if self.type == "bool":
            return "bool"
        if self.type == "enum":
            return self.enum.cpp
        lo, hi = self.raw_min, self.raw_max
        if lo >= 0:
            for bits in (8, 16, 32, 64):
                if hi < (1 << bits):
                    return f"uint{bits}_t"
        for bits in (8, 16, 32, 64):
            if lo >= -(1 << (bits - 1)) and hi < (1 << (bits - 1)):
                return f"int{bits}_t"
        raise SpecError(f"{self.name}: no integer type holds {lo}..{hi}")

    def cpp_type_limits(self) -> tuple[int, int]:
        t = self.cpp_type
        bits = int(re.sub(r"\D", "", t))
        return (0, (1 << bits) - 1) if t.startswith("u") else (-(1 << (bits - 1)), (1 << (bits - 1)) - 1)

    @property
    def member_type(self) -> str:
        return f"std::array<{self.cpp_type}, {self.count}>" if self.count else self.cpp_type

    @property
    def default(self) -> str:
        """Zero where the range has it, else the value nearest zero: a default struct encodes."""
        if self.type == "bool":
            return "false"
        if self.type == "enum":
            zero = [v for v in self.enum.values if v.value == 0] or self.enum.values
            return f"{self.enum.cpp}::{zero[0].name}"
        lo, hi = self.min, self.max
        nearest = lo if lo > 0 else hi if hi < 0 else 0
        if self.type in ("scaled", "float32"):
            return cpp_float(nearest) if nearest else "0.0f"
        return cpp_int(nearest)

    @property
    def physical_min(self):
        return {"bool": 0, "enum": min(v.value for v in self.enum.values) if self.enum else 0}.get(
            self.type, self.min)

    @property
    def physical_max(self):
        return {"bool": 1, "enum": max(v.value for v in self.enum.values) if self.enum else 0}.get(
            self.type, self.max)


@dataclass
class Message:
    name: str
    function: int
    direction: str
    nodes: str
    classic_length: int
    fd_length: int
    rate_hz: int
    transmit: str
    description: str
    fields: list[Field]
    signals: list[Signal] = field(default_factory=list)
    first_signal: int = 0

    @property
    def cpp(self) -> str:
        return camel(self.name)

    @property
    def has_fd_layout(self) -> bool:
        return self.fd_length != self.classic_length

    def node_list(self, dbc_nodes: int) -> list[int]:
        joints = list(range(1, dbc_nodes + 1))
        return {"unicast": joints, "broadcast": [0], "any": [0] + joints}[self.nodes]


@dataclass
class Parameter:
    id: int
    name: str
    type: str
    writable: bool
    min: object
    max: object
    unit: str
    description: str


@dataclass
class Spec:
    name: str
    major: int
    minor: int
    byte_order: str
    max_node: int
    error_answer: str
    bus: dict
    enums: dict[str, Enum]
    messages: list[Message]
    parameters: list[Parameter]
    hash: int = 0

    @property
    def signals(self) -> list[Signal]:
        return [s for m in self.messages for s in m.signals]

    def message(self, name: str) -> Message:
        for m in self.messages:
            if m.name == name:
                return m
        raise SpecError(f"no message {name!r}")


# ------------------------------------------------------------------------------------------------
# Loading and checking
# ------------------------------------------------------------------------------------------------

def _ident(where: str, name) -> str:
    if not isinstance(name, str) or not re.fullmatch(r"[a-z][a-z0-9_]*", name):
        raise SpecError(f"{where}: name {name!r} must be lower_snake_case")
    if name in CPP_KEYWORDS or keyword.iskeyword(name):
        raise SpecError(f"{where}: name {name!r} is a C++ or Python keyword")
    return name


def _keys(where: str, table: dict, required: set[str], optional: set[str]) -> None:
    missing = required - table.keys()
    unknown = table.keys() - required - optional
    if missing:
        raise SpecError(f"{where}: missing {', '.join(sorted(missing))}")
    if unknown:
        raise SpecError(f"{where}: unknown key(s) {', '.join(sorted(unknown))}")


def _int(where: str, v, lo: int | None = None, hi: int | None = None) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise SpecError(f"{where}: integer expected, got {v!r}")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise SpecError(f"{where}: {v} outside {lo}..{hi}")
    return v


def _num(where: str, v) -> float | int:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise SpecError(f"{where}: number expected, got {v!r}")
    if isinstance(v, float) and (v != v or v in (float("inf"), float("-inf"))):
        raise SpecError(f"{where}: {v} is not finite")
    return v


def _load_enums(raw: list) -> dict[str, Enum]:
    enums: dict[str, Enum] = {}
    for e in raw:
        where = f"enum {e.get('name')!r}"
        _keys(where, e, {"name", "values"}, {"description"})
        name = _ident(where, e["name"])
        if name in enums:
            raise SpecError(f"{where}: defined twice")
        values = []
        for v in e["values"]:
            _keys(f"{where} value {v.get('name')!r}", v, {"name", "value"}, {"description"})
            values.append(EnumValue(_ident(f"{where} value", v["name"]),
                                    _int(f"{where} value {v['name']}", v["value"], 0, 255),
                                    v.get("description", "")))
        if not values:
            raise SpecError(f"{where}: no values")
        if len({v.name for v in values}) != len(values) or len({v.value for v in values}) != len(values):
            raise SpecError(f"{where}: value names and numbers must be unique")
        enums[name] = Enum(name, e.get("description", ""), values)
    return enums


def _load_field(msg: str, s: dict, enums: dict[str, Enum]) -> Field:
    where = f"message {msg!r} signal {s.get('name')!r}"
    _keys(where, s, {"name", "start", "length", "type"},
          {"signed", "scale", "offset", "min", "max", "unit", "enum", "count", "stride",
           "description", "byte_order"})
    name = _ident(where, s["name"])
    if name in RESERVED_FIELDS:
        raise SpecError(f"{where}: {name!r} is reserved for the generated code")
    if s.get("byte_order", "little_endian") != "little_endian":
        raise SpecError(f"{where}: only little_endian (Intel) byte order is supported")
    typ = s["type"]
    if typ not in SIGNAL_TYPES:
        raise SpecError(f"{where}: type must be one of {', '.join(SIGNAL_TYPES)}")
    start = _int(f"{where} start", s["start"], 0, 511)
    length = _int(f"{where} length", s["length"], 1, 32)
    count = s.get("count")
    stride = length
    if count is not None:
        count = _int(f"{where} count", count, 2, 64)
        stride = _int(f"{where} stride", s.get("stride", length), length, 512)
    elif "stride" in s:
        raise SpecError(f"{where}: stride without count")
    f = Field(name=name, start=start, length=length, type=typ, signed=bool(s.get("signed", False)),
              scale=1, offset=0, min=None, max=None, unit=s.get("unit", ""), enum=None,
              count=count, stride=stride, description=s.get("description", ""))

    def forbid(*keys):
        for k in keys:
            if k in s:
                raise SpecError(f"{where}: '{k}' does not apply to type {typ}")

    if typ == "bool":
        forbid("signed", "scale", "offset", "min", "max", "enum")
        if length != 1:
            raise SpecError(f"{where}: a bool is 1 bit")
        f.raw_min, f.raw_max = 0, 1
    elif typ == "enum":
        forbid("signed", "scale", "offset", "min", "max")
        if s.get("enum") not in enums:
            raise SpecError(f"{where}: enum {s.get('enum')!r} is not defined")
        f.enum = enums[s["enum"]]
        if length > 8:
            raise SpecError(f"{where}: enum fields are at most 8 bits")
        too_big = [v.name for v in f.enum.values if v.value >= (1 << length)]
        if too_big:
            raise SpecError(f"{where}: {', '.join(too_big)} do not fit in {length} bits")
        f.raw_min = min(v.value for v in f.enum.values)
        f.raw_max = max(v.value for v in f.enum.values)
    elif typ == "float32":
        forbid("signed", "scale", "offset", "enum")
        if length != 32:
            raise SpecError(f"{where}: float32 is 32 bits")
        if "min" not in s or "max" not in s:
            raise SpecError(f"{where}: float32 needs min and max")
        f.signed = True
        f.min, f.max = _num(f"{where} min", s["min"]), _num(f"{where} max", s["max"])
        if not f.min < f.max or abs(f.min) > 3e38 or abs(f.max) > 3e38:
            raise SpecError(f"{where}: need min < max within the float range")
        if f32(f.min) != f.min or f32(f.max) != f.max:
            raise SpecError(f"{where}: float32 min/max must be exact floats")
    elif typ == "integer":
        forbid("scale", "offset", "enum")
        f.min = _int(f"{where} min", s.get("min", f.field_min()), f.field_min(), f.field_max())
        f.max = _int(f"{where} max", s.get("max", f.field_max()), f.field_min(), f.field_max())
        if f.min > f.max:
            raise SpecError(f"{where}: min > max")
        f.raw_min, f.raw_max = f.min, f.max
    else:  # scaled
        forbid("enum")
        for k in ("scale", "min", "max"):
            if k not in s:
                raise SpecError(f"{where}: a scaled signal needs {k}")
        f.scale = _num(f"{where} scale", s["scale"])
        f.offset = _num(f"{where} offset", s.get("offset", 0))
        f.min, f.max = _num(f"{where} min", s["min"]), _num(f"{where} max", s["max"])
        if not f.scale > 0:
            raise SpecError(f"{where}: scale must be > 0")
        if not f.min < f.max:
            raise SpecError(f"{where}: need min < max")
        raws = []
        for label, v in (("min", f.min), ("max", f.max)):
            r = (dec(v) - dec(f.offset)) / dec(f.scale)
            if r != r.to_integral_value():
                raise SpecError(f"{where}: {label} {fmt_num(v)} is not offset + k * scale")
            raws.append(int(r))
        f.raw_min, f.raw_max = raws
        if f.raw_min < f.field_min() or f.raw_max > f.field_max():
            raise SpecError(f"{where}: raw {f.raw_min}..{f.raw_max} does not fit in "
                            f"{length} {'signed' if f.signed else 'unsigned'} bits")
        if max(abs(dec(f.min)), abs(dec(f.max))) / dec(f.scale) > FLOAT_EXACT_LIMIT:
            raise SpecError(f"{where}: max(|min|,|max|)/scale exceeds 2^22: decoding to float "
                            f"would not be exact; use a larger scale or an integer signal")
        # The decoded extremes must pass the encoder's float range check.
        lo = f32(f.raw_min * f.scale + f.offset)
        hi = f32(f.raw_max * f.scale + f.offset)
        if lo < f32(f.min) or hi > f32(f.max):
            raise SpecError(f"{where}: min/max do not survive float rounding")
    return f


def _load_message(m: dict, enums: dict[str, Enum]) -> Message:
    where = f"message {m.get('name')!r}"
    _keys(where, m, {"name", "function", "direction", "nodes", "classic_length", "fd_length",
                     "rate_hz"}, {"signal", "description", "transmit"})
    name = _ident(where, m["name"])
    if m["direction"] not in DIRECTIONS:
        raise SpecError(f"{where}: direction must be 'host->joint' or 'joint->host'")
    if m["nodes"] not in NODE_SCOPES:
        raise SpecError(f"{where}: nodes must be one of {', '.join(NODE_SCOPES)}")
    if m["direction"] == "joint->host" and m["nodes"] != "unicast":
        raise SpecError(f"{where}: a joint->host message carries its sender's node: unicast")
    classic = _int(f"{where} classic_length", m["classic_length"], 0, 8)
    fd = _int(f"{where} fd_length", m["fd_length"], classic, 64)
    if fd not in FD_LENGTHS:
        raise SpecError(f"{where}: fd_length {fd} is not a CAN FD payload length {FD_LENGTHS}")
    msg = Message(name=name, function=_int(f"{where} function", m["function"], 0, 31),
                  direction=m["direction"], nodes=m["nodes"], classic_length=classic,
                  fd_length=fd, rate_hz=_int(f"{where} rate_hz", m["rate_hz"], 0, 10000),
                  transmit=m.get("transmit", ""), description=m.get("description", ""),
                  fields=[_load_field(name, s, enums) for s in m.get("signal", [])])
    used: dict[int, str] = {}
    names: set[str] = set()
    for f in msg.fields:
        if f.name in names:
            raise SpecError(f"{where}: signal {f.name!r} defined twice")
        names.add(f.name)
        for k in range(f.count or 1):
            start = f.start + k * f.stride
            sig_name = f"{f.name}_{k}" if f.count else f.name
            end = start + f.length
            swhere = f"{where} signal {sig_name!r}"
            if end > 8 * fd:
                raise SpecError(f"{swhere}: bits {start}..{end - 1} beyond the FD length {fd}")
            if start < 8 * classic < end:
                raise SpecError(f"{swhere}: straddles the end of the classic layout")
            for b in range(start, end):
                if b in used:
                    raise SpecError(f"{swhere}: bit {b} is also used by {used[b]!r}")
                used[b] = sig_name
            s = Signal(msg, f, k if f.count else None, sig_name, start, fd_only=end > 8 * classic)
            f.elements.append(s)
            msg.signals.append(s)
    expanded = [s.name for s in msg.signals]
    if len(set(expanded)) != len(expanded):
        raise SpecError(f"{where}: expanded signal names collide: {expanded}")
    msg.signals.sort(key=lambda s: s.start)
    return msg


def load_spec(path: Path) -> Spec:
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise SpecError(f"{path}: {e}") from None
    _keys("spec", raw, {"protocol", "message", "bus_load"}, {"enum", "parameter"})
    p = raw["protocol"]
    _keys("[protocol]", p, {"name", "version_major", "version_minor"},
          {"byte_order", "max_node", "error_answer"})
    if p.get("byte_order", "little_endian") != "little_endian":
        raise SpecError("[protocol]: only little_endian byte order is supported")
    if p.get("max_node", 63) != 63:
        raise SpecError("[protocol]: max_node is 63 with 6 node bits")
    enums = _load_enums(raw.get("enum", []))
    messages = [_load_message(m, enums) for m in raw["message"]]
    seen_fn: dict[int, str] = {}
    seen_name: set[str] = set()
    for m in messages:
        if m.function in seen_fn:
            raise SpecError(f"message {m.name!r}: function {m.function} is also {seen_fn[m.function]!r}")
        if m.name in seen_name:
            raise SpecError(f"message {m.name!r} defined twice")
        seen_fn[m.function] = m.name
        seen_name.add(m.name)
    messages.sort(key=lambda m: m.function)
    index = 0
    for m in messages:
        m.first_signal = index
        index += len(m.signals)
    params = []
    for q in raw.get("parameter", []):
        where = f"parameter {q.get('name')!r}"
        _keys(where, q, {"id", "name", "type", "access"}, {"min", "max", "unit", "description"})
        ptypes = [v.name for v in enums["param_type"].values]
        if q["type"] not in ptypes:
            raise SpecError(f"{where}: type must be one of {', '.join(ptypes)}")
        if q["access"] not in ("rw", "ro"):
            raise SpecError(f"{where}: access must be rw or ro")
        full = {"boolean": (0, 1), "uint8": (0, 255), "uint16": (0, 65535),
                "uint32": (0, 2**32 - 1), "int32": (-(2**31), 2**31 - 1),
                "float32": (-3.4028234663852886e38, 3.4028234663852886e38)}[q["type"]]
        lo, hi = q.get("min", full[0]), q.get("max", full[1])
        if q["type"] == "float32":
            lo, hi = _num(f"{where} min", lo), _num(f"{where} max", hi)
        else:
            lo, hi = _int(f"{where} min", lo, *full), _int(f"{where} max", hi, *full)
        if lo > hi:
            raise SpecError(f"{where}: min > max")
        params.append(Parameter(_int(f"{where} id", q["id"], 0, 65535), _ident(where, q["name"]),
                                q["type"], q["access"] == "rw", lo, hi, q.get("unit", ""),
                                q.get("description", "")))
    if len({q.id for q in params}) != len(params) or len({q.name for q in params}) != len(params):
        raise SpecError("parameters: ids and names must be unique")
    params.sort(key=lambda q: q.id)
    for required in ("state", "mode", "command", "error_reason", "param_type", "param_status"):
        if required not in enums:
            raise SpecError(f"enum {required!r} is required by the hand-written protocol code")
    spec = Spec(p["name"], _int("version_major", p["version_major"], 0, 255),
                _int("version_minor", p["version_minor"], 0, 255), "little_endian", 63,
                " ".join(p.get("error_answer", "").split()), raw["bus_load"], enums, messages,
                params)
    spec.hash = spec_hash(spec)
    check_bus_load(spec)
    return spec


def spec_hash(spec: Spec) -> int:
    """FNV-1a over the content that matters on the wire (descriptions and prose excluded)."""
    canon = {
        "protocol": [spec.name, spec.major, spec.minor],
        "enums": {e.name: [[v.name, v.value] for v in e.values] for e in spec.enums.values()},
        "messages": [[m.name, m.function, m.direction, m.nodes, m.classic_length, m.fd_length,
                      [[s.name, s.start, s.length, s.field.type, s.field.signed,
                        fmt_num(s.field.scale), fmt_num(s.field.offset),
                        fmt_num(s.field.physical_min), fmt_num(s.field.physical_max),
                        s.field.unit, s.field.enum.name if s.field.enum else ""]
                       for s in m.signals]] for m in spec.messages],
        "parameters": [[q.id, q.name, q.type, q.writable, fmt_num(q.min), fmt_num(q.max), q.unit]
                       for q in spec.parameters],
    }
    return fnv1a32(json.dumps(canon, sort_keys=True, separators=(",", ":")).encode())


# ------------------------------------------------------------------------------------------------
# Bus load
# ------------------------------------------------------------------------------------------------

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


# ------------------------------------------------------------------------------------------------
# C++ codec
# ------------------------------------------------------------------------------------------------

def _comment(text: str, indent: str = "", width: int = 100) -> list[str]:
    words, lines, line = text.split(), [], ""
    for w in words:
        if len(indent) + 3 + len(line) + 1 + len(w) > width and line:
            lines.append(f"{indent}// {line}")
            line = w
        else:
            line = f"{line} {w}" if line else w
    if line:
        lines.append(f"{indent}// {line}")
    return lines


def _field_doc(f: Field) -> str:
    unit = f" {f.unit}" if f.unit else ""
    if f.type == "scaled":
        rng = f"[{fmt_num(f.min)}, {fmt_num(f.max)}]{unit}, LSB {fmt_num(f.scale)}"
    elif f.type == "float32":
        rng = f"float32 [{fmt_num(f.min)}, {fmt_num(f.max)}]{unit}"
    elif f.type == "integer":
        rng = f"{f.min}..{f.max}{unit}"
    else:
        rng = f.type
    bits = (f"bits {f.start}+{f.stride}k, {f.length} each" if f.count
            else f"bits {f.start}..{f.start + f.length - 1}")
    return f"{bits}; {rng}: {f.description.replace('{k}', 'k')}"


def _range_check(f: Field, access: str) -> str | None:
    """The encoder's check of one value, or None when the C++ type cannot hold a bad one."""
    if f.type in ("scaled", "float32"):
        return f"!detail::in_range({access}, {cpp_float(f.min)}, {cpp_float(f.max)})"
    if f.type == "enum":
        return f"!is_valid({access})"
    if f.type == "integer":
        tlo, thi = f.cpp_type_limits()
        conds = []
        if f.min > tlo:
            conds.append(f"{access} < {cpp_int(f.min)}")
        if f.max < thi:
            conds.append(f"{access} > {cpp_int(f.max)}")
        return " || ".join(conds) if conds else None
    return None


def _encode_bits(f: Field, access: str) -> str:
    if f.type == "scaled":
        raw = (f"detail::scaled_to_raw({access}, {cpp_double(f.scale)}, {cpp_double(f.offset)}, "
               f"{cpp_int(f.raw_min)}, {cpp_int(f.raw_max)})")
        return f"detail::to_field({raw}, {f.length})"
    if f.type == "float32":
        return f"std::bit_cast<uint32_t>({access})"
    if f.type == "bool":
        return f"uint64_t{{{access} ? 1u : 0u}}"
    if f.type == "enum":
        return f"static_cast<uint64_t>({access})"
    if f.signed:
        return f"detail::to_field(static_cast<int64_t>({access}), {f.length})"
    return f"static_cast<uint64_t>({access})"


def _decode_lines(f: Field, s: Signal, indent: str) -> list[str]:
    acc = s.access
    L = []
    if f.type == "float32":
        L.append(f"{indent}{{")
        L.append(f"{indent}  const float v = std::bit_cast<float>(static_cast<uint32_t>("
                 f"detail::get_bits(data, {s.start}, 32)));")
        L.append(f"{indent}  if (!detail::in_range(v, {cpp_float(f.min)}, {cpp_float(f.max)})) "
                 f"return DecodeStatus::out_of_range;")
        L.append(f"{indent}  {acc} = v;")
        L.append(f"{indent}}}")
        return L
    if f.type == "bool":
        L.append(f"{indent}{acc} = detail::get_bits(data, {s.start}, 1) != 0;")
        return L
    if f.type == "enum":
        L.append(f"{indent}{{")
        L.append(f"{indent}  const auto v = static_cast<{f.enum.cpp}>(detail::get_bits(data, "
                 f"{s.start}, {f.length}));")
        L.append(f"{indent}  if (!is_valid(v)) return DecodeStatus::bad_enum;")
        L.append(f"{indent}  {acc} = v;")
        L.append(f"{indent}}}")
        return L
    getter = (f"detail::get_signed(data, {s.start}, {f.length})" if f.signed
              else f"static_cast<int64_t>(detail::get_bits(data, {s.start}, {f.length}))")
    conds = []
    if f.raw_min > f.field_min():
        conds.append(f"r < {cpp_int(f.raw_min)}")
    if f.raw_max < f.field_max():
        conds.append(f"r > {cpp_int(f.raw_max)}")
    L.append(f"{indent}{{")
    L.append(f"{indent}  const int64_t r = {getter};")
    if conds:
        L.append(f"{indent}  if ({' || '.join(conds)}) return DecodeStatus::out_of_range;")
    if f.type == "scaled":
        L.append(f"{indent}  {acc} = detail::raw_to_scaled(r, {cpp_double(f.scale)}, "
                 f"{cpp_double(f.offset)});")
    else:
        L.append(f"{indent}  {acc} = static_cast<{f.cpp_type}>(r);")
    L.append(f"{indent}}}")
    return L


def _signal_get(s: Signal) -> str:
    f = s.field
    if f.type == "enum":
        return f"static_cast<double>(static_cast<uint8_t>({s.access}))"
    if f.type == "bool":
        return f"{s.access} ? 1.0 : 0.0"
    return f"static_cast<double>({s.access})"


def _signal_set(s: Signal) -> str:
    f = s.field
    if f.type in ("scaled", "float32"):
        return f"{s.access} = static_cast<float>(v);"
    if f.type == "bool":
        return f"{s.access} = v != 0.0;"
    if f.type == "enum":
        return f"{s.access} = static_cast<{f.enum.cpp}>(detail::saturate_cast<uint8_t>(v, 0.0, 255.0));"
    lo, hi = f.cpp_type_limits()
    return (f"{s.access} = detail::saturate_cast<{f.cpp_type}>(v, {cpp_double(lo)}, "
            f"{cpp_double(hi)});")


def gen_cpp(spec: Spec) -> str:
    o: list[str] = []
    w = o.append
    w(f"// Generated by firmware/protocol/generate.py from spec/joint_protocol.toml. Do not edit:")
    w(f"// edit the spec and rebuild. Protocol {spec.name} {spec.major}.{spec.minor}, "
      f"spec hash 0x{spec.hash:08x}.")
    w("//")
    w("// Per message: a struct of physical values, encode() (rejects out-of-range values and NaN,")
    w("// writes the frame only when everything is valid), decode() (leaves *out untouched unless")
    w("// ok). decode_frame() dispatches a received frame to visitor.on(const Msg&, uint8_t node).")
    w("// No heap, no exceptions, everything noexcept and constexpr.")
    w("#pragma once")
    w("")
    w("#include <array>")
    w("#include <bit>")
    w("#include <cstddef>")
    w("#include <cstdint>")
    w("#include <span>")
    w("#include <string_view>")
    w("#include <type_traits>")
    w("")
    w('#include "protocol/bus_timing.hpp"')
    w('#include "protocol/codec_support.hpp"')
    w("")
    w("namespace tjc::protocol {")
    w("")
    w(f"inline constexpr std::string_view kProtocolName = \"{spec.name}\";")
    w(f"inline constexpr uint8_t kProtocolVersionMajor = {spec.major};")
    w(f"inline constexpr uint8_t kProtocolVersionMinor = {spec.minor};")
    w(f"inline constexpr uint32_t kSpecHash = 0x{spec.hash:08x}u;")
    w("")
    w("// ---- Enumerations " + "-" * 80)
    for e in spec.enums.values():
        w("")
        o.extend(_comment(e.description))
        w(f"enum class {e.cpp} : uint8_t {{")
        for v in e.values:
            w(f"  {v.name} = {v.value},  // {v.description}" if v.description
              else f"  {v.name} = {v.value},")
        w("};")
        w(f"constexpr bool is_valid({e.cpp} v) noexcept {{")
        w("  switch (v) {")
        for v in e.values:
            w(f"    case {e.cpp}::{v.name}:")
        w("      return true;")
        w("  }")
        w("  return false;")
        w("}")
        w(f"constexpr std::string_view to_string({e.cpp} v) noexcept {{")
        w("  switch (v) {")
        for v in e.values:
            w(f"    case {e.cpp}::{v.name}: return \"{v.name}\";")
        w("  }")
        w("  return \"?\";")
        w("}")
    w("")
    w("// ---- Messages " + "-" * 84)
    for m in spec.messages:
        w("")
        o.extend(_comment(f"{m.name}: function {m.function}, {m.direction}, nodes {m.nodes}, "
                          f"{m.classic_length} bytes classic, {m.fd_length} FD. {m.description} "
                          f"Sent: {m.transmit}."))
        w(f"struct {m.cpp} {{")
        w(f"  static constexpr std::string_view kName = \"{m.name}\";")
        w(f"  static constexpr uint8_t kFunction = {m.function};")
        w(f"  static constexpr uint8_t kClassicLength = {m.classic_length};")
        w(f"  static constexpr uint8_t kFdLength = {m.fd_length};")
        w(f"  static constexpr Direction kDirection = Direction::{DIRECTIONS[m.direction]};")
        w(f"  static constexpr NodeScope kNodes = NodeScope::{m.nodes};")
        w(f"  static constexpr uint16_t kRateHz = {m.rate_hz};  // nominal; 0: event or on request")
        w(f"  static constexpr std::size_t kFirstSignal = {m.first_signal};  // index in kSignals")
        w(f"  static constexpr std::size_t kSignalCount = {len(m.signals)};")
        for f in m.fields:
            if f.count:
                classic = sum(1 for s in f.elements if not s.fd_only)
                w(f"  static constexpr std::size_t k{camel(f.name)}Count = {f.count};")
                w(f"  static constexpr std::size_t k{camel(f.name)}ClassicCount = {classic};")
        w("  static constexpr uint32_t can_id(uint8_t node) noexcept {")
        w("    return make_can_id(kFunction, node);")
        w("  }")
        w("  static constexpr bool node_allowed(uint8_t node) noexcept {")
        w("    return node_in_scope(kNodes, node);")
        w("  }")
        if m.fields:
            w("")
        for f in m.fields:
            o.extend(_comment(_field_doc(f) + (" (FD only)" if all(s.fd_only for s in f.elements)
                                               else ""), "  "))
            w(f"  {f.member_type} {f.name}{{{'' if f.count else f.default}}};")
        if m.has_fd_layout:
            w("  // Set by decode: the frame had the FD layout, so the FD-only fields are valid.")
            w("  // encode() takes the layout from its fd argument instead.")
            w("  bool fd = false;")
        w("")
        w(f"  friend constexpr bool operator==(const {m.cpp}&, const {m.cpp}&) = default;")
        w("};")
        # encode
        w("")
        w(f"constexpr EncodeStatus encode(const {m.cpp}& m, std::span<uint8_t> out, bool fd,")
        w("                              uint8_t* length) noexcept {")
        if not m.fields:
            w("  static_cast<void>(m);")
        w(f"  const uint8_t n = fd ? {m.cpp}::kFdLength : {m.cpp}::kClassicLength;")
        w("  if (out.size() < n) return EncodeStatus::buffer_too_small;")
        fd_checks, checks = [], []
        for s in m.signals:
            c = _range_check(s.field, s.access)
            if c:
                (fd_checks if s.fd_only else checks).append(c)
        for c in checks:
            w(f"  if ({c}) return EncodeStatus::out_of_range;")
        if fd_checks:
            w("  if (fd) {")
            for c in fd_checks:
                w(f"    if ({c}) return EncodeStatus::out_of_range;")
            w("  }")
        w("  const std::span<uint8_t> d = out.first(n);")
        w("  detail::clear(d);")
        classic_sigs = [s for s in m.signals if not s.fd_only]
        fd_sigs = [s for s in m.signals if s.fd_only]
        for s in classic_sigs:
            w(f"  detail::put_bits(d, {s.start}, {s.length}, {_encode_bits(s.field, s.access)});")
        if fd_sigs:
            w("  if (fd) {")
            for s in fd_sigs:
                w(f"    detail::put_bits(d, {s.start}, {s.length}, "
                  f"{_encode_bits(s.field, s.access)});")
            w("  }")
        w("  if (length != nullptr) *length = n;")
        w("  return EncodeStatus::ok;")
        w("}")
        # decode
        w("")
        w(f"constexpr DecodeStatus decode(std::span<const uint8_t> data, {m.cpp}* out) noexcept {{")
        if m.has_fd_layout:
            w(f"  if (data.size() != {m.cpp}::kClassicLength && data.size() != {m.cpp}::kFdLength) {{")
            w("    return DecodeStatus::wrong_length;")
            w("  }")
            w(f"  const bool fd = data.size() == {m.cpp}::kFdLength;")
        else:
            w(f"  if (data.size() != {m.cpp}::kClassicLength) return DecodeStatus::wrong_length;")
        w(f"  {m.cpp} m{{}};")
        for s in classic_sigs:
            o.extend(_decode_lines(s.field, s, "  "))
        if fd_sigs:
            w("  if (fd) {")
            for s in fd_sigs:
                o.extend(_decode_lines(s.field, s, "    "))
            w("  }")
            w("  m.fd = fd;")
        w("  if (out != nullptr) *out = m;")
        w("  return DecodeStatus::ok;")
        w("}")
        # reflection
        w("")
        w(f"// Signal i of {m.name} (i < kSignalCount, kSignals[kFirstSignal + i]) as a double.")
        w(f"constexpr double get_signal(const {m.cpp}& m, std::size_t i) noexcept {{")
        if not m.signals:
            w("  static_cast<void>(m);")
            w("  static_cast<void>(i);")
        else:
            w("  switch (i) {")
            for i, s in enumerate(m.signals):
                w(f"    case {i}: return {_signal_get(s)};")
            w("    default: break;")
            w("  }")
        w("  return 0.0;")
        w("}")
        w(f"// Sets signal i from a double (integers saturate to their C++ type, NaN gives 0); no")
        w(f"// range check: that is encode()'s job. False for i >= kSignalCount.")
        w(f"constexpr bool set_signal({m.cpp}& m, std::size_t i, double v) noexcept {{")
        if not m.signals:
            w("  static_cast<void>(m);")
            w("  static_cast<void>(i);")
            w("  static_cast<void>(v);")
        else:
            w("  switch (i) {")
            for i, s in enumerate(m.signals):
                w(f"    case {i}: {_signal_set(s)} return true;")
            w("    default: break;")
            w("  }")
        w("  return false;")
        w("}")
    # type list
    w("")
    w("// ---- Tables " + "-" * 86)
    w("")
    w("template <class... Ms>")
    w("struct MessageList {")
    w("  static constexpr std::size_t size = sizeof...(Ms);")
    w("};")
    w("using AllMessages = MessageList<" + ", ".join(m.cpp for m in spec.messages) + ">;")
    w("")
    w("// Calls f(std::type_identity<Msg>{}) for every message type, in function-code order.")
    w("template <class F>")
    w("constexpr void for_each_message_type(F&& f) {")
    for m in spec.messages:
        w(f"  f(std::type_identity<{m.cpp}>{{}});")
    w("}")
    w("")
    w("struct MessageInfo {")
    w("  std::string_view name;")
    w("  uint8_t function;")
    w("  Direction direction;")
    w("  NodeScope nodes;")
    w("  uint8_t classic_length;")
    w("  uint8_t fd_length;")
    w("  uint16_t rate_hz;")
    w("  uint16_t first_signal;")
    w("  uint16_t signal_count;")
    w("};")
    w(f"inline constexpr std::array<MessageInfo, {len(spec.messages)}> kMessages{{{{")
    for m in spec.messages:
        w(f"    {{\"{m.name}\", {m.function}, Direction::{DIRECTIONS[m.direction]}, "
          f"NodeScope::{m.nodes}, {m.classic_length}, {m.fd_length}, {m.rate_hz}, "
          f"{m.first_signal}, {len(m.signals)}}},")
    w("}};")
    w("")
    w("// The message with this function code, or nullptr.")
    w("constexpr const MessageInfo* find_message(uint8_t function) noexcept {")
    w("  for (const MessageInfo& m : kMessages) {")
    w("    if (m.function == function) return &m;")
    w("  }")
    w("  return nullptr;")
    w("}")
    w("")
    w("enum class SignalType : uint8_t { scaled, integer, enumeration, boolean, float32 };")
    w("")
    w("// Every signal as the DBC describes it: the test suite compares this table with the DBC.")
    w("struct SignalInfo {")
    w("  std::string_view message;")
    w("  std::string_view name;")
    w("  uint8_t function;")
    w("  uint16_t start;  // LSB position, little-endian (Intel)")
    w("  uint8_t length;")
    w("  bool little_endian;")
    w("  bool is_signed;")
    w("  SignalType type;")
    w("  bool fd_only;  // only in the FD layout")
    w("  double scale;")
    w("  double offset;")
    w("  double min;  // physical")
    w("  double max;")
    w("  int64_t raw_min;  // the raw values min..max map to (float32: unused, 0)")
    w("  int64_t raw_max;")
    w("  std::string_view unit;")
    w("  std::string_view enum_name;  // enumeration signals")
    w("};")
    tmap = {"scaled": "scaled", "integer": "integer", "enum": "enumeration", "bool": "boolean",
            "float32": "float32"}
    sigs = spec.signals
    w(f"inline constexpr std::array<SignalInfo, {len(sigs)}> kSignals{{{{")
    for s in sigs:
        f = s.field
        rmin, rmax = (0, 0) if f.type == "float32" else (f.raw_min, f.raw_max)
        w(f"    {{\"{s.message.name}\", \"{s.name}\", {s.message.function}, {s.start}, {f.length}, "
          f"true, {'true' if f.signed else 'false'}, SignalType::{tmap[f.type]}, "
          f"{'true' if s.fd_only else 'false'}, {cpp_double(f.scale)}, {cpp_double(f.offset)}, "
          f"{cpp_double(f.physical_min)}, {cpp_double(f.physical_max)}, {cpp_int(rmin)}, "
          f"{cpp_int(rmax)}, \"{f.unit}\", \"{f.enum.name if f.enum else ''}\"}},")
    w("}};")
    w("")
    w("struct EnumValueInfo {")
    w("  std::string_view enum_name;")
    w("  std::string_view name;")
    w("  uint8_t value;")
    w("};")
    evs = [(e, v) for e in spec.enums.values() for v in e.values]
    w(f"inline constexpr std::array<EnumValueInfo, {len(evs)}> kEnumValues{{{{")
    for e, v in evs:
        w(f"    {{\"{e.name}\", \"{v.name}\", {v.value}}},")
    w("}};")
    # parameters
    w("")
    w("// ---- Parameters " + "-" * 82)
    w("")
    w("enum class ParamId : uint16_t {")
    for q in spec.parameters:
        w(f"  {q.name} = {q.id},")
    w("};")
    w("")
    w("struct ParamInfo {")
    w("  uint16_t id;")
    w("  std::string_view name;")
    w("  ParamType type;")
    w("  bool writable;")
    w("  double min;")
    w("  double max;")
    w("  std::string_view unit;")
    w("};")
    w(f"inline constexpr std::array<ParamInfo, {len(spec.parameters)}> kParameters{{{{")
    for q in spec.parameters:
        w(f"    {{{q.id}, \"{q.name}\", ParamType::{q.type}, {'true' if q.writable else 'false'}, "
          f"{cpp_double(q.min)}, {cpp_double(q.max)}, \"{q.unit}\"}},")
    w("}};")
    w("")
    w("constexpr const ParamInfo* find_parameter(uint16_t id) noexcept {")
    w("  for (const ParamInfo& p : kParameters) {")
    w("    if (p.id == id) return &p;")
    w("  }")
    w("  return nullptr;")
    w("}")
    # bus load constants
    bl = bus_load(spec)
    b = spec.bus
    w("")
    w("// ---- Bus-load targets (from [bus_load] in the spec) " + "-" * 46)
    w("")
    w("struct BusLoadTargets {")
    w("  uint32_t classic_bitrate;")
    w("  double classic_target_percent;  // per joint")
    w("  uint32_t fd_arbitration_bitrate;")
    w("  uint32_t fd_data_bitrate;")
    w("  uint8_t fd_joints;")
    w("  double fd_target_percent;")
    w("  uint16_t rate_hz;")
    w("  uint8_t command_function;")
    w("  uint8_t telemetry_function;")
    w("};")
    w("inline constexpr BusLoadTargets kBusLoadTargets{")
    w(f"    {b['classic_bitrate']}, {cpp_double(b['classic_target_percent'])}, "
      f"{b['fd_arbitration_bitrate']}, {b['fd_data_bitrate']}, {b['fd_joints']}, "
      f"{cpp_double(b['fd_target_percent'])}, {b['rate_hz']}, "
      f"{spec.message(b['command_message']).function}, "
      f"{spec.message(b['telemetry_message']).function}}};")
    w(f"// The generator computed: classic {bl.classic_percent:.4f} % per joint, "
      f"FD {bl.fd_percent:.4f} % for {b['fd_joints']} joints.")
    # dispatch
    w("")
    w("// ---- Frame dispatch " + "-" * 78)
    w("")
    w("namespace detail {")
    w("")
    w("template <class Msg, class Visitor>")
    w("constexpr DecodeStatus decode_and_visit(std::span<const uint8_t> data, uint8_t node,")
    w("                                        Visitor& visitor) noexcept {")
    w("  if constexpr (requires(Visitor& v, const Msg& m, uint8_t n) { v.on(m, n); }) {")
    w("    Msg m{};")
    w("    const DecodeStatus s = decode(data, &m);")
    w("    if (s == DecodeStatus::ok) visitor.on(static_cast<const Msg&>(m), node);")
    w("    return s;")
    w("  } else {")
    w("    static_cast<void>(data);")
    w("    static_cast<void>(node);")
    w("    static_cast<void>(visitor);")
    w("    return DecodeStatus::ignored;")
    w("  }")
    w("}")
    w("")
    w("template <class Visitor>")
    w("struct DispatchEntry {")
    w("  NodeScope nodes;")
    w("  DecodeStatus (*decode)(std::span<const uint8_t>, uint8_t, Visitor&) noexcept;")
    w("};")
    w("")
    w("// Indexed by function code; nullptr where the spec defines no message.")
    w("template <class Visitor>")
    w("inline constexpr std::array<DispatchEntry<Visitor>, kFunctionCount> kDispatch{{")
    by_fn = {m.function: m for m in spec.messages}
    for fn in range(32):
        m = by_fn.get(fn)
        if m:
            w(f"    {{NodeScope::{m.nodes}, &decode_and_visit<{m.cpp}, Visitor>}},  // {fn}")
        else:
            w(f"    {{NodeScope::unicast, nullptr}},  // {fn}: reserved")
    w("}};")
    w("")
    w("}  // namespace detail")
    w("")
    w("// Decodes a received standard (11-bit) frame and calls visitor.on(const Msg&, uint8_t node)")
    w("// for its message. Returns unknown_id for an id above 0x7FF, a function code the spec does")
    w("// not define or a node the message does not allow; ignored (without decoding) when the")
    w("// visitor has no on() for the message; otherwise what decode() returned. The visitor is")
    w("// called only for ok.")
    w("template <class Visitor>")
    w("constexpr DecodeStatus decode_frame(uint32_t id, std::span<const uint8_t> data,")
    w("                                    Visitor& visitor) noexcept {")
    w("  if (id > kMaxStandardId) return DecodeStatus::unknown_id;")
    w("  const detail::DispatchEntry<Visitor>& e = detail::kDispatch<Visitor>[function_of(id)];")
    w("  const uint8_t node = node_of(id);")
    w("  if (e.decode == nullptr || !node_in_scope(e.nodes, node)) return DecodeStatus::unknown_id;")
    w("  return e.decode(data, node, visitor);")
    w("}")
    w("")
    w("// Encodes m into a frame for node (checked against the message's node scope).")
    w("template <class Msg>")
    w("constexpr EncodeStatus encode_frame(const Msg& m, uint8_t node, bool fd, Frame& frame) noexcept {")
    w("  if (!Msg::node_allowed(node)) return EncodeStatus::bad_node;")
    w("  uint8_t length = 0;")
    w("  const EncodeStatus s = encode(m, std::span<uint8_t>(frame.data), fd, &length);")
    w("  if (s != EncodeStatus::ok) return s;")
    w("  frame.id = Msg::can_id(node);")
    w("  frame.length = length;")
    w("  frame.fd = fd;")
    w("  return EncodeStatus::ok;")
    w("}")
    w("")
    w("}  // namespace tjc::protocol")
    w("")
    return "\n".join(o)


# ------------------------------------------------------------------------------------------------
# DBC
# ------------------------------------------------------------------------------------------------

def _dbc_str(s: str) -> str:
    return s.replace("\\", "/").replace('"', "'")


def dbc_message_name(m: Message, node: int) -> str:
    return f"{m.name}_n{node}"


def gen_dbc(spec: Spec, dbc_nodes: int, fd: bool) -> str:
    joints = [f"joint{n}" for n in range(1, dbc_nodes + 1)]
    o: list[str] = []
    w = o.append
    w(f'VERSION "{spec.name} {spec.major}.{spec.minor} spec 0x{spec.hash:08x} '
      f'{"CAN FD" if fd else "classic CAN"}"')
    w("")
    w("NS_ :")
    for ns in ("NS_DESC_", "CM_", "BA_DEF_", "BA_", "VAL_", "CAT_DEF_", "CAT_", "FILTER",
               "BA_DEF_DEF_", "EV_DATA_", "ENVVAR_DATA_", "SGTYPE_", "SGTYPE_VAL_",
               "BA_DEF_SGTYPE_", "BA_SGTYPE_", "SIG_TYPE_REF_", "VAL_TABLE_", "SIG_GROUP_",
               "SIG_VALTYPE_", "SIGTYPE_VALTYPE_", "BO_TX_BU_", "BA_DEF_REL_", "BA_REL_",
               "BA_DEF_DEF_REL_", "BU_SG_REL_", "BU_EV_REL_", "BU_BO_REL_", "SG_MUL_VAL_"):
        w(f"\t{ns}")
    w("")
    w("BS_:")
    w("")
    w("BU_: host " + " ".join(joints))
    w("")
    frames = []  # (id, message, node)
    for m in spec.messages:
        for node in m.node_list(dbc_nodes):
            frames.append((m.function << 6 | node, m, node))
    for cid, m, node in frames:
        length = m.fd_length if fd else m.classic_length
        tx = "host" if m.direction == "host->joint" else f"joint{node}"
        rx = (",".join(joints) if node == 0 else f"joint{node}") if m.direction == "host->joint" \
            else "host"
        w(f"BO_ {cid} {dbc_message_name(m, node)}: {length} {tx}")
        for s in m.signals:
            if s.fd_only and not fd:
                continue
            f = s.field
            sign = "-" if f.signed else "+"
            w(f' SG_ {s.name} : {s.start}|{f.length}@1{sign} ({fmt_num(f.scale)},'
              f'{fmt_num(f.offset)}) [{fmt_num(f.physical_min)}|{fmt_num(f.physical_max)}] '
              f'"{_dbc_str(f.unit)}" {rx}')
        w("")
    for cid, m, node in frames:
        w(f'CM_ BO_ {cid} "{_dbc_str(m.description)}";')
        for s in m.signals:
            if s.fd_only and not fd:
                continue
            w(f'CM_ SG_ {cid} {s.name} "{_dbc_str(s.description)}";')
    w('BA_DEF_ BO_ "GenMsgCycleTime" INT 0 65535;')
    w('BA_DEF_ BO_ "VFrameFormat" ENUM "StandardCAN","ExtendedCAN","reserved","J1939PG",'
      '"reserved","reserved","reserved","reserved","reserved","reserved","reserved","reserved",'
      '"reserved","reserved","StandardCAN_FD","ExtendedCAN_FD";')
    w('BA_DEF_ "BusType" STRING ;')
    w('BA_DEF_ "ProtocolVersion" STRING ;')
    w('BA_DEF_DEF_ "GenMsgCycleTime" 0;')
    w('BA_DEF_DEF_ "VFrameFormat" "StandardCAN";')
    w('BA_DEF_DEF_ "BusType" "CAN";')
    w('BA_DEF_DEF_ "ProtocolVersion" "";')
    w(f'BA_ "BusType" "{"CAN FD" if fd else "CAN"}";')
    w(f'BA_ "ProtocolVersion" "{spec.major}.{spec.minor}";')
    for cid, m, node in frames:
        if m.rate_hz:
            w(f'BA_ "GenMsgCycleTime" BO_ {cid} {max(1, round(1000 / m.rate_hz))};')
        if fd:
            w(f'BA_ "VFrameFormat" BO_ {cid} 14;')
    for cid, m, node in frames:
        for s in m.signals:
            if s.field.enum and not (s.fd_only and not fd):
                vals = " ".join(f'{v.value} "{v.name}"' for v in s.field.enum.values)
                w(f"VAL_ {cid} {s.name} {vals} ;")
    for cid, m, node in frames:
        for s in m.signals:
            if s.field.type == "float32" and not (s.fd_only and not fd):
                w(f"SIG_VALTYPE_ {cid} {s.name} : 1;")
    w("")
    return "\n".join(o)


# ------------------------------------------------------------------------------------------------
# Markdown reference
# ------------------------------------------------------------------------------------------------

def _md(s: str) -> str:
    return s.replace("|", "\\|")


def _type_text(f: Field) -> str:
    if f.type == "scaled":
        return f"{'int' if f.signed else 'uint'}{f.length}, scaled"
    if f.type == "integer":
        return f"{'int' if f.signed else 'uint'}{f.length}"
    if f.type == "enum":
        return f"enum `{f.enum.name}`"
    return f.type


def gen_reference_section(spec: Spec) -> str:
    b = spec.bus
    o: list[str] = []
    w = o.append
    w(BEGIN_MARK)
    w("<!-- Do not edit this section: it is generated from firmware/protocol/spec/joint_protocol.toml."
      " Refresh it with")
    w(f"     {REFRESH_HINT} -->")
    w("")
    w(f"Protocol `{spec.name}` version **{spec.major}.{spec.minor}**, spec hash "
      f"`0x{spec.hash:08x}`. Identifier = `(function << 6) | node`, node 1..63, 0 = broadcast. "
      f"All signals little-endian (Intel); physical = raw * scale + offset.")
    w("")
    w("### Messages")
    w("")
    w("| function | id | message | direction | nodes | classic bytes | FD bytes | rate | classic bits | FD us at 1/5 Mbit/s |")
    w("|---:|---|---|---|---|---:|---:|---|---:|---:|")
    for m in spec.messages:
        base = m.function << 6
        ident = {"unicast": f"0x{base:03X}+node", "broadcast": f"0x{base:03X}",
                 "any": f"0x{base:03X}+node"}[m.nodes]
        rate = f"{m.rate_hz} Hz" if m.rate_hz else "event"
        w(f"| {m.function} | {ident} | [`{m.name}`](#{m.name}) | {m.direction} | "
          f"{m.nodes} | {m.classic_length} | {m.fd_length} | {rate} | "
          f"{classic_frame_bits(m.classic_length)} | "
          f"{fd_frame_time_us(m.fd_length, 1_000_000, 5_000_000):.1f} |")
    w("")
    w("Function codes not listed are reserved: a frame with one is `unknown_id`. `rate` is the "
      "nominal rate the bus-load figures use.")
    w("")
    for m in spec.messages:
        w(f"#### {m.name}")
        w("")
        w(f"Function {m.function}, {m.direction}, nodes: {m.nodes}; length {m.classic_length} on "
          f"classic CAN, {m.fd_length} on CAN FD (bytes). {m.description}")
        w("")
        w(f"Sent: {m.transmit}.")
        w("")
        if not m.signals:
            w("No signals (a frame of length 0).")
            w("")
            continue
        w("| bits | signal | type | scale | offset | min | max | unit | layout | description |")
        w("|---|---|---|---:|---:|---:|---:|---|---|---|")
        for s in m.signals:
            f = s.field
            scale = fmt_num(f.scale) if f.type == "scaled" else ""
            offset = fmt_num(f.offset) if f.type == "scaled" else ""
            enum_vals = (" (" + ", ".join(f"{v.value} {v.name}" for v in f.enum.values) + ")"
                         if f.enum else "")
            w(f"| {s.start}..{s.start + f.length - 1} | `{s.name}` | {_type_text(f)} | {scale} | "
              f"{offset} | {fmt_num(f.physical_min)} | {fmt_num(f.physical_max)} | {_md(f.unit)} | "
              f"{'FD only' if s.fd_only else 'classic + FD'} | {_md(s.description)}{enum_vals} |")
        w("")
    w("### Enumerations")
    w("")
    for e in spec.enums.values():
        w(f"**`{e.name}`**: {e.description}")
        w("")
        w("| value | name | meaning |")
        w("|---:|---|---|")
        for v in e.values:
            w(f"| {v.value} | `{v.name}` | {_md(v.description)} |")
        w("")
    w("### Parameters")
    w("")
    w("Read with `param_read`, written with `param_write` (the type must match, the value must be "
      "within min..max, read-only ones refuse); both are answered by `param_response`.")
    w("")
    w("| id | name | type | access | min | max | unit | description |")
    w("|---:|---|---|---|---:|---:|---|---|")
    for q in spec.parameters:
        w(f"| {q.id} | `{q.name}` | {q.type} | {'rw' if q.writable else 'ro'} | {fmt_num(q.min)} | "
          f"{fmt_num(q.max)} | {_md(q.unit)} | {_md(q.description)} |")
    w("")
    w("### Errors")
    w("")
    w(spec.error_answer)
    w("")
    bl = bus_load(spec)
    cmd, tel = spec.message(b["command_message"]), spec.message(b["telemetry_message"])
    slots, classic_slots = command_slots(cmd)
    cb = b["classic_bitrate"]
    w("### Bus load")
    w("")
    w(f"Worst-case bit stuffing, 11-bit ids, interframe space included (the formulas are "
      f"derived in docs/PROTOCOL.md and implemented in protocol/bus_timing.hpp). At "
      f"{b['rate_hz']} Hz:")
    w("")
    w("| target | frames per period | time per period | load | target |")
    w("|---|---|---:|---:|---:|")
    w(f"| classic {cb // 1_000_000} Mbit/s, per joint | `{tel.name}` ({tel.classic_length} bytes, "
      f"{bl.classic_telemetry_bits} bits) + 1/{classic_slots} `{cmd.name}` ({cmd.classic_length} "
      f"bytes, {classic_frame_bits(cmd.classic_length)} bits) | "
      f"{bl.classic_telemetry_bits + bl.classic_command_bits:.2f} us | {bl.classic_percent:.3f} % | "
      f"{fmt_num(b['classic_target_percent'])} % |")
    frames = -(-b['fd_joints'] // slots)
    w(f"| CAN FD {b['fd_arbitration_bitrate'] // 1_000_000}/{b['fd_data_bitrate'] // 1_000_000} "
      f"Mbit/s, {b['fd_joints']} joints | {b['fd_joints']} x `{tel.name}` ({tel.fd_length} bytes, "
      f"{fd_frame_time_us(tel.fd_length, b['fd_arbitration_bitrate'], b['fd_data_bitrate']):.1f} us)"
      f" + {frames} x `{cmd.name}` ({cmd.fd_length} bytes, "
      f"{fd_frame_time_us(cmd.fd_length, b['fd_arbitration_bitrate'], b['fd_data_bitrate']):.1f} us) | "
      f"{bl.fd_telemetry_us + bl.fd_command_us:.1f} us | {bl.fd_percent:.2f} % | "
      f"{fmt_num(b['fd_target_percent'])} % |")
    w("")
    single = spec.message("torque_setpoint")
    w(f"Commanding each joint with its own `{single.name}` instead would cost "
      f"{100 * (classic_frame_bits(tel.classic_length) + classic_frame_bits(single.classic_length)) * b['rate_hz'] / cb:.1f} % "
      f"per joint on classic CAN: hence the grouped frame.")
    w("")
    # The whole bus, everything periodic at its nominal rate.
    arb, data = b["fd_arbitration_bitrate"], b["fd_data_bitrate"]
    columns = [("classic", 4), ("classic", 6), ("FD", 6), ("FD", 12)]
    periodic = [m for m in spec.messages if m.rate_hz and not m.name.startswith("raw_")
                and m.name != single.name and m.name != "position_setpoint"]

    def frames_per_s(m: Message, joints: int) -> float:
        if m.name == cmd.name:
            per_frame = classic_slots if bus == "classic" else slots
            return -(-joints // per_frame) * m.rate_hz
        if m.nodes != "unicast":
            return m.rate_hz  # one broadcast for all
        return joints * m.rate_hz

    w("The whole bus with every periodic message at its nominal rate (torque mode, raw stream "
      "off; load in % of the bus):")
    w("")
    w("| message | rate | " + " | ".join(f"{bus} {n} joints" for bus, n in columns) + " |")
    w("|---|---:|" + "---:|" * len(columns))
    totals = [0.0] * len(columns)
    for m in periodic:
        cells = []
        for i, (bus, n) in enumerate(columns):
            t = (classic_frame_bits(m.classic_length) * 1e6 / cb if bus == "classic"
                 else fd_frame_time_us(m.fd_length, arb, data))
            load = 100 * frames_per_s(m, n) * t / 1e6
            totals[i] += load
            cells.append(f"{load:.2f}")
        w(f"| `{m.name}` | {m.rate_hz} Hz | " + " | ".join(cells) + " |")
    w("| **total** | | " + " | ".join(f"**{t:.1f}**" for t in totals) + " |")
    w("")
    w("Above 100 % the configuration does not fit: 6 joints at 1 kHz need CAN FD (or 500 Hz "
      "telemetry on classic CAN).")
    w("")
    raw = [m for m in spec.messages if m.name.startswith("raw_")]
    raw_c = sum(classic_frame_bits(m.classic_length) for m in raw) * 1000 / 1e6 * 100
    raw_f = fd_frame_time_us(spec.message("raw_tick").fd_length, arb, data) * 1000 / 1e6 * 100
    w(f"The raw tick stream at 1 kHz adds {raw_c:.1f} % per joint on classic CAN (three frames) "
      f"and {raw_f:.2f} % on CAN FD (one `raw_tick` frame of "
      f"{spec.message('raw_tick').fd_length} bytes): one joint at a time.")
    w(END_MARK)
    return "\n".join(o) + "\n"


def gen_reference(spec: Spec) -> str:
    return (f"# {spec.name} protocol reference (generated)\n\n"
            f"Generated from `firmware/protocol/spec/joint_protocol.toml`; the design and the "
            f"derivations are in `docs/PROTOCOL.md`, which carries this same section.\n\n"
            + gen_reference_section(spec))


def extract_section(text: str) -> str | None:
    a, b = text.find(BEGIN_MARK), text.find(END_MARK)
    if a < 0 or b < a:
        return None
    return text[a:b + len(END_MARK)] + "\n"


# ------------------------------------------------------------------------------------------------
# Main
# ------------------------------------------------------------------------------------------------

def write_if_changed(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--spec", type=Path,
                    default=Path(__file__).resolve().parent / "spec" / "joint_protocol.toml")
    ap.add_argument("--out-dir", type=Path)
    ap.add_argument("--dbc-nodes", type=int, default=6,
                    help="joints 1..N the DBC lists (the protocol allows 63)")
    ap.add_argument("--update-docs", type=Path, metavar="PROTOCOL_MD")
    ap.add_argument("--check-docs", type=Path, metavar="PROTOCOL_MD")
    args = ap.parse_args(argv)
    _self_check_timing()
    try:
        spec = load_spec(args.spec)
    except SpecError as e:
        print(f"{args.spec}: spec error: {e}", file=sys.stderr)
        return 2
    if not 1 <= args.dbc_nodes <= 63:
        print("--dbc-nodes must be 1..63", file=sys.stderr)
        return 2
    section = gen_reference_section(spec)
    if args.out_dir:
        out = args.out_dir
        write_if_changed(out / "protocol" / "joint_protocol.hpp", gen_cpp(spec))
        write_if_changed(out / "joint_protocol.dbc", gen_dbc(spec, args.dbc_nodes, fd=False))
        write_if_changed(out / "joint_protocol_fd.dbc", gen_dbc(spec, args.dbc_nodes, fd=True))
        write_if_changed(out / "PROTOCOL_REFERENCE.md", gen_reference(spec))
    if args.update_docs:
        text = args.update_docs.read_text(encoding="utf-8")
        a, b = text.find(BEGIN_MARK), text.find(END_MARK)
        if a < 0 or b < a:
            print(f"{args.update_docs}: no generated section markers", file=sys.stderr)
            return 1
        end = b + len(END_MARK)
        if text[end:end + 1] == "\n":
            end += 1
        write_if_changed(args.update_docs, text[:a] + section + text[end:])
    if args.check_docs:
        current = extract_section(args.check_docs.read_text(encoding="utf-8"))
        if current != section:
            print(f"{args.check_docs}: the generated protocol reference is stale.\n"
                  f"Refresh it with: {REFRESH_HINT}", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
