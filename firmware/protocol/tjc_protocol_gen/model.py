"""The spec model: enums, messages with their fields and signals, parameters."""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from .errors import SpecError
from .numfmt import camel, cpp_float, cpp_int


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
