// The sinks of decoded frames: CSV (one row per signal, or one per frame: wide) and JSON (one
// object per frame), written
// into the output buffer through the formatter (signal_format.hpp).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "can_replay/signal_decode.hpp"
#include "signal_format.hpp"
#include "word_ops.hpp"

namespace tjc::can_log {

namespace {

// The room a frame's shared columns take at most, besides the message name: the time (at most
// 40, TimeFormatter's room), the interface quoted with every character doubled (2 + 2 * 31), the
// extended id (10), the node and the separators.
constexpr std::size_t kFrameColumnsRoom = 160;

}  // namespace

inline const std::array<char, 2 + 2 * kMaxIfaceLength>& InterfaceField::field(const LogFrame& f,
                                                                              std::size_t& length) {
  // The first name_length_ bytes compared (the bytes past a name are not set): one masked word
  // for the usual short names.
  bool same = f.iface_length == name_length_;
  if (same && name_length_ < 8) {
    const uint64_t mask = (uint64_t{1} << (8 * name_length_)) - 1u;
    same = ((word::load8(f.iface.data()) ^ word::load8(name_.data())) & mask) == 0;
  } else if (same) {
    same = std::memcmp(f.iface.data(), name_.data(), name_length_) == 0;
  }
  if (!same) {
    name_ = f.iface;
    name_length_ = f.iface_length;
    field_.fill(',');
    text::Appender a(field_.data(), field_.data() + field_.size());
    text::put_csv_interface(a, f.interface_name());
    length_ = static_cast<std::size_t>(a.pos() - field_.data());
  }
  length = length_;
  return field_;
}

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
  std::size_t iface_length = 0;
  const auto& iface = iface_.field(f, iface_length);
  s.put_head(iface, iface_length);
  s.put(',');
  text::put_hex_id(s, f);
  s.put(',');
  s.put_unsigned(d.node);
  s.put(',');
  s.put_slot(message);
  const std::size_t shared = static_cast<std::size_t>(s.pos() - shared_.data());

