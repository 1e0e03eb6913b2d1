// How long a CAN frame occupies the bus: worst-case bit counts (every stuffable run of four equal
// bits followed by a stuff bit) and the resulting time at a nominal and an FD data bitrate. The
// one definition in the project: the virtual bus serialises frames with it, busload and the
// protocol's bus-load tests use it, and the protocol generator's Markdown tables are checked
// against it (tests/protocol/check_frame_bits.py). docs/PROTOCOL.md derives the same numbers.
//
// Classic frame, n data bytes (0 for a remote frame):
//   standard: SOF 1 + ID 11 + RTR 1 + IDE 1 + r0 1 + DLC 4 + data 8n + CRC 15           = 34 + 8n
//   extended: SOF 1 + ID 11 + SRR 1 + IDE 1 + ID 18 + RTR 1 + r1 1 + r0 1 + DLC 4
//             + data 8n + CRC 15                                                          = 54 + 8n
//   those bits are stuffable: worst case floor((bits - 1) / 4) stuff bits;
//   then CRC delimiter 1 + ACK slot 1 + ACK delimiter 1 + EOF 7 + interframe space 3      = 13.
//   (Standard, 8 bytes: 98 + 24 + 13 = 135 bits, the usual "44 + 8n + 3 + stuff".)
// CAN FD frame (ISO 11898-1:2015), n data bytes padded to the next FD length:
//   arbitration: standard SOF 1 + ID 11 + RRS 1 + IDE 1 + FDF 1 + res 1 + BRS 1           = 17
//                extended SOF 1 + ID 11 + SRR 1 + IDE 1 + ID 18 + RRS 1 + FDF 1 + res 1
//                + BRS 1                                                                  = 36
//   data phase:  ESI 1 + DLC 4 + data 8n                                                  = 5 + 8n
//   dynamic stuffing, worst case, over arbitration + data phase: floor((bits - 1) / 4); a stuff
//   bit follows bits 5, 9, 13, ...: those after the last arbitration bit (BRS) are sent after
//   the switch, so floor((arbitration - 2) / 4) fall in the arbitration phase (3 standard, 8
//   extended);
//   CRC field:   stuff count 4 + CRC 17 (n <= 16) or 21, plus 6 or 7 fixed stuff bits;
//   tail as classic: 13.
//   With BRS the data phase and the CRC field run at the data bitrate (the switch points, inside
//   the BRS bit and the CRC delimiter, are counted whole at the nominal rate: an upper bound);
//   without BRS, all bits are nominal.
#pragma once

#include <cstdint>

#include "hal/can_port.hpp"

namespace tjc::hal {

struct CanFrameBits {
  uint32_t nominal = 0;  // bits at the nominal (arbitration) bitrate
  uint32_t data = 0;     // bits at the FD data bitrate (0 unless FD with BRS)
  constexpr uint32_t total() const { return nominal + data; }
};

// The layout a frame's bit count depends on, besides its payload length.
struct CanFrameFormat {
  bool extended = false;  // 29-bit identifier
  bool fd = false;
  bool brs = false;  // FD only: the data phase at the data bitrate
};

// Worst-case bits of a frame carrying `payload_bytes`, interframe space included. An FD payload
// is padded to the next FD length; a length above 64 counts as 64 (classic frames are assumed
// valid: at most 8 bytes).
constexpr CanFrameBits worst_case_frame_bits(uint32_t payload_bytes, CanFrameFormat format) {
  constexpr uint32_t kTail = 13;  // CRC delimiter, ACK slot and delimiter, EOF, interframe space
  const uint32_t n = payload_bytes <= kCanFdMaxLength ? payload_bytes : kCanFdMaxLength;
  if (!format.fd) {
    const uint32_t stuffable = (format.extended ? 54u : 34u) + 8u * n;
    return {stuffable + (stuffable - 1) / 4 + kTail, 0};
  }
  const uint32_t padded = round_up_fd_length(static_cast<uint8_t>(n));
  const uint32_t arbitration = format.extended ? 36u : 17u;
  const uint32_t data_phase = 5u + 8u * padded;
  const uint32_t stuff_total = (arbitration + data_phase - 1) / 4;
  const uint32_t stuff_arbitration = (arbitration - 2) / 4;
  const uint32_t crc_field = padded <= 16 ? 4u + 17u + 6u : 4u + 21u + 7u;
  const uint32_t nominal = arbitration + stuff_arbitration + kTail;
  const uint32_t data = data_phase + (stuff_total - stuff_arbitration) + crc_field;
  if (format.brs) return {nominal, data};
  return {nominal + data, 0};
}

// The same for a frame as a port sees it. The frame is assumed valid (validate_frame).
constexpr CanFrameBits worst_case_frame_bits(const CanFrame& f) {
  return worst_case_frame_bits(f.remote ? 0u : f.length, {f.extended, f.fd, f.brs});
}

// Time on the bus in nanoseconds (rounded up) at `nominal_bps` and, for the data phase of an FD
// frame with BRS, `data_bps` (0: the nominal bitrate). A nominal bitrate of 0 is an ideal bus on
// which frames take no time.
constexpr uint64_t frame_time_ns(CanFrameBits bits, uint32_t nominal_bps, uint32_t data_bps) {
  if (nominal_bps == 0) return 0;
  if (data_bps == 0) data_bps = nominal_bps;
  const auto ns = [](uint64_t b, uint64_t bps) { return (b * 1'000'000'000u + bps - 1) / bps; };
  return ns(bits.nominal, nominal_bps) + ns(bits.data, data_bps);
}

constexpr uint64_t frame_time_ns(const CanFrame& f, uint32_t nominal_bps, uint32_t data_bps) {
  return frame_time_ns(worst_case_frame_bits(f), nominal_bps, data_bps);
}

// The same in (unrounded) microseconds, for bus-load budgets.
constexpr double frame_time_us(CanFrameBits bits, uint32_t nominal_bps, uint32_t data_bps) {
  if (nominal_bps == 0) return 0.0;
  if (data_bps == 0) data_bps = nominal_bps;
  return bits.nominal * 1e6 / nominal_bps + bits.data * 1e6 / data_bps;
}

}  // namespace tjc::hal
