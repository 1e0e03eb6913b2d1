// Decoding through the protocol spec: values equal what the codec encoded, exact decimal
// formatting, CSV (long and wide)/JSON shape, filters, error kinds at decode, strict mode.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "app/joint_types.hpp"
#include "can_replay/signal_decode.hpp"
#include "can_replay/synth_log.hpp"

namespace {

using namespace tjc::can_log;
namespace p = tjc::protocol;

template <class Msg>
LogFrame encoded(const Msg& m, uint8_t node, bool fd, uint64_t t_ns = 1'000'000'000u) {
  p::Frame pf;
  EXPECT_EQ(p::encode_frame(m, node, fd, pf), p::EncodeStatus::ok);
  LogFrame f;
  f.timestamp_ns = t_ns;
  f.set_interface("can0");
  f.id = pf.id;
  f.fd = fd;
  f.length = pf.length;
  std::memcpy(f.data.data(), pf.data.data(), pf.length);
  return f;
}

std::string value_text(const DecodedSignal& s) {
  char buf[40];
  return std::string(buf, format_value(s.index, s.value, buf));
}

TEST(SignalDecode, TelemetryFastClassicAndFd) {
  p::TelemetryFast m;
  m.joint_torque_nm = 1.234f;
  m.link_angle_rad = -0.5f;
  m.link_velocity_rad_s = 0.006f;
  m.state = p::State::enabled;
  m.mode = p::Mode::position;
  m.seq = 9;
  m.motor_torque_nm = 0.0123f;
  m.dob_saturated = true;

  DecodedFrame d;
  ASSERT_EQ(decode_signals(encoded(m, 5, false), d), p::DecodeStatus::ok);
  ASSERT_NE(d.message, nullptr);
  EXPECT_EQ(d.message->name, "telemetry_fast");
  EXPECT_EQ(d.node, 5);
  EXPECT_FALSE(d.fd_layout);
  ASSERT_EQ(d.count, 6);  // the FD-only signals are absent
  EXPECT_EQ(p::kSignals[d.signals[0].index].name, "joint_torque_nm");
  EXPECT_EQ(value_text(d.signals[0]), "1.234");
  EXPECT_EQ(value_text(d.signals[1]), "-0.5");
  EXPECT_EQ(value_text(d.signals[2]), "0.006");
  EXPECT_EQ(value_text(d.signals[3]), "2");
  EXPECT_EQ(enum_label(d.signals[3].index, d.signals[3].value), "enabled");
  EXPECT_EQ(enum_label(d.signals[4].index, d.signals[4].value), "position");
  EXPECT_EQ(value_text(d.signals[5]), "9");

  ASSERT_EQ(decode_signals(encoded(m, 5, true), d), p::DecodeStatus::ok);
  EXPECT_TRUE(d.fd_layout);
  ASSERT_EQ(d.count, 11);
  EXPECT_EQ(p::kSignals[d.signals[6].index].name, "motor_torque_nm");
  EXPECT_EQ(value_text(d.signals[6]), "0.0123");
  EXPECT_EQ(value_text(d.signals[10]), "1");
}

TEST(SignalDecode, Float32AndWideIntegers) {
  p::RawTickOutput m;
  m.seq = 200;
  m.motor_torque_nm = 0.1f;
  m.command_count = 3;
  DecodedFrame d;
  ASSERT_EQ(decode_signals(encoded(m, 1, false), d), p::DecodeStatus::ok);
  EXPECT_EQ(value_text(d.signals[1]), "0.1");  // shortest text of the float 0.1f
  p::EchoReply e;
  e.host_time_us = 4'294'967'295u;
  e.joint_time_us = 7;
  ASSERT_EQ(decode_signals(encoded(e, 63, false), d), p::DecodeStatus::ok);
  EXPECT_EQ(value_text(d.signals[0]), "4294967295");
}

TEST(SignalDecode, NotDecodableFramesSayWhy) {
  DecodedFrame d;
  LogFrame f;
  ASSERT_TRUE(parse_line("(1.0) can0 7C1#00", f).ok);  // function 31: reserved
  EXPECT_EQ(decode_signals(f, d), p::DecodeStatus::unknown_id);
  ASSERT_TRUE(parse_line("(1.0) can0 181#00", f).ok);  // telemetry_fast, 1 byte
  EXPECT_EQ(decode_signals(f, d), p::DecodeStatus::wrong_length);
  ASSERT_TRUE(parse_line("(1.0) can0 00000181#00112233445566", f).ok);
  EXPECT_EQ(decode_signals(f, d), p::DecodeStatus::unknown_id);
  ASSERT_TRUE(parse_line("(1.0) can0 181#R7", f).ok);
  EXPECT_EQ(decode_signals(f, d), p::DecodeStatus::unknown_id);
  ASSERT_TRUE(parse_line("(1.0) can0 001#0F", f).ok);  // state_command, command 15
  EXPECT_EQ(decode_signals(f, d), p::DecodeStatus::bad_enum);
}

// The decimal the text of raw * scale + offset must be: the fewest decimals that hold the scale
// and the offset exactly, printed by snprintf, trailing zeros and a bare point dropped.
std::string reference_decimal(int64_t raw, double scale, double offset) {
  int d = 0;
  double p10 = 1.0;
  while (d < 9 && (std::fabs(scale * p10 - std::round(scale * p10)) > 1e-9 * scale * p10 ||
                   std::fabs(offset * p10 - std::round(offset * p10)) > 1e-9)) {
    ++d;
    p10 *= 10.0;
  }
  const double n = static_cast<double>(raw) * std::round(scale * p10) + std::round(offset * p10);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", d, n / p10);
  std::string t(buf);
  if (t.find('.') != std::string::npos) {
    while (t.back() == '0') t.pop_back();
    if (t.back() == '.') t.pop_back();
  }
  return t == "-0" ? "0" : t;
}

// Every signal of the spec with random raw values (and the small ones and the limits): integers
// print as snprintf's %lld, scaled values as the reference decimal, and every text reads back
// (strtod) to the float the codec decoded; float32 values read back exactly.
// decode_signals reads the spec's layout itself; the generated codec (decode_frame, every signal
// through get_signal) is the reference: the same status and values for random payloads of every
// message at its lengths and others, and for payloads whose fields all hold legal raw values.
struct CodecSignals {
  std::vector<std::pair<uint16_t, double>> signals;
  bool fd = false;
  template <class Msg>
  void on(const Msg& m, uint8_t) {
    if constexpr (requires { m.fd; }) fd = m.fd;
    for (std::size_t i = 0; i < Msg::kSignalCount; ++i) {
      if (p::kSignals[Msg::kFirstSignal + i].fd_only && !fd) continue;
      signals.emplace_back(static_cast<uint16_t>(Msg::kFirstSignal + i), p::get_signal(m, i));
    }
  }
};

TEST(SignalDecode, SameStatusAndValuesAsTheCodec) {
  std::mt19937_64 rng(24);
  std::size_t decoded = 0;
  std::array<std::size_t, 8> statuses{};
  for (const p::MessageInfo& m : p::kMessages) {
    const uint8_t node = m.nodes == p::NodeScope::broadcast ? 0 : 3;
    const std::array<int, 6> lengths = {m.classic_length,     m.fd_length, m.classic_length + 1,
                                        m.classic_length - 1, 0,           64};
    for (const int length : lengths) {
      if (length < 0 || length > 64) continue;
      for (int k = 0; k < 3000; ++k) {
        LogFrame f;
        f.id = p::make_can_id(m.function, k % 50 == 0 ? uint8_t{0x3F} : node);
        f.fd = length > 8;
        f.length = static_cast<uint8_t>(length);
        for (uint8_t& b : f.data) b = static_cast<uint8_t>(rng());
        if (k % 2 == 0) {  // every field a legal raw value
          for (std::size_t i = m.first_signal; i < m.first_signal + m.signal_count; ++i) {
            const p::SignalInfo& s = p::kSignals[i];
            if (s.start + s.length > 8u * static_cast<unsigned>(length)) continue;
            uint64_t raw = rng() % 4;  // bool, enum: mostly defined values
            if (s.type == p::SignalType::float32) {
              raw = std::bit_cast<uint32_t>(std::uniform_real_distribution<float>(
                  static_cast<float>(s.min), static_cast<float>(s.max))(rng));
            } else if (s.type == p::SignalType::scaled || s.type == p::SignalType::integer) {
              raw = static_cast<uint64_t>(
                  std::uniform_int_distribution<int64_t>(s.raw_min, s.raw_max)(rng));
            }
            p::detail::put_bits(std::span<uint8_t>(f.data.data(), f.length), s.start, s.length,
                                raw & ((uint64_t{1} << s.length) - 1u));
          }
        }
        DecodedFrame d;
        const p::DecodeStatus st = decode_signals(f, d);
        CodecSignals ref;
        const p::DecodeStatus ref_st =
            p::decode_frame(f.id, std::span<const uint8_t>(f.data.data(), f.length), ref);
        ASSERT_EQ(st, ref_st) << m.name << " length " << length << " frame " << k;
        ++statuses[static_cast<std::size_t>(st) % statuses.size()];
        if (st != p::DecodeStatus::ok) continue;
        ++decoded;
        EXPECT_EQ(d.message, &m);
        EXPECT_EQ(d.node, p::node_of(f.id));
        EXPECT_EQ(d.fd_layout, ref.fd);
        ASSERT_EQ(d.count, ref.signals.size()) << m.name;
        for (std::size_t i = 0; i < d.count; ++i) {
          EXPECT_EQ(d.signals[i].index, ref.signals[i].first) << m.name;
          EXPECT_EQ(std::bit_cast<uint64_t>(d.signals[i].value),
                    std::bit_cast<uint64_t>(ref.signals[i].second))
              << p::kSignals[ref.signals[i].first].name;
          const p::SignalInfo& s = p::kSignals[d.signals[i].index];
          if (s.type == p::SignalType::scaled) {  // the raw field the wide CSV writes from
            EXPECT_EQ(d.signals[i].value,
                      static_cast<double>(static_cast<float>(
                          static_cast<double>(d.signals[i].raw) * s.scale + s.offset)))
                << s.name;
          }
        }
      }
    }
  }
  EXPECT_GT(decoded, 50'000u);  // the comparison covered decoded frames, not only rejections
  for (const p::DecodeStatus st : {p::DecodeStatus::wrong_length, p::DecodeStatus::out_of_range,
                                   p::DecodeStatus::bad_enum, p::DecodeStatus::unknown_id}) {
    EXPECT_GT(statuses[static_cast<std::size_t>(st) % statuses.size()], 0u);
  }
}

TEST(SignalDecode, ValueTextsMatchTheReferenceAndReadBack) {
  std::mt19937_64 rng(2026);
  char buf[40];
  for (std::size_t i = 0; i < p::kSignals.size(); ++i) {
    const p::SignalInfo& s = p::kSignals[i];
    const auto index = static_cast<uint16_t>(i);
    if (s.type == p::SignalType::float32) {
      std::uniform_real_distribution<float> u(-1e6f, 1e6f);
      for (int k = 0; k < 2000; ++k) {
        const float v = k % 2 == 0 ? u(rng) : u(rng) * 1e-9f;
        const std::string t(buf, format_value(index, static_cast<double>(v), buf));
        EXPECT_EQ(std::strtof(t.c_str(), nullptr), v) << s.name << " " << t;
      }
      continue;
    }
    std::uniform_int_distribution<int64_t> u(s.raw_min, s.raw_max);
    for (int k = 0; k < 3000; ++k) {
      int64_t raw = k < 2 ? (k == 0 ? s.raw_min : s.raw_max) : u(rng);
      if (k >= 2 && k < 250) raw = std::clamp<int64_t>(s.raw_min + k - 2, s.raw_min, s.raw_max);
      const bool plain_integer =
          s.type != p::SignalType::scaled && s.scale == 1.0 && s.offset == 0.0;
      const double value = plain_integer
                               ? static_cast<double>(raw)
                               : static_cast<double>(static_cast<float>(  // the codec's rounding
                                     static_cast<double>(raw) * s.scale + s.offset));
      const std::string t(buf, format_value(index, value, buf));
      if (plain_integer) {
        std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(raw));
        EXPECT_EQ(t, buf) << s.name;
      } else {
        EXPECT_EQ(t, reference_decimal(raw, s.scale, s.offset)) << s.name << " raw " << raw;
        EXPECT_EQ(static_cast<float>(std::strtod(t.c_str(), nullptr)), static_cast<float>(value))
            << s.name << " " << t;
      }
    }
  }
}

TEST(SignalDecode, CsvRowsAndJson) {
  p::Heartbeat h;
  h.state = p::State::fault;
  h.counter = 7;
  h.rx_rejected_count = 300;
  const LogFrame f = encoded(h, 3, false, 1'700'000'000'000'001'000ull);
  DecodedFrame d;
  ASSERT_EQ(decode_signals(f, d), p::DecodeStatus::ok);
  OutputBuffer out;
  out.open_string();
  CsvSink csv(out);
  csv.begin();
  csv.frame(f, d);
  out.flush();
  EXPECT_EQ(out.str(),
            "time,iface,id,node,message,signal,value,unit,label\n"
            "1700000000.000001,can0,0x243,3,heartbeat,state,4,,fault\n"
            "1700000000.000001,can0,0x243,3,heartbeat,mode,0,,torque\n"
            "1700000000.000001,can0,0x243,3,heartbeat,counter,7,,\n"
            "1700000000.000001,can0,0x243,3,heartbeat,rx_rejected_count,300,,\n");
  OutputBuffer jout;
  jout.open_string();
  JsonSink json(jout, true);
  json.begin();
  json.frame(f, d);
  json.end();
  jout.flush();
  EXPECT_EQ(
      jout.str(),
      "{\"t\":1700000000.000001,\"iface\":\"can0\",\"id\":579,\"node\":3,\"message\":\"heartbeat\","
      "\"fd\":false,\"signals\":[{\"name\":\"state\",\"value\":4,\"unit\":\"\",\"label\":\"fault\"}"
      ","
      "{\"name\":\"mode\",\"value\":0,\"unit\":\"\",\"label\":\"torque\"},"
      "{\"name\":\"counter\",\"value\":7,\"unit\":\"\"},"
      "{\"name\":\"rx_rejected_count\",\"value\":300,\"unit\":\"\"}]}\n");
}

// The interface column follows each frame's interface (the sink keeps the last one's field) and
// is quoted, quotes doubled, when it holds ',' '"' or '\\', up to 31 quotes (64 bytes).
TEST(SignalDecode, CsvInterfaceFieldFollowsEachFrame) {
  p::Heartbeat h;
  h.state = p::State::fault;
  h.counter = 7;
  h.rx_rejected_count = 300;
  const std::vector<std::string> names = {"can0", "v,can\"1", "can0", std::string(31, '"'),
                                          "a\\b", "vcan12"};
  OutputBuffer out;
  out.open_string();
  CsvSink csv(out);
  std::string expected;
  for (const std::string& name : names) {
    LogFrame f = encoded(h, 3, false, 1'700'000'000'000'001'000ull);
    ASSERT_TRUE(f.set_interface(name));
    DecodedFrame d;
    ASSERT_EQ(decode_signals(f, d), p::DecodeStatus::ok);
    csv.frame(f, d);
    std::string field = name;
    if (name.find_first_of(",\"\\") != std::string::npos) {
      field.clear();
      for (const char c : name) field += c == '"' ? std::string("\"\"") : std::string(1, c);
      field = '"' + field + '"';
    }
    const std::string start = "1700000000.000001," + field + ",0x243,3,heartbeat,";
    expected += start + "state,4,,fault\n" + start + "mode,0,,torque\n" + start + "counter,7,,\n" +
                start + "rx_rejected_count,300,,\n";
  }
  out.flush();
  EXPECT_EQ(out.str(), expected);
}

class CountingSink final : public SignalSink {
 public:
  void frame(const LogFrame&, const DecodedFrame& d) override {
    ++frames;
    last_node = d.node;
    last_message = d.message->name;
  }
  uint64_t frames = 0;
  uint8_t last_node = 0;
  std::string_view last_message;
};

std::string synth_text(uint64_t n) {
  OutputBuffer out;
  out.open_string();
  LogWriter w(out);
  SynthOptions o;
  o.frames = n;
  o.joints = 3;
  synthesize_log(o, w);
  out.flush();
  return out.str();
}

TEST(RunDecode, FiltersByNodeMessageAndTime) {
  const std::string text = synth_text(5000);
  DecodeOptions all;
  LogReader r;
  r.open_memory(text);
  CountingSink sink;
  const DecodeSummary s = run_decode(r, all, sink, {});
  EXPECT_EQ(s.frames, 5000u);
  EXPECT_EQ(s.decoded, 5000u);
  EXPECT_EQ(sink.frames, 5000u);
  EXPECT_EQ(s.errors.total(), 0u);
  const auto fast = p::TelemetryFast::kFunction;
  EXPECT_GT(s.per_function[fast], 2000u);

  DecodeOptions only;
  only.node = 2;
  only.message = find_message_by_name("telemetry_fast");
  only.from_s = 0.1;
  only.to_s = 0.2;
  LogReader r2;
  r2.open_memory(text);
  CountingSink sink2;
  const DecodeSummary s2 = run_decode(r2, only, sink2, {});
  // One telemetry_fast per joint per 1 ms tick: 100 or 101 ticks in [0.1, 0.2] s.
  EXPECT_GE(sink2.frames, 100u);
  EXPECT_LE(sink2.frames, 101u);
  EXPECT_EQ(sink2.last_node, 2);
  EXPECT_EQ(sink2.last_message, "telemetry_fast");
  EXPECT_EQ(s2.decoded, sink2.frames);
}

TEST(RunDecode, CountsDecodeErrorsAndStrictStops) {
  const std::string text =
      "(1.000000) can0 181#000000000000\n"           // telemetry_fast 6 bytes: wrong_length
      "(1.000001) can0 7C1#00\n"                     // unknown_id
      "(1.000002) can0 123\n"                        // malformed (no #)
      "(1.000003) can0 20000080#0000000000000000\n"  // a CAN error frame: counted, not an error
      "(1.000004) can0 241#0200FFFF\n";              // heartbeat node 1: ok
  std::vector<std::pair<uint64_t, ErrorKind>> seen;
  auto on_error = [&](const LogError& e) { seen.emplace_back(e.line, e.kind); };
  LogReader r;
  r.open_memory(text);
  CountingSink sink;
  const DecodeSummary s = run_decode(r, DecodeOptions{}, sink, on_error);
  ASSERT_EQ(seen.size(), 3u);
  EXPECT_EQ(seen[0], std::make_pair(uint64_t{1}, ErrorKind::wrong_length));
  EXPECT_EQ(seen[1], std::make_pair(uint64_t{2}, ErrorKind::unknown_id));
  EXPECT_EQ(seen[2], std::make_pair(uint64_t{3}, ErrorKind::malformed));
  EXPECT_EQ(s.error_frames, 1u);
  EXPECT_EQ(s.decoded, 1u);
  EXPECT_EQ(s.errors.total(), 3u);
  EXPECT_FALSE(s.stopped);

  seen.clear();
  DecodeOptions strict;
  strict.strict = true;
  LogReader r2;
  r2.open_memory(text);
  CountingSink sink2;
  const DecodeSummary s2 = run_decode(r2, strict, sink2, on_error);
  EXPECT_TRUE(s2.stopped);
  EXPECT_EQ(seen.size(), 1u);
  EXPECT_EQ(sink2.frames, 0u);
}

TEST(RunDecode, TwoThreadsWriteTheSameOutput) {
  // FD too (float32 signals), with errors sprinkled in: the pipelined decoder formats on a second
  // thread; output, summary and the errors (in line order) must equal the one-thread run.
  std::string text = synth_text(3000);
  std::string fd_text;
  {
    OutputBuffer out;
    out.open_string();
    LogWriter w(out);
    SynthOptions o;
    o.frames = 3000;
    o.fd = true;
    synthesize_log(o, w);
    out.flush();
    fd_text = out.str();
  }
  text += "(1.5) can0 181#ZZ\n" + fd_text + "garbage\n(1.000001) can0 7C1#00\n";
  auto run = [&](unsigned threads, std::string& csv, std::vector<uint64_t>& error_lines) {
    LogReader r;
    r.open_memory(text);
    OutputBuffer out;
    out.open_string();
    CsvSink sink(out);
    DecodeOptions o;
    o.threads = threads;
    const DecodeSummary s =
        run_decode(r, o, sink, [&](const LogError& e) { error_lines.push_back(e.line); });
    out.flush();
    csv = out.str();
    return s;
  };
  std::string one, two;
  std::vector<uint64_t> errors_one, errors_two;
  const DecodeSummary s1 = run(1, one, errors_one);
  const DecodeSummary s2 = run(2, two, errors_two);
  EXPECT_EQ(s1.decoded, 6000u);
  EXPECT_GE(s1.errors.total(), 3u);
  EXPECT_EQ(s2.decoded, s1.decoded);
  EXPECT_EQ(s2.signals, s1.signals);
  EXPECT_EQ(s2.errors.by_kind, s1.errors.by_kind);
  EXPECT_EQ(errors_two, errors_one);
  EXPECT_GT(one.size(), 100000u);
  EXPECT_TRUE(one == two);
}

}  // namespace

