"""Loading the TOML spec and checking every rule it must follow."""

from __future__ import annotations

import json
import keyword
import re
import tomllib
from pathlib import Path

from .bus_timing import check_bus_load
from .errors import SpecError
from .model import (CPP_KEYWORDS, DIRECTIONS, FD_LENGTHS, FLOAT_EXACT_LIMIT, NODE_SCOPES,
                    RESERVED_FIELDS, SIGNAL_TYPES, Enum, EnumValue, Field, Message, Parameter,
                    Signal, Spec)
from .numfmt import dec, f32, fmt_num, fnv1a32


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
