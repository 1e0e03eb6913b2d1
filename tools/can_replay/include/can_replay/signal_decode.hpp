// Frames of a log decoded through the protocol spec (firmware/protocol) into named signals, and
// written as CSV (one row per signal) or JSON (one object per frame). Implemented in
// signal_decode.cpp (decoding and the decode loop), signal_format.cpp (the text of values, times
// and names) and signal_sinks.cpp (the CSV and JSON writers).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "can_replay/candump_format.hpp"
#include "can_replay/log_io.hpp"
#include "protocol/protocol.hpp"

namespace tjc::can_log {

// update_data has the most: its offset and 61 data bytes.
inline constexpr std::size_t kMaxSignalsPerMessage = 64;

struct DecodedSignal {
  uint16_t index = 0;  // in protocol::kSignals
  int32_t raw = 0;     // scaled signals: the field (value is raw * scale + offset as a float)
  double value = 0.0;  // physical value (the codec's float, widened)
};

struct DecodedFrame {
  const protocol::MessageInfo* message = nullptr;
  uint8_t node = 0;
  bool fd_layout = false;
  uint8_t count = 0;
  std::array<DecodedSignal, kMaxSignalsPerMessage> signals{};
  std::span<const DecodedSignal> view() const { return {signals.data(), count}; }
};

// Decodes one frame. ok, or the codec's reason (unknown_id for extended, remote and error frames
// too: the protocol uses 11-bit data frames only).
protocol::DecodeStatus decode_signals(const LogFrame& frame, DecodedFrame& out);

// The message with this name (nullptr if none).
const protocol::MessageInfo* find_message_by_name(std::string_view name);

// Formats a signal's value: integers as integers, scaled signals as the exact decimal of
// raw * scale + offset (e.g. 0.006, not 0.0060000001), float32 signals as the shortest decimal
// that reads back to the same float. Writes at most 32 bytes at `out` and returns the length.
std::size_t format_value(uint16_t signal_index, double value, char* out);
// The enum value's name for an enum signal ("" otherwise or when undefined).
std::string_view enum_label(uint16_t signal_index, double value);
// "1700000000.123456" (9 fraction digits when the time has sub-microsecond digits). Writes at
// most 40 bytes at `out` and returns the length.
std::size_t format_time(uint64_t timestamp_ns, char* out);

// format_time with the seconds' digits kept from the previous call (they rarely change); the
// same bound.
class TimeFormatter {
 public:
  std::size_t format(uint64_t timestamp_ns, char* out);

 private:
  uint64_t second_ns_ =
      0;  // the start of the second text_ holds ("secs."; none while length_ is 0)
  std::array<char, 24> text_{};
  std::size_t length_ = 0;
};

// The CSV field of the last frame's interface (quoted when it must be), kept while the interface
// repeats: the CSV sinks' per-frame check, without a library call.
class InterfaceField {
 public:
  InterfaceField() { field_.fill(','); }
  // The field of f's interface, its length in `length`; padded with commas (what a wide CSV row
  // holds past it until written).
  const std::array<char, 2 + 2 * kMaxIfaceLength>& field(const LogFrame& f, std::size_t& length);

 private:
  std::array<char, kMaxIfaceLength + 1> name_{};
  uint8_t name_length_ = 0xFF;  // none yet
  std::array<char, 2 + 2 * kMaxIfaceLength> field_{};
  std::size_t length_ = 0;
};

class SignalSink {
 public:
  virtual ~SignalSink() = default;
  virtual void begin() {}
  virtual void frame(const LogFrame& f, const DecodedFrame& d) = 0;
  virtual void end() {}
};

// time,iface,id,node,message,signal,value,unit,label
class CsvSink final : public SignalSink {
 public:
  explicit CsvSink(OutputBuffer& out) : out_(out) {}
  void begin() override;
  void frame(const LogFrame& f, const DecodedFrame& d) override;

 private:
  OutputBuffer& out_;
  TimeFormatter time_;
  std::string shared_;  // the current frame's shared columns (and room to copy them by block)
  InterfaceField iface_;
};

// The wide CSV: one row per frame, a column per signal (what pandas, PlotJuggler's CSV loader and
// spreadsheets read):
//   time,dir,iface,id,node,message,<signal>,<signal>_name,...
// `only` (a --message filter) gives that message's signals as bare names; without it every
// message's signals are columns, named message.signal, in the spec's order, and a row fills its
// message's. An enum signal has a column of its value's name beside the raw value (<signal>_name),
// a fault or status bit word one of the set bits' names joined by '|' (<signal>_names). dir is R
// or T where the log has it, else empty; a signal the frame's layout lacks (FD-only on a classic
// frame) is an empty cell, never 0. The empty cells are not written: the output buffer is kept
// filled with commas (OutputBuffer::set_fill, from begin() or the first row on), so nothing else
// writes to it while the sink does.
class WideCsvSink final : public SignalSink {
 public:
  WideCsvSink(OutputBuffer& out, const protocol::MessageInfo* only);
  void begin() override;
  void frame(const LogFrame& f, const DecodedFrame& d) override;
  // The header's column names (tests).
  const std::vector<std::string>& columns() const { return columns_; }

