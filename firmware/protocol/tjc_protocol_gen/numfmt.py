"""Numbers as the spec author wrote them, and their C++ spellings."""

from __future__ import annotations

import struct
from decimal import Decimal

from .errors import SpecError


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
