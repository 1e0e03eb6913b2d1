"""The DBC files, classic CAN and CAN FD."""

from __future__ import annotations

from .model import Message, Spec
from .numfmt import fmt_num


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