  // Per row: the shared block, the name's slot, the value, the tail's slot.
  const std::size_t row_room =
      shared + text::Appender::kBlock + t.longest_row_room + text::kMaxValueText;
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

// ---- wide CSV ----

namespace tjc::can_log {

namespace {

// A tick's status bits (app::StatusBit, firmware/app/include/app/joint_types.hpp: bit 0, 1, 2).
constexpr std::array<std::string_view, 3> kStatusBitNames = {"output_saturated",
                                                             "torque_ref_limited", "dob_saturated"};

// The fault enum's name of each bit (empty where the enum has none).
const std::array<std::string_view, 64>& fault_names_by_bit() {
  static const std::array<std::string_view, 64> names = [] {
    std::array<std::string_view, 64> n{};
    for (const protocol::EnumValueInfo& v : protocol::kEnumValues) {
      if (v.enum_name == "fault" && v.value < n.size()) n[v.value] = v.name;
    }
    return n;
  }();
  return names;
}

// The longest "bitK" of an undefined bit, and the '|' before it.
constexpr std::size_t kUndefinedBitText = 6;

template <class NameOf>
void put_bits(text::Appender& o, uint64_t bits, NameOf name_of) {
  bool first = true;
  for (unsigned b = 0; bits != 0 && b < 64; ++b, bits >>= 1) {
    if ((bits & 1u) == 0) continue;
    if (!first) o.put('|');
    first = false;
    const std::string_view n = name_of(b);
    if (n.empty()) {
      o.put("bit");
      o.put_unsigned(b);
    } else {
      o.put(n);
    }
  }
}

std::string_view status_name(unsigned b) {
  return b < kStatusBitNames.size() ? kStatusBitNames[b] : std::string_view{};
}
std::string_view fault_name(unsigned b) {
  return fault_names_by_bit()[b];
}

template <class NameOf>
std::string bit_names(uint64_t bits, NameOf name_of) {
  std::string s(64 * (32 + kUndefinedBitText), '\0');
  text::Appender o(s.data(), s.data() + s.size());
  put_bits(o, bits, name_of);
  s.resize(static_cast<std::size_t>(o.pos() - s.data()));
  return s;
}

}  // namespace

std::string fault_bit_names(uint64_t bits) {
  return bit_names(bits, fault_name);
}
std::string status_bit_names(uint64_t bits) {
  return bit_names(bits, status_name);
}

bool is_fault_word(const protocol::SignalInfo& s) {
  return s.type == protocol::SignalType::integer && (s.name == "faults" || s.name == "new_faults");
}
bool is_status_word(const protocol::SignalInfo& s) {
  return s.type == protocol::SignalType::integer && s.message == "telemetry_slow" &&
         s.name == "status";
}

WideCsvSink::WideCsvSink(OutputBuffer& out, const protocol::MessageInfo* only) : out_(out) {
  for (const protocol::MessageInfo& m : protocol::kMessages) {
    if (only != nullptr && &m != only && m.function != only->function) continue;
    for (std::size_t i = m.first_signal; i < m.first_signal + m.signal_count; ++i) {
      const protocol::SignalInfo& s = protocol::kSignals[i];
      Column& col = signal_column_[i];
      std::string name =
          only != nullptr ? std::string(s.name) : std::string(m.name).append(".").append(s.name);
      col.column = static_cast<int32_t>(columns_.size());
      columns_.push_back(name);
      std::size_t longest = 0;
      if (s.type == protocol::SignalType::enumeration) {
        col.names = Names::enumeration;
        columns_.push_back(name + "_name");
        for (const std::string_view l : text::tables().labels[i])
          longest = std::max(longest, l.size());
      } else if (is_fault_word(s) || is_status_word(s)) {
        col.names = is_fault_word(s) ? Names::fault_bits : Names::status_bits;
        columns_.push_back(name + "_names");
        for (unsigned b = 0; b < s.length; ++b) {
          const std::string_view n = is_fault_word(s) ? fault_name(b) : status_name(b);
          longest += 1 + (n.empty() ? kUndefinedBitText : n.size());
        }
      }
      longest_names_ = std::max(longest_names_, longest);
      col.from_raw = s.type == protocol::SignalType::scaled &&
                     text::tables().formats[i].kind == text::ValueFormat::decimal;
      const bool is_bool = s.type == protocol::SignalType::boolean;
      if (is_bool || s.type == protocol::SignalType::enumeration) {
        col.small = static_cast<int32_t>(small_.size());
        SmallTexts& texts = small_.emplace_back();
        texts.length.fill(0);
        for (unsigned v = 0; v < (is_bool ? 2u : 32u); ++v) {
          std::string cell(",");
          cell.append(std::to_string(v));
          if (!is_bool) cell.append(",").append(text::tables().labels[i][v]);
          if (cell.size() > texts.text[v].size()) continue;  // written the long way
          texts.text[v].fill(',');  // the next empty column, when copied past the text
          std::memcpy(texts.text[v].data(), cell.data(), cell.size());
          texts.length[v] = static_cast<uint8_t>(cell.size());
        }
      }
    }
  }
  id_text_.resize(std::size_t{1} << 11);
  id_length_.assign(std::size_t{1} << 11, 0);
}

void WideCsvSink::begin() {
  std::string header = "time,dir,iface,id,node,message";
  for (const std::string& c : columns_) header.append(",").append(c);
  header.push_back('\n');
  out_.write(header);
  // The rows' empty columns are the buffer's commas, skipped; every text is written exactly or
  // from a slot padded with commas.
  out_.set_fill(',');
}

void WideCsvSink::frame(const LogFrame& f, const DecodedFrame& d) {
  if (!out_.filled()) out_.set_fill(',');  // (rows without begin(): tests, the fuzzer)
  const text::Tables& t = text::tables();
  const std::size_t room = kFrameColumnsRoom + d.message->name.size() + columns_.size() + 1 +
                           d.count * (text::kMaxValueText + longest_names_ + 2);
  char* const start = out_.reserve(room);
  text::Appender o(start, start + room);
  o.put_number_text(time_.format(f.timestamp_ns, o.pos()));
  // ",R," / ",T," / ",," as one 4-byte copy (a comma past the text).
  static constexpr std::array<std::array<char, 4>, 3> kDirection = {
      {{',', ',', ',', ','}, {',', 'R', ',', ','}, {',', 'T', ',', ','}}};
  static_assert(static_cast<int>(Direction::rx) == 1 && static_cast<int>(Direction::tx) == 2);
  const auto dir = static_cast<std::size_t>(f.direction);
  o.put_head(kDirection[dir < 3 ? dir : 0], dir == 0 || dir >= 3 ? 2 : 3);
  std::size_t iface_length = 0;
  const auto& iface = iface_.field(f, iface_length);
  o.put_head(iface, iface_length);
  // The frame's id, node and message: decoded frames have standard ids.
  const std::size_t id = f.id & 0x7FFu;
  if (id_length_[id] == 0) {
    std::array<char, 64>& slot = id_text_[id];
    slot.fill(',');
    text::Appender a(slot.data(), slot.data() + slot.size());
    a.put(',');
    text::put_hex_id(a, f);
    a.put(',');
    a.put_unsigned(d.node);
    a.put(',');
    a.put(d.message->name.substr(0, 40));  // the spec's names are short; 64 bytes in all
    id_length_[id] = static_cast<uint8_t>(a.pos() - slot.data());
  }
  o.put_head(id_text_[id], id_length_[id]);
  // Each column is a comma and its text; the columns of other messages and the signals this
  // frame's layout lacks are their commas only. The tables in locals: the appender's stores
  // could alias the members, which the compiler would otherwise load again after each.
  const Column* const columns = signal_column_.data();
  const SmallTexts* const small_texts = small_.data();
  std::size_t column = 0;
  for (const DecodedSignal& sig : d.view()) {
    const Column col = columns[sig.index];
    if (col.column < 0) continue;
    const auto c = static_cast<std::size_t>(col.column);
    if (col.small >= 0 && sig.value >= 0.0 && sig.value < 32.0) {
      const SmallTexts& small = small_texts[col.small];
      const auto v = static_cast<unsigned>(sig.value);
      const uint8_t n = small.length[v];
      if (n != 0) {
        o.skip(c - column);
        o.put_head(small.text[v], n);
        column = c + (col.names == Names::none ? 1 : 2);
        continue;
      }
    }
    o.skip(c - column + 1);
    if (col.from_raw) {  // put_value's decimal, from the raw field instead of the value
      const text::ValueFormat& vf = t.formats[sig.index];
      const int64_t n = int64_t{sig.raw} * vf.mul + vf.add;
      if (n < 0) o.put('-');
      text::put_decimal(o, n < 0 ? 0u - static_cast<uint64_t>(n) : static_cast<uint64_t>(n),
                        vf.decimals);
    } else {
      text::put_value(o, t, sig.index, sig.value);
    }
    column = c + 1;
    if (col.names == Names::none) continue;
    o.put(',');
    ++column;
    if (col.names == Names::enumeration) {
      o.put(t.labels[sig.index][text::Tables::label_slot(sig.value)]);
    } else {
      const auto bits = static_cast<uint64_t>(sig.value);
      if (col.names == Names::fault_bits) {
        put_bits(o, bits, fault_name);
      } else {
        put_bits(o, bits, status_name);
      }
    }
  }
  o.skip(columns_.size() - column);
  o.put('\n');
  out_.commit(static_cast<std::size_t>(o.pos() - start));
}

}  // namespace tjc::can_log
