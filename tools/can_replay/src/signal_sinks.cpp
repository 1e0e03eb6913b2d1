// The sinks of decoded frames: CSV (one row per signal) and JSON (one object per frame), written
// into the output buffer through the formatter (signal_format.hpp).
#include <cstddef>
#include <string_view>

#include "can_replay/signal_decode.hpp"
#include "signal_format.hpp"

namespace tjc::can_log {

namespace {

// The room a frame's shared columns take at most, besides the message name: the time (at most
// 40, TimeFormatter's room), the interface quoted with every character doubled (2 + 2 * 31), the
// extended id (10), the node and the separators.
constexpr std::size_t kFrameColumnsRoom = 160;

}  // namespace

// ---- CSV ----

void CsvSink::begin() {
  out_.write("time,iface,id,node,message,signal,value,unit,label\n");
}

void CsvSink::frame(const LogFrame& f, const DecodedFrame& d) {
  const text::Tables& t = text::tables();
  const std::string_view message = t.message_name[d.message->function];
  const std::size_t row_room =
      kFrameColumnsRoom + message.size() + t.longest_row_text + text::kMaxValueText;
  char* const start = out_.reserve(d.count * row_room);
  // The columns every row of this frame shares, written once as the first row's start and
  // copied from there for the others.
  text::Appender o(start, start + d.count * row_room);
  o.put_number_text(time_.format(f.timestamp_ns, o.pos()));
  o.put(',');
  text::put_csv_interface(o, f.interface_name());
  o.put(',');
  text::put_hex_id(o, f);
  o.put(',');
  o.put_number(d.node);
  o.put(',');
  o.put(message);
  const std::string_view shared(start, static_cast<std::size_t>(o.pos() - start));
  bool first = true;
  for (const DecodedSignal& s : d.view()) {
    if (!first) o.put(shared);
    first = false;
    o.put(t.signal_name[s.index]);
    text::put_value(o, t, s.index, s.value);
    o.put(t.tail(s.index, s.value));
  }
  out_.commit(static_cast<std::size_t>(o.pos() - start));
}

// ---- JSON ----

void JsonSink::begin() {
  if (!lines_) out_.write("[\n");
}

void JsonSink::frame(const LogFrame& f, const DecodedFrame& d) {
  // The frame's members, then per signal its name, value, unit and label (longest_row_text holds
  // the longest name, unit and label together) and 42 bytes of JSON around them.
  const text::Tables& t = text::tables();
  const std::size_t room = kFrameColumnsRoom + 64 + d.message->name.size() +
                           d.count * (t.longest_row_text + text::kMaxValueText + 48);
  char* const start = out_.reserve(room);
  text::Appender o(start, start + room);
  if (!lines_ && !first_) o.put(",\n");
  first_ = false;
  o.put("{\"t\":");
  o.put_number_text(time_.format(f.timestamp_ns, o.pos()));
  o.put(",\"iface\":");
  text::put_json_string(o, f.interface_name());
  o.put(",\"id\":");
  o.put_number(f.id);
  o.put(",\"node\":");
  o.put_number(d.node);
  o.put(",\"message\":\"");
  o.put(d.message->name);
  o.put(d.fd_layout ? "\",\"fd\":true,\"signals\":[" : "\",\"fd\":false,\"signals\":[");
  bool first = true;
  for (const DecodedSignal& s : d.view()) {
    const protocol::SignalInfo& info = protocol::kSignals[s.index];
    if (!first) o.put(',');
    first = false;
    o.put("{\"name\":\"");
    o.put(info.name);
    o.put("\",\"value\":");
    text::put_value(o, t, s.index, s.value);
    o.put(",\"unit\":\"");
    o.put(info.unit);
    o.put('"');
    if (info.type == protocol::SignalType::enumeration) {
      o.put(",\"label\":\"");
      o.put(enum_label(s.index, s.value));
      o.put('"');
    }
    o.put('}');
  }
  o.put("]}");
  if (lines_) o.put('\n');
  out_.commit(static_cast<std::size_t>(o.pos() - start));
}

void JsonSink::end() {
  if (!lines_) out_.write(first_ ? "]\n" : "\n]\n");
}

}  // namespace tjc::can_log
