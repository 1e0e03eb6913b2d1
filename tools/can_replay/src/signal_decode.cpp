// Decoding a log's frames through the generated codec into signals, and the decode loop (read,
// select, decode, hand to a sink; optionally the sink on a second thread). The text of the
// signals is signal_format.cpp's, the CSV and JSON writers signal_sinks.cpp's.
#include "can_replay/signal_decode.hpp"

#include <cmath>
#include <condition_variable>
#include <cstdio>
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

struct Collect {
  DecodedFrame* out;

  template <class Msg>
  void on(const Msg& m, uint8_t node) {
    static_assert(Msg::kSignalCount <= kMaxSignalsPerMessage);
    bool fd = false;
    if constexpr (requires { m.fd; }) fd = m.fd;
    out->message = text::tables().by_function[Msg::kFunction];
    out->node = node;
    out->fd_layout = fd;
    uint8_t n = 0;
    // Unrolled at compile time: each signal's index, layout test and field read are constants.
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      const auto put = [&](std::size_t i) {
        out->signals[n].index = static_cast<uint16_t>(Msg::kFirstSignal + i);
        out->signals[n].value = protocol::get_signal(m, i);
        ++n;
      };
      static_cast<void>(put);  // a message without signals
      ((kSignals[Msg::kFirstSignal + I].fd_only && !fd ? void() : put(I)), ...);
    }
    (std::make_index_sequence<Msg::kSignalCount>{});
    out->count = n;
  }
};

}  // namespace

protocol::DecodeStatus decode_signals(const LogFrame& frame, DecodedFrame& out) {
  out.count = 0;
  out.message = nullptr;
  if (frame.extended || frame.remote || frame.error) return protocol::DecodeStatus::unknown_id;
  Collect c{&out};
  return protocol::decode_frame(frame.id, std::span<const uint8_t>(frame.data.data(), frame.length),
                                c);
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
