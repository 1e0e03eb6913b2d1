// The generated codec against the signal table, message by message and signal by signal:
// round trips at the edges of every range, rejection of everything outside them (with the output
// untouched), wrong lengths, enums, reserved bits, and golden frames that pin the bit layout.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "hal/can_port.hpp"
#include "protocol_test_support.hpp"

namespace {

using namespace tjc::protocol;
using namespace tjc::protocol::test;

constexpr uint8_t kFill = 0xA5;
constexpr uint8_t kLengthSentinel = 0xEE;

// Every message type, both layouts.
template <class F>
void for_each_layout(F&& f) {
  for_each_message_type([&](auto type) {
    f(type, false);
    f(type, true);
  });
}

// A message with every signal away from its default (to see that failed decodes leave it alone).
template <class Msg>
Msg distinctive() {
  Msg m{};
  const auto sigs = signals_of<Msg>();
  for (std::size_t i = 0; i < sigs.size(); ++i) {
    const SignalInfo& s = sigs[i];
    if (s.type == SignalType::float32) {
      set_signal(m, i, 1.25);
    } else if (s.type == SignalType::enumeration) {
      set_signal(m, i, static_cast<double>(enum_values(s).back()));
    } else {
      set_signal(m, i, physical(s, s.raw_max));
    }
  }
  if constexpr (has_fd_layout<Msg>()) m.fd = true;
  return m;
}

TEST(Codec, EverySignalRoundTripsAtItsEdgesAndInside) {
  int checked = 0;
  for_each_layout([&](auto type, bool fd) {
    using Msg = typename decltype(type)::type;
    const auto sigs = signals_of<Msg>();
    for (std::size_t i = 0; i < sigs.size(); ++i) {
      const SignalInfo& s = sigs[i];
      if (!in_layout(s, fd)) continue;
      std::vector<double> values;
      std::vector<uint64_t> fields;
      if (s.type == SignalType::float32) {
        for (const float v : float_edges(s)) {
          values.push_back(static_cast<double>(v));
          fields.push_back(std::bit_cast<uint32_t>(v));
        }
      } else {
        for (const int64_t r : sample_raws(s)) {
          values.push_back(physical(s, r));
          fields.push_back(as_field(r, s.length));
        }
      }
      for (std::size_t k = 0; k < values.size(); ++k) {
        SCOPED_TRACE(layout_name<Msg>(fd) + " " + std::string(s.name) + " = " +
                     std::to_string(values[k]));
        Msg m{};
        ASSERT_TRUE(set_signal(m, i, values[k]));
        std::array<uint8_t, kMaxFdLength> buf;
        buf.fill(kFill);
        uint8_t length = kLengthSentinel;
        ASSERT_EQ(encode(m, buf, fd, &length), EncodeStatus::ok);
        ASSERT_EQ(length, fd ? Msg::kFdLength : Msg::kClassicLength);
        const std::span<const uint8_t> frame(buf.data(), length);
        EXPECT_EQ(read_bits(frame, s.start, s.length), fields[k]);
        for (const unsigned b : reserved_bits<Msg>(fd)) {
          EXPECT_EQ(read_bits(frame, b, 1), 0u) << "reserved bit " << b;
        }
        for (std::size_t b = length; b < buf.size(); ++b) {
          ASSERT_EQ(buf[b], kFill) << "encode wrote beyond the frame";
        }
        Msg out = distinctive<Msg>();
        ASSERT_EQ(decode(frame, &out), DecodeStatus::ok);
        EXPECT_EQ(get_signal(out, i), values[k]);
        EXPECT_TRUE(out == as_decoded(m, fd));
        ++checked;
      }
    }
  });
  EXPECT_GT(checked, 300);
}

TEST(Codec, OutOfRangeNanAndInfinityAreRejectedAndNothingIsWritten) {
  int checked = 0;
  for_each_layout([&](auto type, bool fd) {
    using Msg = typename decltype(type)::type;
    const auto sigs = signals_of<Msg>();
    for (std::size_t i = 0; i < sigs.size(); ++i) {
      const SignalInfo& s = sigs[i];
      if (!in_layout(s, fd)) continue;
      std::vector<double> bad;
      if (s.type == SignalType::scaled || s.type == SignalType::float32) {
        const auto lo = static_cast<float>(s.min);
        const auto hi = static_cast<float>(s.max);
        const float inf = std::numeric_limits<float>::infinity();
        for (const float v : {std::nextafter(lo, -inf), std::nextafter(hi, inf),
                              std::numeric_limits<float>::quiet_NaN(), inf, -inf}) {
          bad.push_back(static_cast<double>(v));
        }
        if (s.type == SignalType::scaled) {
          bad.push_back(physical(s, s.raw_min - 1));  // one LSB beyond each end
          bad.push_back(physical(s, s.raw_max + 1));
        }
      } else if (s.type == SignalType::integer) {
        // Only values the C++ field can hold: the ranges narrower than the type.
        Msg probe{};
        set_signal(probe, i, -1e300);
        const double type_min = get_signal(probe, i);
        set_signal(probe, i, 1e300);
        const double type_max = get_signal(probe, i);
        if (s.min > type_min) bad.push_back(s.min - 1);
        if (s.max < type_max) bad.push_back(s.max + 1);
      } else if (s.type == SignalType::enumeration) {
        const auto values = enum_values(s);
        for (int v = 0; v < 256; ++v) {
          bool valid = false;
          for (const int64_t e : values) valid = valid || e == v;
          if (!valid) bad.push_back(v);
        }
      }
      for (const double v : bad) {
        SCOPED_TRACE(layout_name<Msg>(fd) + " " + std::string(s.name) + " = " + std::to_string(v));
        Msg m{};
        set_signal(m, i, v);
        std::array<uint8_t, kMaxFdLength> buf;
        buf.fill(kFill);
        uint8_t length = kLengthSentinel;
        ASSERT_EQ(encode(m, buf, fd, &length), EncodeStatus::out_of_range);
        EXPECT_EQ(length, kLengthSentinel);
        for (const uint8_t b : buf) ASSERT_EQ(b, kFill);
        ++checked;
      }
    }
  });
  EXPECT_GT(checked, 1000);
}

TEST(Codec, ClassicEncodeIgnoresFdOnlyFields) {
  TelemetryFast m;
  m.motor_torque_nm = std::numeric_limits<float>::quiet_NaN();  // not in the classic layout
  std::array<uint8_t, 8> buf{};
  uint8_t length = 0;
  EXPECT_EQ(encode(m, buf, false, &length), EncodeStatus::ok);
  EXPECT_EQ(length, TelemetryFast::kClassicLength);
  EXPECT_EQ(encode(m, buf, true, &length), EncodeStatus::buffer_too_small);
  std::array<uint8_t, 12> fd_buf{};
  EXPECT_EQ(encode(m, fd_buf, true, &length), EncodeStatus::out_of_range);
}

TEST(Codec, DecodeRejectsRawValuesOutsideTheRangeAndLeavesTheOutputAlone) {
  int checked = 0;
  for_each_layout([&](auto type, bool fd) {
    using Msg = typename decltype(type)::type;
    const uint8_t n = fd ? Msg::kFdLength : Msg::kClassicLength;
    std::array<uint8_t, kMaxFdLength> valid{};
    ASSERT_EQ(encode(Msg{}, valid, fd, nullptr), EncodeStatus::ok);
    for (const SignalInfo& s : signals_of<Msg>()) {
      if (!in_layout(s, fd)) continue;
      std::vector<std::pair<uint64_t, DecodeStatus>> bad;
      if (s.type == SignalType::float32) {
        const float inf = std::numeric_limits<float>::infinity();
        for (const float v : {std::numeric_limits<float>::quiet_NaN(), inf, -inf,
                              std::nextafter(static_cast<float>(s.max), inf),
                              std::nextafter(static_cast<float>(s.min), -inf)}) {
          bad.emplace_back(std::bit_cast<uint32_t>(v), DecodeStatus::out_of_range);
        }
        bad.emplace_back(0x7FC00001u, DecodeStatus::out_of_range);  // another NaN
      } else if (s.type == SignalType::enumeration) {
        const auto values = enum_values(s);
        for (int64_t r = 0; r <= field_max(s); ++r) {
          bool ok = false;
          for (const int64_t e : values) ok = ok || e == r;
          if (!ok) bad.emplace_back(as_field(r, s.length), DecodeStatus::bad_enum);
        }
      } else {
        if (s.raw_min > field_min(s)) {
          bad.emplace_back(as_field(s.raw_min - 1, s.length), DecodeStatus::out_of_range);
          bad.emplace_back(as_field(field_min(s), s.length), DecodeStatus::out_of_range);
        }
        if (s.raw_max < field_max(s)) {
          bad.emplace_back(as_field(s.raw_max + 1, s.length), DecodeStatus::out_of_range);
          bad.emplace_back(as_field(field_max(s), s.length), DecodeStatus::out_of_range);
        }
      }
      for (const auto& [bits, status] : bad) {
        SCOPED_TRACE(layout_name<Msg>(fd) + " " + std::string(s.name) + " bits " +
                     std::to_string(bits));
        std::array<uint8_t, kMaxFdLength> frame = valid;
        write_bits(frame, s.start, s.length, bits);
        const Msg before = distinctive<Msg>();
        Msg out = before;
        EXPECT_EQ(decode(std::span<const uint8_t>(frame.data(), n), &out), status);
        EXPECT_TRUE(out == before);
        ++checked;
      }
    }
  });
  EXPECT_GT(checked, 100);
}

TEST(Codec, EveryWrongLengthIsRejectedAndLeavesTheOutputAlone) {
  for_each_message_type([](auto type) {
    using Msg = typename decltype(type)::type;
    std::array<uint8_t, kMaxFdLength + 8> zeros{};
    for (std::size_t n = 0; n <= zeros.size(); ++n) {
      const Msg before = distinctive<Msg>();
      Msg out = before;
      const DecodeStatus s = decode(std::span<const uint8_t>(zeros.data(), n), &out);
      if (n == Msg::kClassicLength || n == Msg::kFdLength) {
        EXPECT_NE(s, DecodeStatus::wrong_length) << Msg::kName << " length " << n;
      } else {
        EXPECT_EQ(s, DecodeStatus::wrong_length) << Msg::kName << " length " << n;
        EXPECT_TRUE(out == before) << Msg::kName;
      }
    }
  });
}

TEST(Codec, ShortBufferIsRejectedAndNothingIsWritten) {
  for_each_layout([](auto type, bool fd) {
    using Msg = typename decltype(type)::type;
    const uint8_t n = fd ? Msg::kFdLength : Msg::kClassicLength;
    if (n == 0) return;
    std::array<uint8_t, kMaxFdLength> buf;
    buf.fill(kFill);
    uint8_t length = kLengthSentinel;
    EXPECT_EQ(encode(Msg{}, std::span<uint8_t>(buf.data(), n - 1u), fd, &length),
              EncodeStatus::buffer_too_small)
        << layout_name<Msg>(fd);
    EXPECT_EQ(length, kLengthSentinel);
    for (const uint8_t b : buf) ASSERT_EQ(b, kFill);
  });
}

TEST(Codec, DecodeIgnoresReservedBitsAndDecodeWithoutOutputOnlyValidates) {
  // Reserved bits set on receive do not matter (a later minor version may use them).
  std::array<uint8_t, 4> hb{};
  Heartbeat h;
  h.state = State::enabled;
  h.counter = 9;
  ASSERT_EQ(encode(h, hb, false, nullptr), EncodeStatus::ok);
  hb[0] = static_cast<uint8_t>(hb[0] | 0xF0u);  // bits 4..7 are reserved
  Heartbeat out;
  ASSERT_EQ(decode(hb, &out), DecodeStatus::ok);
  EXPECT_TRUE(out == h);
  EXPECT_EQ(decode(hb, static_cast<Heartbeat*>(nullptr)), DecodeStatus::ok);
  hb[0] = 0x07;  // state 7: not a state
  EXPECT_EQ(decode(hb, static_cast<Heartbeat*>(nullptr)), DecodeStatus::bad_enum);
}

// Golden frames, computed by hand from the spec: they pin the Intel bit layout independently of
// the generator and of the test helpers above.
TEST(Codec, GoldenFrames) {
  {
    TorqueSetpoint m;
    m.torque_nm = 1.0f;  // raw 500 = 0x01F4
    m.sequence = 7;
    std::array<uint8_t, 3> buf{};
    ASSERT_EQ(encode(m, buf, false, nullptr), EncodeStatus::ok);
    EXPECT_EQ(buf, (std::array<uint8_t, 3>{0xF4, 0x01, 0x07}));
    m.torque_nm = -1.0f;  // raw -500 = 0xFE0C
    ASSERT_EQ(encode(m, buf, false, nullptr), EncodeStatus::ok);
    EXPECT_EQ(buf, (std::array<uint8_t, 3>{0x0C, 0xFE, 0x07}));
  }
  {
    TelemetryFast m;
    m.joint_torque_nm = 2.0f;       // raw 1000 = 0x03E8, bits 0..15
    m.link_angle_rad = 1.0f;        // raw 20000 = 0x04E20, bits 16..33
    m.link_velocity_rad_s = -1.0f;  // raw -500 = 0x3E0C in 14 bits, bits 34..47
    m.state = State::enabled;       // 2, bits 48..50
    m.mode = Mode::position;        // 1, bit 51
    m.seq = 9;                      // bits 52..55
    std::array<uint8_t, 7> buf{};
    ASSERT_EQ(encode(m, buf, false, nullptr), EncodeStatus::ok);
    EXPECT_EQ(buf, (std::array<uint8_t, 7>{0xE8, 0x03, 0x20, 0x4E, 0x30, 0xF8, 0x9A}));
  }
  {
    TorqueGroup m;
    m.group = 1;  // nodes 5..8 (classic)
    m.sequence = 3;
    m.torque_nm[0] = 1.0f;     // raw 200
    m.torque_nm[1] = -0.005f;  // raw -1 = 0x3FFF
    m.torque_nm[3] = 40.955f;  // raw 8191 = 0x1FFF
    std::array<uint8_t, 8> buf{};
    ASSERT_EQ(encode(m, buf, false, nullptr), EncodeStatus::ok);
    // 200 | 0x3FFF << 14 | 0 << 28 | 0x1FFF << 42 = 0x7FFC00FFFC0C8, little-endian after 0x31.
    EXPECT_EQ(buf, (std::array<uint8_t, 8>{0x31, 0xC8, 0xC0, 0xFF, 0x0F, 0x00, 0xFC, 0x7F}));
  }
  {
    RawTickOutput m;
    m.seq = 0x12;
    m.motor_torque_nm = 1.0f;  // 0x3F800000
    m.command_count = 0xAB;
    std::array<uint8_t, 6> buf{};
    ASSERT_EQ(encode(m, buf, false, nullptr), EncodeStatus::ok);
    EXPECT_EQ(buf, (std::array<uint8_t, 6>{0x12, 0x00, 0x00, 0x80, 0x3F, 0xAB}));
  }
}

TEST(Codec, TorqueGroupCarriesFourJointsClassicAndEightFd) {
  TorqueGroup m;
  for (std::size_t k = 0; k < TorqueGroup::kTorqueNmCount; ++k) {
    m.torque_nm[k] = static_cast<float>(k) * 0.5f - 4.0f;
  }
  static_assert(TorqueGroup::kTorqueNmClassicCount == 4 && TorqueGroup::kTorqueNmCount == 8);
  std::array<uint8_t, 16> buf{};
  uint8_t length = 0;
  TorqueGroup out;
  ASSERT_EQ(encode(m, buf, false, &length), EncodeStatus::ok);
  ASSERT_EQ(decode(std::span<const uint8_t>(buf.data(), length), &out), DecodeStatus::ok);
  EXPECT_FALSE(out.fd);
  for (std::size_t k = 0; k < TorqueGroup::kTorqueNmCount; ++k) {
    EXPECT_EQ(out.torque_nm[k], k < 4 ? m.torque_nm[k] : 0.0f) << k;
  }
  ASSERT_EQ(encode(m, buf, true, &length), EncodeStatus::ok);
  ASSERT_EQ(length, 16);
  ASSERT_EQ(decode(std::span<const uint8_t>(buf.data(), length), &out), DecodeStatus::ok);
  EXPECT_TRUE(out.fd);
  for (std::size_t k = 0; k < TorqueGroup::kTorqueNmCount; ++k) {
    EXPECT_EQ(out.torque_nm[k], m.torque_nm[k]) << k;
  }
}

TEST(Codec, ScaledValuesRoundToTheNearestLsb) {
  TorqueSetpoint m;
  std::array<uint8_t, 3> buf{};
  TorqueSetpoint out;
  for (const auto& [in, raw] : std::array<std::pair<float, int>, 6>{{{0.0029f, 1},
                                                                     {0.0031f, 2},
                                                                     {-0.0029f, -1},
                                                                     {-0.0031f, -2},
                                                                     {0.3f, 150},
                                                                     {0.001f, 1}}}) {
    m.torque_nm = in;
    ASSERT_EQ(encode(m, buf, false, nullptr), EncodeStatus::ok);
    EXPECT_EQ(static_cast<int16_t>(read_bits(buf, 0, 16)), raw) << in;
    ASSERT_EQ(decode(buf, &out), DecodeStatus::ok);
    EXPECT_EQ(out.torque_nm, static_cast<float>(raw * 0.002)) << in;
  }
}

// The codec runs at compile time too (constexpr all the way down).
constexpr bool constexpr_round_trip() {
  PositionSetpoint p;
  p.angle_rad = -6.5f;
  p.velocity_rad_s = 16.0f;
  p.torque_ff_nm = 0.25f;
  p.sequence = 255;
  std::array<uint8_t, 8> buf{};
  PositionSetpoint q;
  return encode(p, buf, false, nullptr) == EncodeStatus::ok &&
         decode(buf, &q) == DecodeStatus::ok && q == p;
}
static_assert(constexpr_round_trip());

TEST(SignalTable, IsConsistentWithTheMessages) {
  std::size_t next = 0;
  for (const MessageInfo& m : kMessages) {
    EXPECT_EQ(m.first_signal, next) << m.name;
    next += m.signal_count;
    EXPECT_EQ(find_message(m.function), &m);
    EXPECT_TRUE(tjc::hal::valid_fd_length(m.fd_length)) << m.name;
    EXPECT_LE(m.classic_length, 8) << m.name;
    for (std::size_t i = m.first_signal; i < m.first_signal + m.signal_count; ++i) {
      const SignalInfo& s = kSignals[i];
      EXPECT_EQ(s.message, m.name);
      EXPECT_EQ(s.function, m.function);
      EXPECT_TRUE(s.little_endian);
      EXPECT_LE(s.start + s.length, 8u * (s.fd_only ? m.fd_length : m.classic_length)) << s.name;
      for (std::size_t j = m.first_signal; j < i; ++j) EXPECT_NE(kSignals[j].name, s.name);
    }
  }
  EXPECT_EQ(next, kSignals.size());
  for_each_message_type([](auto type) {
    using Msg = typename decltype(type)::type;
    const MessageInfo* m = find_message(Msg::kFunction);
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->name, Msg::kName);
    EXPECT_EQ(m->first_signal, Msg::kFirstSignal);
    EXPECT_EQ(m->signal_count, Msg::kSignalCount);
    EXPECT_EQ(m->classic_length, Msg::kClassicLength);
    EXPECT_EQ(m->fd_length, Msg::kFdLength);
  });
  static_assert(AllMessages::size == kMessages.size());
}

}  // namespace
