// The sinks of decoded frames: CSV (one row per signal) and JSON (one object per frame), written
// into the output buffer through the formatter (signal_format.hpp).
#include <cstddef>
#include <string>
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
  const text::SlotText& message = t.message_name[d.message->function];
  // The columns every row of this frame shares, formatted once into shared_ and copied into each
  // row as one block.
  const std::size_t shared_room = kFrameColumnsRoom + message.room() + text::Appender::kBlock;
  if (shared_.size() < shared_room) shared_.resize(shared_room);
  text::Appender s(shared_.data(), shared_.data() + shared_.size());
  s.put_number_text(time_.format(f.timestamp_ns, s.pos()));
  s.put(',');
  const std::string_view iface = f.interface_name();
  if (iface != iface_name_) {  // the interface's CSV field, kept while it repeats
    iface_name_.assign(iface);
    text::Appender a(iface_field_.data(), iface_field_.data() + iface_field_.size());
    text::put_csv_interface(a, iface);
    iface_field_length_ = static_cast<std::size_t>(a.pos() - iface_field_.data());
  }
  s.put_head(iface_field_, iface_field_length_);
  s.put(',');
  text::put_hex_id(s, f);
  s.put(',');
  s.put_unsigned(d.node);
  s.put(',');
  s.put_slot(message);
  const std::size_t shared = static_cast<std::size_t>(s.pos() - shared_.data());

  // Per row: the shared block, the name's slot, the value, the tail's slot.
  const std::size_t row_room = (shared > text::Appender::kBlock ? shared : text::Appender::kBlock) +
                               t.longest_row_room + text::kMaxValueText;
  char* const start = out_.reserve(d.count * row_room);
  text::Appender o(start, start + d.count * row_room);
  for (const DecodedSignal& sig : d.view()) {
    o.put_block(shared_.data(), shared);
    o.put_slot(t.signal_name[sig.index]);
    text::put_value(o, t, sig.index, sig.value);
    o.put_slot(t.tail(sig.index, sig.value));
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
