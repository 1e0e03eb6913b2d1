"""The C++ codec header (protocol/joint_protocol.hpp)."""

from __future__ import annotations

from .bus_timing import bus_load
from .model import DIRECTIONS, Enum, Field, Message, Signal, Spec
from .numfmt import camel, cpp_double, cpp_float, cpp_int, fmt_num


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


def _preamble(spec: Spec) -> list[str]:
    return [
        "// Generated by firmware/protocol/generate.py from spec/joint_protocol.toml. Do not edit:",
        f"// edit the spec and rebuild. Protocol {spec.name} {spec.major}.{spec.minor}, "
        f"spec hash 0x{spec.hash:08x}.",
        "//",
        "// Per message: a struct of physical values, encode() (rejects out-of-range values and NaN,",
        "// writes the frame only when everything is valid), decode() (leaves *out untouched unless",
        "// ok). decode_frame() dispatches a received frame to visitor.on(const Msg&, uint8_t node).",
        "// No heap, no exceptions, everything noexcept and constexpr. What is the same for every",
        "// spec (table types, dispatch, bit packing) is hand-written in protocol/codec_support.hpp",
        "// and protocol/codec_lookup.hpp.",
        "#pragma once",
        "",
        "#include <array>",
        "#include <bit>",
        "#include <cstddef>",
        "#include <cstdint>",
        "#include <span>",
        "#include <string_view>",
        "",
        '#include "protocol/codec_support.hpp"',
        "",
        "namespace tjc::protocol {",
        "",
        f"inline constexpr std::string_view kProtocolName = \"{spec.name}\";",
        f"inline constexpr uint8_t kProtocolVersionMajor = {spec.major};",
        f"inline constexpr uint8_t kProtocolVersionMinor = {spec.minor};",
        f"inline constexpr uint32_t kSpecHash = 0x{spec.hash:08x}u;",
    ]


def _enum(e: Enum) -> list[str]:
    o = ["", *_comment(e.description), f"enum class {e.cpp} : uint8_t {{"]
    for v in e.values:
        o.append(f"  {v.name} = {v.value},  // {v.description}" if v.description
                 else f"  {v.name} = {v.value},")
    o += ["};", f"constexpr bool is_valid({e.cpp} v) noexcept {{", "  switch (v) {"]
    o += [f"    case {e.cpp}::{v.name}:" for v in e.values]
    o += ["      return true;", "  }", "  return false;", "}",
          f"constexpr std::string_view to_string({e.cpp} v) noexcept {{", "  switch (v) {"]
    o += [f"    case {e.cpp}::{v.name}: return \"{v.name}\";" for v in e.values]
    o += ["  }", "  return \"?\";", "}"]
    return o


def _message_struct(m: Message) -> list[str]:
    o = ["", *_comment(f"{m.name}: function {m.function}, {m.direction}, nodes {m.nodes}, "
                       f"{m.classic_length} bytes classic, {m.fd_length} FD. {m.description} "
                       f"Sent: {m.transmit}.")]
    w = o.append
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
    o += ["  static constexpr uint32_t can_id(uint8_t node) noexcept {",
          "    return make_can_id(kFunction, node);", "  }",
          "  static constexpr bool node_allowed(uint8_t node) noexcept {",
          "    return node_in_scope(kNodes, node);", "  }"]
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
    o += ["", f"  friend constexpr bool operator==(const {m.cpp}&, const {m.cpp}&) = default;", "};"]
    return o


def _encode(m: Message) -> list[str]:
    o = ["", f"constexpr EncodeStatus encode(const {m.cpp}& m, std::span<uint8_t> out, bool fd,",
         "                              uint8_t* length) noexcept {"]
    w = o.append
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
    for s in m.signals:
        if not s.fd_only:
            w(f"  detail::put_bits(d, {s.start}, {s.length}, {_encode_bits(s.field, s.access)});")
    fd_sigs = [s for s in m.signals if s.fd_only]
    if fd_sigs:
        w("  if (fd) {")
        for s in fd_sigs:
            w(f"    detail::put_bits(d, {s.start}, {s.length}, "
              f"{_encode_bits(s.field, s.access)});")
        w("  }")
    o += ["  if (length != nullptr) *length = n;", "  return EncodeStatus::ok;", "}"]
    return o


def _decode(m: Message) -> list[str]:
    o = ["", f"constexpr DecodeStatus decode(std::span<const uint8_t> data, {m.cpp}* out) noexcept {{"]
    w = o.append
    if m.has_fd_layout:
        w(f"  if (data.size() != {m.cpp}::kClassicLength && data.size() != {m.cpp}::kFdLength) {{")
        w("    return DecodeStatus::wrong_length;")
        w("  }")
        w(f"  const bool fd = data.size() == {m.cpp}::kFdLength;")
    else:
        w(f"  if (data.size() != {m.cpp}::kClassicLength) return DecodeStatus::wrong_length;")
    w(f"  {m.cpp} m{{}};")
    for s in m.signals:
        if not s.fd_only:
            o.extend(_decode_lines(s.field, s, "  "))
    fd_sigs = [s for s in m.signals if s.fd_only]
    if fd_sigs:
        w("  if (fd) {")
        for s in fd_sigs:
            o.extend(_decode_lines(s.field, s, "    "))
        w("  }")
        w("  m.fd = fd;")
    o += ["  if (out != nullptr) *out = m;", "  return DecodeStatus::ok;", "}"]
    return o