// ---- the wide CSV ----

namespace wide {

std::string wide_csv(const std::vector<LogFrame>& frames, const p::MessageInfo* only) {
  OutputBuffer out;
  out.open_string();
  WideCsvSink sink(out, only);
  sink.begin();
  for (const LogFrame& f : frames) {
    DecodedFrame d;
    EXPECT_EQ(decode_signals(f, d), p::DecodeStatus::ok);
    sink.frame(f, d);
  }
  sink.end();
  out.flush();
  return out.str();
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> v;
  std::size_t start = 0;
  for (;;) {
    const std::size_t e = s.find(sep, start);
    v.push_back(s.substr(start, e - start));
    if (e == std::string::npos) return v;
    start = e + 1;
  }
}

// Row r's (0: the header) cells.
std::vector<std::string> row(const std::string& csv, std::size_t r) {
  return split(split(csv, '\n').at(r), ',');
}

}  // namespace wide

// One message: its signals as bare names, the enum's name beside its value, FD-only signals
// empty on a classic frame (never 0), the direction where the log has it.
TEST(WideCsv, OneMessageClassicAndFd) {
  p::TelemetryFast m;
  m.joint_torque_nm = 1.234f;
  m.state = p::State::quick_stop;
  m.mode = p::Mode::position;
  m.seq = 9;
  m.motor_torque_nm = 0.0123f;
  m.dob_saturated = true;
  LogFrame classic = encoded(m, 5, false, 1'700'000'000'000'001'000ull);
  classic.direction = Direction::rx;
  LogFrame fd = encoded(m, 5, true, 1'700'000'000'000'002'000ull);
  const std::string csv = wide::wide_csv({classic, fd}, find_message_by_name("telemetry_fast"));
  EXPECT_EQ(wide::split(csv, '\n').at(0),
            "time,dir,iface,id,node,message,joint_torque_nm,link_angle_rad,link_velocity_rad_s,"
            "state,state_name,mode,mode_name,seq,motor_torque_nm,dob_estimate_nm,output_saturated,"
            "torque_ref_limited,dob_saturated");
  EXPECT_EQ(wide::split(csv, '\n').at(1),
            "1700000000.000001,R,can0,0x185,5,telemetry_fast,1.234,0,0,3,quick_stop,1,position,9,"
            ",,,,");
  EXPECT_EQ(wide::split(csv, '\n').at(2),
            "1700000000.000002,,can0,0x185,5,telemetry_fast,1.234,0,0,3,quick_stop,1,position,9,"
            "0.0123,0,0,0,1");
  EXPECT_EQ(wide::split(csv, '\n').size(), 4u);  // and the final newline
}

