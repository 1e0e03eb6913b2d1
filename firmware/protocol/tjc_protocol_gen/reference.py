"""The Markdown protocol reference (PROTOCOL_REFERENCE.md and docs/PROTOCOL.md's section)."""

from __future__ import annotations

from .bus_timing import bus_load, classic_frame_bits, command_slots, fd_frame_time_us
from .model import Field, Message, Spec
from .numfmt import fmt_num


BEGIN_MARK = "<!-- BEGIN GENERATED PROTOCOL REFERENCE (firmware/protocol/generate.py) -->"
END_MARK = "<!-- END GENERATED PROTOCOL REFERENCE -->"
REFRESH_HINT = ("cmake --build --preset host --target protocol_update_docs   (or: python3 "
                "firmware/protocol/generate.py --update-docs docs/PROTOCOL.md)")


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


def _md_messages(spec: Spec) -> list[str]:
    o: list[str] = []
    w = o.append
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
    return o


def _md_enums_parameters(spec: Spec) -> list[str]:
    o: list[str] = []
    w = o.append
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
    return o


def _md_bus_load(spec: Spec) -> list[str]:
    b = spec.bus
    o: list[str] = []
    w = o.append
    bl = bus_load(spec)
    cmd, tel = spec.message(b["command_message"]), spec.message(b["telemetry_message"])
    slots, classic_slots = command_slots(cmd)
    cb = b["classic_bitrate"]
    w("### Bus load")
    w("")
    w(f"Worst-case bit stuffing, 11-bit ids, interframe space included (the formulas are "
      f"derived in docs/PROTOCOL.md and implemented in hal/can_frame_time.hpp). At "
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
    return o


def gen_reference_section(spec: Spec) -> str:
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
    o += _md_messages(spec) + _md_enums_parameters(spec) + _md_bus_load(spec)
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