def _reflection(m: Message) -> list[str]:
    o = ["", f"// Signal i of {m.name} (i < kSignalCount, kSignals[kFirstSignal + i]) as a double.",
         f"constexpr double get_signal(const {m.cpp}& m, std::size_t i) noexcept {{"]
    if not m.signals:
        o += ["  static_cast<void>(m);", "  static_cast<void>(i);"]
    else:
        o.append("  switch (i) {")
        o += [f"    case {i}: return {_signal_get(s)};" for i, s in enumerate(m.signals)]
        o += ["    default: break;", "  }"]
    o += ["  return 0.0;", "}",
          "// Sets signal i from a double (integers saturate to their C++ type, NaN gives 0); no",
          "// range check: that is encode()'s job. False for i >= kSignalCount.",
          f"constexpr bool set_signal({m.cpp}& m, std::size_t i, double v) noexcept {{"]
    if not m.signals:
        o += ["  static_cast<void>(m);", "  static_cast<void>(i);", "  static_cast<void>(v);"]
    else:
        o.append("  switch (i) {")
        o += [f"    case {i}: {_signal_set(s)} return true;" for i, s in enumerate(m.signals)]
        o += ["    default: break;", "  }"]
    o += ["  return false;", "}"]
    return o


_SIGNAL_TYPES = {"scaled": "scaled", "integer": "integer", "enum": "enumeration", "bool": "boolean",
                 "float32": "float32"}


def _tables(spec: Spec) -> list[str]:
    o = ["", "// ---- Tables " + "-" * 86, "",
         "using AllMessages = MessageList<" + ", ".join(m.cpp for m in spec.messages) + ">;", "",
         f"inline constexpr std::array<MessageInfo, {len(spec.messages)}> kMessages{{{{"]
    for m in spec.messages:
        o.append(f"    {{\"{m.name}\", {m.function}, Direction::{DIRECTIONS[m.direction]}, "
                 f"NodeScope::{m.nodes}, {m.classic_length}, {m.fd_length}, {m.rate_hz}, "
                 f"{m.first_signal}, {len(m.signals)}}},")
    o += ["}};", ""]
    sigs = spec.signals
    o.append(f"inline constexpr std::array<SignalInfo, {len(sigs)}> kSignals{{{{")
    for s in sigs:
        f = s.field
        rmin, rmax = (0, 0) if f.type == "float32" else (f.raw_min, f.raw_max)
        o.append(f"    {{\"{s.message.name}\", \"{s.name}\", {s.message.function}, {s.start}, "
                 f"{f.length}, true, {'true' if f.signed else 'false'}, "
                 f"SignalType::{_SIGNAL_TYPES[f.type]}, {'true' if s.fd_only else 'false'}, "
                 f"{cpp_double(f.scale)}, {cpp_double(f.offset)}, {cpp_double(f.physical_min)}, "
                 f"{cpp_double(f.physical_max)}, {cpp_int(rmin)}, {cpp_int(rmax)}, "
                 f"\"{f.unit}\", \"{f.enum.name if f.enum else ''}\"}},")
    o += ["}};", ""]
    evs = [(e, v) for e in spec.enums.values() for v in e.values]
    o.append(f"inline constexpr std::array<EnumValueInfo, {len(evs)}> kEnumValues{{{{")
    o += [f"    {{\"{e.name}\", \"{v.name}\", {v.value}}}," for e, v in evs]
    o.append("}};")
    return o


def _parameters(spec: Spec) -> list[str]:
    o = ["", "// ---- Parameters " + "-" * 82, "", "enum class ParamId : uint16_t {"]
    o += [f"  {q.name} = {q.id}," for q in spec.parameters]
    o += ["};", "",
          "struct ParamInfo {", "  uint16_t id;", "  std::string_view name;", "  ParamType type;",
          "  bool writable;", "  double min;", "  double max;", "  std::string_view unit;", "};",
          f"inline constexpr std::array<ParamInfo, {len(spec.parameters)}> kParameters{{{{"]
    for q in spec.parameters:
        o.append(f"    {{{q.id}, \"{q.name}\", ParamType::{q.type}, "
                 f"{'true' if q.writable else 'false'}, {cpp_double(q.min)}, {cpp_double(q.max)}, "
                 f"\"{q.unit}\"}},")
    o.append("}};")
    return o


def _bus_load_targets(spec: Spec) -> list[str]:
    bl = bus_load(spec)
    b = spec.bus
    return [
        "", "// ---- Bus-load targets (from [bus_load] in the spec) " + "-" * 46, "",
        "inline constexpr BusLoadTargets kBusLoadTargets{",
        f"    {b['classic_bitrate']}, {cpp_double(b['classic_target_percent'])}, "
        f"{b['fd_arbitration_bitrate']}, {b['fd_data_bitrate']}, {b['fd_joints']}, "
        f"{cpp_double(b['fd_target_percent'])}, {b['rate_hz']}, "
        f"{spec.message(b['command_message']).function}, "
        f"{spec.message(b['telemetry_message']).function}}};",
        f"// The generator computed: classic {bl.classic_percent:.4f} % per joint, "
        f"FD {bl.fd_percent:.4f} % for {b['fd_joints']} joints.",
    ]


def gen_cpp(spec: Spec) -> str:
    o = _preamble(spec)
    o += ["", "// ---- Enumerations " + "-" * 80]
    for e in spec.enums.values():
        o += _enum(e)
    o += ["", "// ---- Messages " + "-" * 84]
    for m in spec.messages:
        o += _message_struct(m) + _encode(m) + _decode(m) + _reflection(m)
    o += _tables(spec) + _parameters(spec) + _bus_load_targets(spec)
    o += ["", "}  // namespace tjc::protocol", "",
          "// find_message, find_parameter, decode_frame, for_each_message_type over the tables.",
          '#include "protocol/codec_lookup.hpp"', ""]
    return "\n".join(o)
