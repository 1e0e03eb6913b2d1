// canprobe: sends or receives frames through the project's SocketCAN driver, in cansend/candump -L
// syntax, so VM scripts can check the driver against can-utils (cansend, candump).
//   canprobe send IFACE FRAME...           FRAME: 123#DEADBEEF, 1ABCDEF0#01, 123#R, 456##1AABB..
//   canprobe recv IFACE COUNT TIMEOUT_MS   prints COUNT frames, one a line; exit 1 on a timeout
// Exit status: 0 ok, 1 a frame not sent/received in time, 2 bad arguments or the port would not
// open.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "hal/socketcan_port.hpp"
#include "socketcan_vm_support.hpp"

namespace {

using namespace tjc::hal;

int hex(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool parse(const std::string& text, CanFrame& f) {
  const std::size_t hash = text.find('#');
  if (hash == std::string::npos || hash == 0) return false;
  f = CanFrame{};
  f.extended = hash == 8;
  f.id = static_cast<uint32_t>(std::strtoul(text.substr(0, hash).c_str(), nullptr, 16));
  std::size_t i = hash + 1;
  if (i < text.size() && text[i] == '#') {
    f.fd = true;
    if (++i >= text.size() || hex(text[i]) < 0) return false;
    f.brs = (hex(text[i]) & 1) != 0;
    ++i;
  } else if (i < text.size() && (text[i] == 'R' || text[i] == 'r')) {
    f.remote = true;
    f.length = i + 1 < text.size() ? static_cast<uint8_t>(hex(text[i + 1])) : 0;
    return true;
  }
  for (; i < text.size(); i += 2) {
    if (text[i] == '.') {
      --i;
      continue;
    }
    if (i + 1 >= text.size() || hex(text[i]) < 0 || hex(text[i + 1]) < 0) return false;
    if (f.length >= kCanFdMaxLength) return false;
    f.data[f.length++] = static_cast<uint8_t>(hex(text[i]) * 16 + hex(text[i + 1]));
  }
  return true;
}

void print(const CanFrame& f) {
  if (f.extended) {
    std::printf("%08X", static_cast<unsigned>(f.id));
  } else {
    std::printf("%03X", static_cast<unsigned>(f.id));
  }
  if (f.fd) {
    std::printf("##%X", (f.brs ? 1u : 0u) | (f.esi ? 2u : 0u));
  } else {
    std::printf("#");
    if (f.remote) {
      std::printf("R%s\n", f.length ? std::to_string(f.length).c_str() : "");
      return;
    }
  }
  for (uint8_t i = 0; i < f.length; ++i) std::printf("%02X", f.data[i]);
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: canprobe send IFACE FRAME... | canprobe recv IFACE COUNT MS\n");
    return 2;
  }
  const std::string mode = argv[1];
  SocketCanOpenResult r = SocketCanPort::open(argv[2]);
  if (!r) {
    std::fprintf(stderr, "canprobe: %s\n", r.error.c_str());
    return 2;
  }
  SocketCanPort& port = *r.port;
  if (mode == "send") {
    for (int i = 3; i < argc; ++i) {
      CanFrame f;
      if (!parse(argv[i], f)) {
        std::fprintf(stderr, "canprobe: bad frame '%s'\n", argv[i]);
        return 2;
      }
      const CanStatus s = port.send(f);
      if (s != CanStatus::ok) {
        std::fprintf(stderr, "canprobe: send %s: %s (%s)\n", argv[i], to_string(s),
                     port.last_error().c_str());
        return 1;
      }
    }
    return 0;
  }
  if (mode == "recv" && argc == 5) {
    const int count = std::atoi(argv[3]);
    const int timeout_ms = std::atoi(argv[4]);
    for (int i = 0; i < count; ++i) {
      CanFrame f;
      const CanStatus s = tjc::test::receive_within(port, f, timeout_ms);
      if (s != CanStatus::ok) {
        std::fprintf(stderr, "canprobe: frame %d of %d: %s %s\n", i + 1, count, to_string(s),
                     port.last_error().c_str());
        return 1;
      }
      print(f);
      std::fflush(stdout);
    }
    return 0;
  }
  std::fprintf(stderr, "canprobe: unknown mode '%s'\n", mode.c_str());
  return 2;
}