 private:
  enum class Names : uint8_t { none, enumeration, fault_bits, status_bits };
  // Per spec signal, what the row loop needs, in one place (one load a signal).
  struct Column {
    int32_t column = -1;        // its value's column (-1: not a column)
    int32_t small = -1;         // its entry in small_ (-1: none)
    Names names = Names::none;  // the column of names beside it
    bool from_raw = false;      // a scaled signal written as the decimal of its raw field
  };
  OutputBuffer& out_;
  TimeFormatter time_;
  std::vector<std::string> columns_;  // after time,dir,iface,id,node,message
  std::array<Column, protocol::kSignals.size()> signal_column_{};
  // Per spec signal with few values (enums, bools): ",value,name" of each value, comma-padded to
  // a 32-byte slot when it fits (one copy instead of a number's and a name's text).
  struct SmallTexts {
    std::array<std::array<char, 32>, 33> text;
    std::array<uint8_t, 33> length;  // 0: no text (a value past the table)
  };
  std::vector<SmallTexts> small_;
  // Per 11-bit identifier: ",0x181,1,telemetry_fast" (built on its first frame), padded to a
  // 64-byte block.
  std::vector<std::array<char, 64>> id_text_;
  std::vector<uint8_t> id_length_;  // 0: not built yet
  std::size_t longest_names_ = 0;   // the longest text of a names column
  InterfaceField iface_;
};

// Names of the bits set in a fault word (enum fault) or a tick's status bits (app::StatusBit),
// joined by '|' ("" for none; an undefined bit as bitK).
std::string fault_bit_names(uint64_t bits);
std::string status_bit_names(uint64_t bits);
// Whether a spec signal is a fault or status bit word the wide CSV names.
bool is_fault_word(const protocol::SignalInfo& s);
bool is_status_word(const protocol::SignalInfo& s);

// JSON: an array of frame objects (lines = false) or one object per line (JSON lines).
// {"t":..., "iface":..., "id":..., "node":..., "message":..., "fd":...,
//  "signals":[{"name":..., "value":..., "unit":..., "label":...}, ...]}
class JsonSink final : public SignalSink {
 public:
  JsonSink(OutputBuffer& out, bool lines) : out_(out), lines_(lines) {}
  void begin() override;
  void frame(const LogFrame& f, const DecodedFrame& d) override;
  void end() override;

 private:
  OutputBuffer& out_;
  bool lines_;
  bool first_ = true;
  TimeFormatter time_;
};

struct DecodeOptions {
  std::optional<uint8_t> node;                     // only frames of this node (from the identifier)
  const protocol::MessageInfo* message = nullptr;  // only this message
  std::optional<double> from_s;                    // seconds after the first frame of the log
  std::optional<double> to_s;
  bool strict = false;   // stop at the first error
  unsigned threads = 1;  // 2: parse and decode on this thread, format on another
};

struct DecodeSummary {
  uint64_t lines = 0;
  uint64_t frames = 0;        // frames read (valid lines)
  uint64_t selected = 0;      // frames that passed the filters
  uint64_t decoded = 0;       // frames decoded
  uint64_t signals = 0;       // signal values written
  uint64_t error_frames = 0;  // CAN error frames in the log (bus errors, not input errors)
  std::array<uint64_t, protocol::kFunctionCount> per_function{};  // decoded, by function code
  ErrorCounts errors;                                             // read and decode errors by kind
  bool stopped = false;                                           // strict mode stopped at an error
};

// Reads every frame of `reader`, decodes the selected ones into `sink`, and counts. on_error is
// called for each error (line number, kind, message); on_progress every 64k lines.
DecodeSummary run_decode(LogReader& reader, const DecodeOptions& options, SignalSink& sink,
                         const std::function<void(const LogError&)>& on_error,
                         const std::function<void(const LogReader&)>& on_progress = {});

// What a rejected frame counts as, and why, for a codec status (`unknown` is the reason used for
// DecodeStatus::unknown_id and anything else): one wording for decode and firmware replay.
struct DecodeRejection {
  ErrorKind kind;
  const char* why;
};
DecodeRejection decode_rejection(protocol::DecodeStatus status, const char* unknown);

}  // namespace tjc::can_log
