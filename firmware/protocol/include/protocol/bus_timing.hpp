// Worst-case frame lengths and times on the wire, for bus-load budgets (docs/PROTOCOL.md derives
// them; the generator implements the same formulas and refuses a spec that misses the targets).
// All for 11-bit identifiers, data frames, worst-case bit stuffing, interframe space included.
#pragma once

#include <cstddef>
#include <cstdint>

#include "protocol/codec_support.hpp"

namespace tjc::protocol {

// Classic CAN: SOF 1 + id 11 + RTR 1 + IDE 1 + r0 1 + DLC 4 + data 8n + CRC 15 + CRC delimiter 1
// + ACK 2 + EOF 7 + IFS 3 = 47 + 8n bits, of which the 34 + 8n from SOF to the end of the CRC are
// stuffed: at most one stuff bit after the first 5 and then after every 4 more, floor((34+8n-1)/4).
// Returns 0 for n > 8.
constexpr unsigned classic_frame_bits(std::size_t payload_bytes) noexcept {
  if (payload_bytes > 8) return 0;
  const auto n = static_cast<unsigned>(payload_bytes);
  return 47u + 8u * n + (34u + 8u * n - 1u) / 4u;
}

constexpr double classic_frame_time_us(std::size_t payload_bytes, uint32_t bitrate) noexcept {
  return bitrate == 0 ? 0.0 : classic_frame_bits(payload_bytes) * 1e6 / bitrate;
}

// CAN FD with bit-rate switch. The payload is padded to the next FD length (fd_padded_length).
// Dynamically stuffed: SOF .. the end of the data field, 22 + 8n bits (SOF 1, id 11, RRS 1, IDE 1,
// FDF 1, res 1, BRS 1, ESI 1, DLC 4, data 8n): at most floor((22+8n-1)/4) stuff bits, of which at
// most 3 fall before the bit-rate switch (after bits 5, 9, 13).
// Nominal (arbitration) rate: SOF..BRS 17 + 3 stuff + CRC delimiter 1 + ACK 2 + EOF 7 + IFS 3 = 33
// (the BRS and CRC delimiter bits, which switch the rate half-way, are counted whole at the slow
// rate: an upper bound).
// Data rate: ESI 1 + DLC 4 + 8n + the other stuff bits + stuff count 4 + CRC (17 up to 16 bytes,
// 21 above) + fixed stuff bits (6 with CRC-17, 7 with CRC-21).
constexpr unsigned fd_arbitration_bits(std::size_t /*payload_bytes*/) noexcept {
  return 33u;
}

constexpr unsigned fd_data_bits(std::size_t payload_bytes) noexcept {
  const std::size_t padded = fd_padded_length(payload_bytes);
  if (payload_bytes > kMaxFdLength) return 0;
  const auto n = static_cast<unsigned>(padded);
  const unsigned dynamic_stuff = (22u + 8u * n - 1u) / 4u;
  const unsigned crc = n <= 16 ? 17u : 21u;
  const unsigned fixed_stuff = n <= 16 ? 6u : 7u;
  return 5u + 8u * n + (dynamic_stuff - 3u) + 4u + crc + fixed_stuff;
}

// Returns 0 for n > 64 or a zero bitrate.
constexpr double fd_frame_time_us(std::size_t payload_bytes, uint32_t arbitration_bitrate,
                                  uint32_t data_bitrate) noexcept {
  if (payload_bytes > kMaxFdLength || arbitration_bitrate == 0 || data_bitrate == 0) return 0.0;
  return fd_arbitration_bits(payload_bytes) * 1e6 / arbitration_bitrate +
         fd_data_bits(payload_bytes) * 1e6 / data_bitrate;
}

}  // namespace tjc::protocol