// Fault and status bit words: the set bits' names, joined by '|', beside the raw value; every
// message's columns in one table, each row filling its message's and leaving the rest empty.
TEST(WideCsv, BitWordsAsNamesAndAllMessages) {
  p::FaultReport r;
  r.faults = (1u << 0) | (1u << 12) | (1u << 15);
  r.new_faults = 1u << 12;
  r.tick = 77;
  p::TelemetrySlow s;
  s.faults = (1u << 5) | (1u << 6);
  s.status = 0x5;  // output saturated, DOB saturated
  LogFrame fr = encoded(r, 2, false);
  fr.direction = Direction::tx;
  const std::string csv = wide::wide_csv({fr, encoded(s, 2, false)}, nullptr);
  const std::vector<std::string> head = wide::row(csv, 0);
  auto cell = [&](std::size_t rw, const std::string& column) {
    const auto it = std::find(head.begin(), head.end(), column);
    EXPECT_NE(it, head.end()) << column;
    const std::vector<std::string> cells = wide::row(csv, rw);
    EXPECT_EQ(cells.size(), head.size());
    return it == head.end() ? std::string("?")
                            : cells.at(static_cast<std::size_t>(it - head.begin()));
  };
  EXPECT_EQ(cell(1, "dir"), "T");
  EXPECT_EQ(cell(1, "message"), "fault_report");
  EXPECT_EQ(cell(1, "fault_report.faults"), std::to_string(r.faults));
  EXPECT_EQ(cell(1, "fault_report.faults_names"), "over_torque|dob_bound|watchdog_reset");
  EXPECT_EQ(cell(1, "fault_report.new_faults_names"), "dob_bound");
  EXPECT_EQ(cell(1, "fault_report.tick"), "77");
  EXPECT_EQ(cell(1, "telemetry_slow.faults"), "");
  EXPECT_EQ(cell(2, "dir"), "");
  EXPECT_EQ(cell(2, "fault_report.faults"), "");
  EXPECT_EQ(cell(2, "telemetry_slow.faults_names"), "command_timeout|heartbeat_loss");
  EXPECT_EQ(cell(2, "telemetry_slow.status"), "5");
  EXPECT_EQ(cell(2, "telemetry_slow.status_names"), "output_saturated|dob_saturated");
  EXPECT_EQ(cell(2, "telemetry_slow.motor_torque_nm"), "");  // FD-only, classic frame
  // Every spec signal is a column, and only the enums and bit words have names beside them.
  std::size_t names = 0;
  for (const std::string& h : head) names += h.ends_with("_name") || h.ends_with("_names");
  std::size_t expected = 0;
  for (const p::SignalInfo& si : p::kSignals)
    expected += si.type == p::SignalType::enumeration || is_fault_word(si) || is_status_word(si);
  EXPECT_EQ(head.size(), 6 + p::kSignals.size() + names);
  EXPECT_EQ(names, expected);
  // 13 enums (three in the update messages); fault_report's two words, telemetry_slow's two
  EXPECT_EQ(expected, 13u + 4u);
}

// The bit names are the firmware's: the fault enum's (the fault table's bits) and app::StatusBit.
TEST(WideCsv, BitNamesAreTheFirmwares) {
  EXPECT_EQ(fault_bit_names(tjc::app::kFaultDobBound), "dob_bound");
  EXPECT_EQ(fault_bit_names(tjc::app::kFaultOverTorque | tjc::app::kFaultCanBusOff),
            "over_torque|can_bus_off");
  EXPECT_EQ(status_bit_names(tjc::app::kStatusOutputSaturated), "output_saturated");
  EXPECT_EQ(status_bit_names(tjc::app::kStatusTorqueRefLimited), "torque_ref_limited");
  EXPECT_EQ(status_bit_names(tjc::app::kStatusDobSaturated), "dob_saturated");
  EXPECT_EQ(status_bit_names(0x80), "bit7");  // no name: the bit's number
  EXPECT_EQ(fault_bit_names(0), "");
}
