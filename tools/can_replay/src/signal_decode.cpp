// Decoding a log's frames into signals (the generated codec's checks and values), and the decode
// loop (read, select, decode, hand to a sink; optionally the sink on a second thread). The text of
// the signals is signal_format.cpp's, the CSV and JSON writers signal_sinks.cpp's.
#include "can_replay/signal_decode.hpp"

#include <bit>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <system_error>
#include <thread>
#include <utility>

#include "signal_format.hpp"

namespace tjc::can_log {

namespace {

using protocol::kMessages;
using protocol::kSignals;

// The generated codec's decode() and get_signal() in one, per message: a fold over its signals
// with each one's layout and limits as constants from the spec's table (a field is one word
// load, shift and mask; the codec reads it bit run by bit run). The same checks in the same
// order (the classic layout's signals, then the FD-only ones), so the same status, and the same
// values: signal_decode_test.cpp compares the two frame by frame.

// Bit v set when v is a value of the signal's enum.
constexpr uint64_t enum_mask(std::string_view enum_name) {
  uint64_t m = 0;
  for (const protocol::EnumValueInfo& v : protocol::kEnumValues) {
    if (v.enum_name == enum_name && v.value < 64) m |= uint64_t{1} << v.value;
  }
  return m;
}

template <std::size_t Idx>
inline protocol::DecodeStatus read_signal(const uint8_t* data, DecodedSignal& out) {
  using protocol::DecodeStatus;
  using protocol::SignalType;
  constexpr protocol::SignalInfo s = kSignals[Idx];
  constexpr unsigned kByte = s.start / 8u;
  constexpr unsigned kShift = s.start % 8u;
  static_assert(s.length >= 1 && s.length <= 32);
  double& value = out.value;
  uint64_t u = 0;
  if constexpr (kByte + 8u <= hal::kCanFdMaxLength) {  // the 64 data bytes hold the word
    std::memcpy(&u, data + kByte, 8);
    if constexpr (std::endian::native == std::endian::big) u = __builtin_bswap64(u);
    u = (u >> kShift) & ((uint64_t{1} << s.length) - 1u);
  } else {
    for (unsigned b = 0; b < s.length; ++b) {
      const unsigned bit = s.start + b;
      u |= uint64_t{(data[bit / 8u] >> (bit % 8u)) & 1u} << b;
    }
  }
  if constexpr (s.type == SignalType::float32) {
    const float v = std::bit_cast<float>(static_cast<uint32_t>(u));
    if (!(v >= static_cast<float>(s.min) && v <= static_cast<float>(s.max)))
      return DecodeStatus::out_of_range;
    value = static_cast<double>(v);
  } else if constexpr (s.type == SignalType::boolean) {
    value = u != 0 ? 1.0 : 0.0;
  } else if constexpr (s.type == SignalType::enumeration) {
    constexpr uint64_t kValues = enum_mask(s.enum_name);
    const auto v = static_cast<uint8_t>(u);  // the enums' underlying type
    if (v >= 64 || ((kValues >> v) & 1u) == 0) return DecodeStatus::bad_enum;
    value = static_cast<double>(v);
  } else {
    int64_t r = static_cast<int64_t>(u);
    if constexpr (s.is_signed) {
      constexpr unsigned kUp = 64u - s.length;
      r = static_cast<int64_t>(u << kUp) >> kUp;
    }
    if (r < s.raw_min || r > s.raw_max) return DecodeStatus::out_of_range;
    if constexpr (s.type == SignalType::scaled) {
      static_assert(s.raw_min >= INT32_MIN && s.raw_max <= INT32_MAX);
      out.raw = static_cast<int32_t>(r);
      value = static_cast<double>(static_cast<float>(static_cast<double>(r) * s.scale + s.offset));
    } else {
      value = static_cast<double>(r);
    }
  }
  return DecodeStatus::ok;
}

template <class Msg>
protocol::DecodeStatus decode_message(const LogFrame& frame, DecodedFrame& out) {
  using protocol::DecodeStatus;
  constexpr std::size_t kFirst = Msg::kFirstSignal;
  const bool fd = Msg::kFdLength != Msg::kClassicLength && frame.length == Msg::kFdLength;
  if (frame.length != Msg::kClassicLength && !fd) return DecodeStatus::wrong_length;
  const uint8_t* const data = frame.data.data();
  DecodeStatus st = DecodeStatus::ok;
  uint8_t n = 0;
  // Each signal's slot: its place among the signals the frame's layout has.
  const auto read = [&]<std::size_t I>(std::integral_constant<std::size_t, I>, bool fd_pass) {
    constexpr bool kFdOnly = kSignals[kFirst + I].fd_only;
    if (st != DecodeStatus::ok || kFdOnly != fd_pass) return;
    constexpr std::size_t kClassicSlot = [] {
      std::size_t k = 0;
      for (std::size_t j = 0; j < I; ++j) k += kSignals[Msg::kFirstSignal + j].fd_only ? 0u : 1u;
      return k;
    }();
    DecodedSignal& d = out.signals[fd ? I : kClassicSlot];
    d.index = static_cast<uint16_t>(kFirst + I);
    st = read_signal<kFirst + I>(data, d);
    ++n;
  };
  [&]<std::size_t... I>(std::index_sequence<I...>) {
    static_cast<void>(read);  // a message without signals
    (read(std::integral_constant<std::size_t, I>{}, false), ...);
    if (fd) (read(std::integral_constant<std::size_t, I>{}, true), ...);
  }
  (std::make_index_sequence<Msg::kSignalCount>{});
  if (st != DecodeStatus::ok) return st;
  out.fd_layout = fd;
  out.count = n;
  return DecodeStatus::ok;
}

struct Decoder {
  protocol::NodeScope nodes = protocol::NodeScope::unicast;
  protocol::DecodeStatus (*decode)(const LogFrame&, DecodedFrame&) = nullptr;
};

// Indexed by function code.
constexpr std::array<Decoder, protocol::kFunctionCount> kDecoders = [] {
  std::array<Decoder, protocol::kFunctionCount> t{};
  protocol::for_each_in(protocol::AllMessages{}, [&]<class Msg>(std::type_identity<Msg>) {
    t[Msg::kFunction] = {Msg::kNodes, &decode_message<Msg>};
  });
  return t;
}();

}  // namespace

protocol::DecodeStatus decode_signals(const LogFrame& frame, DecodedFrame& out) {
  out.count = 0;
  out.message = nullptr;
  if (frame.extended || frame.remote || frame.error || frame.id > protocol::kMaxStandardId)
    return protocol::DecodeStatus::unknown_id;
  const uint8_t function = protocol::function_of(frame.id);
  const Decoder& d = kDecoders[function];
  const uint8_t node = protocol::node_of(frame.id);
  if (d.decode == nullptr || !protocol::node_in_scope(d.nodes, node))
    return protocol::DecodeStatus::unknown_id;
  const protocol::DecodeStatus st = d.decode(frame, out);
  if (st == protocol::DecodeStatus::ok) {
    out.message = text::tables().by_function[function];
    out.node = node;
  }
  return st;
}

const protocol::MessageInfo* find_message_by_name(std::string_view name) {
  for (const protocol::MessageInfo& m : kMessages) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

// ---- the decode loop ----

namespace {

// The reading side of run_decode: lines in, selected and decoded frames out, errors counted.
class FrameDecoder {
 public:
  FrameDecoder(LogReader& reader, const DecodeOptions& options, DecodeSummary& sum,
               const std::function<void(const LogError&)>& on_error,
               const std::function<void(const LogReader&)>& on_progress)
      : reader_(reader),
        options_(options),
        sum_(sum),
        on_error_(on_error),
        on_progress_(on_progress),
        from_ns_(options.from_s ? static_cast<int64_t>(std::llround(*options.from_s * 1e9))
                                : INT64_MIN),
        to_ns_(options.to_s ? static_cast<int64_t>(std::llround(*options.to_s * 1e9)) : INT64_MAX) {
  }

  // The next decoded frame; false at the end of the log or when strict mode stops.
  bool next(LogFrame& frame, DecodedFrame& decoded) {
    for (;;) {
      const ReadStatus st = reader_.next(frame);
      if (st == ReadStatus::end) return false;
      if (on_progress_ && reader_.line_number() >= next_progress_) {
        next_progress_ = reader_.line_number() + (1u << 16);
        on_progress_(reader_);
      }
      if (st == ReadStatus::error) {
        if (on_error_) on_error_(reader_.error());
        if (options_.strict) {
          sum_.stopped = true;
          return false;
        }
        if (!reader_.error().frame_valid) continue;
      }
      if (!have_t0_) {
        have_t0_ = true;
        t0_ = frame.timestamp_ns;
      }
      if (frame.error) {
        ++sum_.error_frames;
        continue;
      }
      const int64_t rel = static_cast<int64_t>(frame.timestamp_ns - t0_);
      if (rel < from_ns_ || rel > to_ns_) continue;
      if (options_.node && (frame.extended || protocol::node_of(frame.id) != *options_.node))
        continue;
      if (options_.message != nullptr &&
          (frame.extended || protocol::function_of(frame.id) != options_.message->function)) {
        continue;
      }
      ++sum_.selected;
      const protocol::DecodeStatus ds = decode_signals(frame, decoded);
      if (ds == protocol::DecodeStatus::ok) {
        ++sum_.decoded;
        ++sum_.per_function[decoded.message->function];
        sum_.signals += decoded.count;
        return true;
      }
      report(frame, ds);
      if (options_.strict) {
        sum_.stopped = true;
        return false;
      }
    }
  }

  void finish() {
    if (on_progress_) on_progress_(reader_);
    sum_.lines = reader_.line_number();
    sum_.frames = reader_.frames();
    for (std::size_t k = 0; k < kErrorKindCount; ++k)
      sum_.errors.by_kind[k] += reader_.error_counts().by_kind[k];
  }

 private:
  void report(const LogFrame& frame, protocol::DecodeStatus ds) {
    const DecodeRejection r = decode_rejection(
        ds, frame.extended ? "extended identifier (the protocol uses 11-bit identifiers)"
            : frame.remote ? "remote request (the protocol defines none)"
                           : "no protocol message with this function code and node");
    const ErrorKind kind = r.kind;
    const char* why = r.why;
    const protocol::MessageInfo* m =
        frame.extended ? nullptr : text::tables().by_function[protocol::function_of(frame.id)];
    const std::string_view name = m != nullptr ? m->name : std::string_view{};
    std::snprintf(message_, sizeof message_, "id 0x%X%s%.*s, %u bytes: %s",
                  static_cast<unsigned>(frame.id), m != nullptr ? " " : "",
                  static_cast<int>(name.size()), name.data(), static_cast<unsigned>(frame.length),
                  why);
    sum_.errors.add(kind);
    if (on_error_) on_error_(LogError{reader_.line_number(), kind, message_, 0, true});
  }

  LogReader& reader_;
  const DecodeOptions& options_;
  DecodeSummary& sum_;
  const std::function<void(const LogError&)>& on_error_;
  const std::function<void(const LogReader&)>& on_progress_;
  int64_t from_ns_;
  int64_t to_ns_;
  bool have_t0_ = false;
  uint64_t t0_ = 0;
  uint64_t next_progress_ = 1u << 16;
  char message_[160] = {};
};

// Two threads: this one reads, parses and decodes into a ring of batches, the other formats
// them into the sink in order. Errors and progress stay on this thread, in line order.
void run_pipelined(FrameDecoder& decoder, SignalSink& sink) {
  constexpr std::size_t kBatch = 256;
  constexpr std::size_t kSlots = 4;
  struct Batch {
    std::array<LogFrame, kBatch> frames;
    std::array<DecodedFrame, kBatch> decoded;
    std::size_t count = 0;
    bool last = false;
  };
  const std::unique_ptr<Batch[]> ring(new Batch[kSlots]);
  std::mutex mutex;
  std::condition_variable changed;
  std::size_t produced = 0;
  std::size_t consumed = 0;
  std::thread writer([&] {
    sink.begin();
    for (;;) {
      std::unique_lock<std::mutex> lock(mutex);
      changed.wait(lock, [&] { return produced > consumed; });
      Batch& b = ring[consumed % kSlots];
      lock.unlock();
      for (std::size_t i = 0; i < b.count; ++i) sink.frame(b.frames[i], b.decoded[i]);
      const bool last = b.last;
      lock.lock();
      ++consumed;
      changed.notify_all();
      if (last) break;
    }
    sink.end();
  });
  for (;;) {
    std::unique_lock<std::mutex> lock(mutex);
    changed.wait(lock, [&] { return produced - consumed < kSlots; });
    Batch& b = ring[produced % kSlots];
    lock.unlock();
    b.count = 0;
    while (b.count < kBatch && decoder.next(b.frames[b.count], b.decoded[b.count])) ++b.count;
    b.last = b.count < kBatch;
    const bool last = b.last;
    lock.lock();
    ++produced;
    changed.notify_all();
    if (last) break;
  }
  writer.join();
}

}  // namespace

DecodeSummary run_decode(LogReader& reader, const DecodeOptions& options, SignalSink& sink,
                         const std::function<void(const LogError&)>& on_error,
                         const std::function<void(const LogReader&)>& on_progress) {
  DecodeSummary sum;
  FrameDecoder decoder(reader, options, sum, on_error, on_progress);
  bool done = false;
  if (options.threads > 1) {
    try {
      run_pipelined(decoder, sink);
      done = true;
    } catch (const std::system_error&) {
      // no second thread to be had: decode on this one (nothing was read yet)
    }
  }
  if (!done) {
    LogFrame frame;
    DecodedFrame decoded;
    sink.begin();
    while (decoder.next(frame, decoded)) sink.frame(frame, decoded);
    sink.end();
  }
  decoder.finish();
  return sum;
}

DecodeRejection decode_rejection(protocol::DecodeStatus status, const char* unknown) {
  switch (status) {
    case protocol::DecodeStatus::wrong_length:
      return {ErrorKind::wrong_length, "length is neither the message's classic nor its FD length"};
    case protocol::DecodeStatus::out_of_range:
      return {ErrorKind::out_of_range, "a signal's raw value is outside its limits"};
    case protocol::DecodeStatus::bad_enum:
      return {ErrorKind::bad_enum, "an enum signal holds an undefined value"};
    default:
      break;
  }
  return {ErrorKind::unknown_id, unknown};
}

}  // namespace tjc::can_log
