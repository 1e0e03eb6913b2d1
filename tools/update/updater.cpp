#include "updater.hpp"

#include <algorithm>
#include <cstdio>

#include "storage/crc32.hpp"

namespace tjc::update {
namespace {

namespace p = tjc::protocol;

std::string hex(uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08X", v);
  return b;
}

const char* result_name(p::UpdateResult r) {
  return std::string_view(p::to_string(r)).data();
}

Outcome failed(Outcome out, client::ErrorCode code, std::string message) {
  out.ok = false;
  out.code = code;
  out.message = std::move(message);
  return out;
}

}  // namespace

std::string check_file(std::span<const uint8_t> file, boot::ImageHeader* header) {
  // The load address and the board are the joint's to check (its slot): 0 skips them here.
  const boot::ImageTarget any{0, 0, kMaxImageBytes};
  const boot::ImageCheck c = boot::check_image(file, any);
  if (c == boot::ImageCheck::ok && header != nullptr) *header = boot::parse_header(file);
  if (c == boot::ImageCheck::ok) return {};
  std::string why = boot::to_string(c);
  if (c == boot::ImageCheck::truncated) {
    why += " (" + std::to_string(file.size()) + " bytes";
    if (file.size() >= boot::field::checked_end) {
      why += ", the header says " +
             std::to_string(uint64_t{boot::kHeaderBytes} + boot::parse_header(file).image_size);
    }
    why += ")";
  } else if (c == boot::ImageCheck::oversized) {
    why += " (" + std::to_string(file.size()) + " bytes, the header says " +
           std::to_string(uint64_t{boot::kHeaderBytes} + boot::parse_header(file).image_size) + ")";
  } else if (c == boot::ImageCheck::too_large) {
    why += " (image " + std::to_string(boot::parse_header(file).image_size) + " bytes, at most " +
           std::to_string(kMaxImageBytes) + ")";
  }
  return why;
}

std::string version_text(uint32_t v) {
  return std::to_string(v >> 16) + "." + std::to_string((v >> 8) & 0xFFu) + "." +
         std::to_string(v & 0xFFu);
}

bool Updater::next_status(uint8_t node, uint64_t deadline_us, p::UpdateStatus& s) {
  hal::CanFrame f;
  while (true) {
    while (bus_.receive(f)) {
      if (f.extended || f.remote || f.id != p::UpdateStatus::can_id(node)) continue;
      if (p::decode(f.payload(), &s) == p::DecodeStatus::ok) return true;
    }
    if (bus_.now_us() >= deadline_us) return false;
    bus_.wait_until(deadline_us);
  }
}

bool Updater::command(uint8_t node, p::UpdateOp op, uint32_t value, uint64_t timeout_us,
                      const std::function<bool(const p::UpdateStatus&)>& done,
                      const std::function<const char*(const p::UpdateStatus&)>& fail,
                      p::UpdateStatus* last, Outcome& out) {
  p::UpdateCommand c;
  c.op = op;
  c.value = value;
  p::Frame f;
  if (p::encode_frame(c, node, false, f) != p::EncodeStatus::ok) {
    out = failed(out, client::ErrorCode::invalid_argument, "cannot encode update_command");
    return false;
  }
  hal::CanFrame frame{};
  frame.id = f.id;
  frame.length = f.length;
  std::copy_n(f.data.begin(), f.length, frame.data.begin());
  const uint64_t end = bus_.now_us() + timeout_us;
  for (int attempt = 0; attempt <= options_.retries || bus_.now_us() < end; ++attempt) {
    if (!bus_.send(frame)) {
      out = failed(out, client::ErrorCode::transport, "send: " + bus_.last_error());
      return false;
    }
    const uint64_t deadline = bus_.now_us() + options_.answer_timeout_us;
    p::UpdateStatus s;
    while (next_status(node, deadline, s)) {
      if (last != nullptr) *last = s;
      if (done(s)) return true;
      if (const char* why = fail ? fail(s) : nullptr; why != nullptr) {
        out = failed(out, client::ErrorCode::refused,
                     std::string(p::to_string(op)) + " refused: " + why);
        return false;
      }
      if (bus_.now_us() >= deadline) break;
    }
  }
  out = failed(out, client::ErrorCode::timeout,
               "no answer to update_command " + std::string(p::to_string(op)));
  return false;
}

bool Updater::send_data(uint8_t node, std::span<const uint8_t> file, uint32_t offset) {
  p::UpdateData d;
  d.offset = offset;
  d.data.fill(0xFF);
  const uint32_t chunk = options_.fd ? static_cast<uint32_t>(d.data.size())
                                     : static_cast<uint32_t>(p::UpdateData::kDataClassicCount);
  const uint32_t n = std::min<uint32_t>(chunk, static_cast<uint32_t>(file.size()) - offset);
  std::copy_n(file.begin() + offset, n, d.data.begin());
  p::Frame f;
  if (p::encode_frame(d, node, options_.fd, f) != p::EncodeStatus::ok) return false;
  hal::CanFrame frame{};
  frame.id = f.id;
  frame.fd = f.fd;
  frame.brs = f.fd;
  frame.length = f.length;
  std::copy_n(f.data.begin(), f.length, frame.data.begin());
  return bus_.send(frame);
}

bool Updater::stream(uint8_t node, std::span<const uint8_t> file, const ProgressFn& progress,
                     Outcome& out) {
  const auto size = static_cast<uint32_t>(file.size());
  const uint32_t chunk =
      options_.fd ? 61u : static_cast<uint32_t>(p::UpdateData::kDataClassicCount);
  const uint64_t window = uint64_t{std::max<uint32_t>(options_.window, 1)} * chunk;
  uint32_t base = 0;            // acknowledged: the bootloader's next_offset
  uint32_t next = 0;            // the next frame to send
  uint32_t rewound = size + 1;  // the base at the last go-back on out_of_order (once per base)
  int silent = 0;               // timeouts in a row without progress
  uint32_t reported = 0;
  while (base < size) {
    while (next < size && next < base + window) {
      if (!send_data(node, file, next)) {
        out = failed(out, client::ErrorCode::transport, "send: " + bus_.last_error());
        return false;
      }
      ++out.data_frames;
      next += std::min(chunk, size - next);
    }
    p::UpdateStatus s;
    if (!next_status(node, bus_.now_us() + options_.answer_timeout_us, s)) {
      if (++silent > options_.retries) {
        out = failed(out, client::ErrorCode::timeout,
                     "no answer to update_data at offset " + std::to_string(base));
        return false;
      }
      out.retransmitted += (next - base + chunk - 1) / chunk;
      next = base;  // go back: everything after the acknowledged offset again
      continue;
    }
    if (s.state == p::BootState::idle && s.result == p::UpdateResult::flash_error) {
      out = failed(out, client::ErrorCode::refused, "the joint's flash failed while programming");
      return false;
    }
    if (s.state != p::BootState::receiving) {
      if (s.state == p::BootState::idle && s.next_offset == 0 && base > 0) {
        out = failed(
            out, client::ErrorCode::refused,
            "the bootloader lost the transfer (restarted?): " + std::string(result_name(s.result)));
        return false;
      }
      continue;  // a heartbeat or a late answer
    }
    if (s.next_offset > base && s.next_offset <= next) {
      base = s.next_offset;
      silent = 0;
      if (progress && (base - reported >= size / 100 || base == size)) {
        reported = base;
        progress("receiving", base, size);
      }
    }
    if (s.result == p::UpdateResult::out_of_order && s.next_offset == base && rewound != base) {
      rewound = base;  // one go-back per acknowledged position: the others answer old frames
      out.retransmitted += (next - base + chunk - 1) / chunk;
      next = base;
    }
  }
  return true;
}

Outcome Updater::update(uint8_t node, std::span<const uint8_t> file, const ProgressFn& progress) {
  Outcome out;
  const uint64_t start = bus_.now_us();
  boot::ImageHeader h;
  if (const std::string why = check_file(file, &h); !why.empty()) {
    return failed(out, client::ErrorCode::invalid_argument, "image refused: " + why);
  }
  if (!options_.force && h.spec_hash != p::kSpecHash) {
    return failed(out, client::ErrorCode::mismatch,
                  "image speaks protocol spec " + hex(h.spec_hash) + ", this jointctl " +
                      hex(p::kSpecHash) + " (--force to update anyway)");
  }
  const auto any = [](const p::UpdateStatus&) { return true; };
  p::UpdateStatus st;
  if (!command(node, p::UpdateOp::status, 0, 0, any, nullptr, &st, out)) return out;
  if (!options_.force && st.value != h.board_id) {
    return failed(out, client::ErrorCode::mismatch,
                  "image is for board " + hex(h.board_id) + ", node " + std::to_string(node) +
                      " is board " + hex(st.value) + " (--force to send it anyway)");
  }
  if (st.state == p::BootState::application) {
    const auto accepted = [](const p::UpdateStatus& s) {
      return s.state == p::BootState::application && s.result == p::UpdateResult::ok;
    };
    const auto refused = [](const p::UpdateStatus& s) -> const char* {
      if (s.result == p::UpdateResult::drive_enabled) {
        return "the drive is enabled (disable it first)";
      }
      return s.result == p::UpdateResult::wrong_state
                 ? "this joint cannot restart into a bootloader (its firmware has none)"
                 : nullptr;
    };
    if (!command(node, p::UpdateOp::enter_bootloader, 0, 0, accepted, refused, nullptr, out)) {
      return out;
    }
    if (progress) progress("restarting into the bootloader", 0, 0);
    const auto in_bootloader = [](const p::UpdateStatus& s) {
      return s.state != p::BootState::application;
    };
    if (!command(node, p::UpdateOp::status, 0, options_.restart_timeout_us, in_bootloader, nullptr,
                 nullptr, out)) {
      out.message = "the joint did not come back in its bootloader";
      return out;
    }
  }
  const auto size = static_cast<uint32_t>(file.size());
  if (progress) progress("erasing", 0, size);
  const auto erased = [](const p::UpdateStatus& s) {
    return s.state == p::BootState::receiving && s.next_offset == 0 &&
           s.result == p::UpdateResult::ok;
  };
  const auto erase_failed = [](const p::UpdateStatus& s) -> const char* {
    if (s.state != p::BootState::idle && s.state != p::BootState::application) return nullptr;
    switch (s.result) {
      case p::UpdateResult::too_large:
        return "the image does not fit the joint's slot (too_large)";
      case p::UpdateResult::flash_error:
        return "the joint's flash failed to erase (flash_error)";
      case p::UpdateResult::not_bootloader:
        return "the joint is not in its bootloader";
      default:
        return nullptr;
    }
  };
  if (!command(node, p::UpdateOp::erase, size, options_.erase_timeout_us, erased, erase_failed,
               nullptr, out)) {
    return out;
  }
  if (!stream(node, file, progress, out)) return out;
  const uint32_t crc = storage::crc32(file);
  if (progress) progress("verifying", size, size);
  const auto verified = [crc](const p::UpdateStatus& s) {
    return s.state == p::BootState::verified && s.value == crc;
  };
  const auto verify_failed = [](const p::UpdateStatus& s) -> const char* {
    if (s.state != p::BootState::idle) return nullptr;
    switch (s.result) {
      case p::UpdateResult::crc_mismatch:
        return "the image in the joint's flash differs from the file (crc_mismatch)";
      case p::UpdateResult::bad_header:
        return "the joint's bootloader refused the header (bad_header)";
      case p::UpdateResult::wrong_board:
        return "the joint's bootloader refused the image: another board (wrong_board)";
      case p::UpdateResult::bad_crc:
        return "the image CRC does not match its header (bad_crc)";
      case p::UpdateResult::flash_error:
        return "the joint's flash failed (flash_error)";
      default:
        return nullptr;
    }
  };
  if (!command(node, p::UpdateOp::verify, crc, 0, verified, verify_failed, nullptr, out)) {
    return out;
  }
  if (progress) progress("booting", size, size);
  const auto booting = [](const p::UpdateStatus& s) {
    return s.state == p::BootState::booting || s.state == p::BootState::application;
  };
  if (!command(node, p::UpdateOp::boot, 0, 0, booting, nullptr, nullptr, out)) return out;
  const auto running = [](const p::UpdateStatus& s) {
    return s.state == p::BootState::application;
  };
  const auto stayed = [](const p::UpdateStatus& s) -> const char* {
    return s.state == p::BootState::idle ? "the bootloader did not start the new image" : nullptr;
  };
  if (!command(node, p::UpdateOp::status, 0, options_.restart_timeout_us, running, stayed, nullptr,
               out)) {
    return out;
  }
  client::JointClient client(bus_);
  const auto v = client.get_param(node, static_cast<uint16_t>(p::ParamId::firmware_version));
  if (!v) return failed(out, v.error().code, "the new firmware: " + v.error().message);
  out.firmware_version = v->bits;
  if (v->bits != h.firmware_version) {
    return failed(out, client::ErrorCode::mismatch,
                  "the joint answers firmware " + version_text(v->bits) + ", the image is " +
                      version_text(h.firmware_version));
  }
  out.ok = true;
  out.elapsed_us = bus_.now_us() - start;
  return out;
}

}  // namespace tjc::update
