// Test helper for interop_test.py:
//   can_log_probe dump LOG          every line as tjc_can_log reads it, one JSON object per line
//   can_log_probe write-sample OUT  a sample of every frame kind, written by LogWriter
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>

#include "can_replay/log_io.hpp"

namespace {

using namespace tjc::can_log;

int dump(const char* path) {
  LogReader r;
  if (!r.open_file(path)) {
    std::fprintf(stderr, "%s\n", r.open_error().c_str());
    return 2;
  }
  LogFrame f;
  for (;;) {
    const ReadStatus s = r.next(f);
    if (s == ReadStatus::end) break;
    if (s == ReadStatus::error) {
      const std::string_view k = to_string(r.error().kind);
      std::printf("{\"line\":%llu,\"error\":\"%.*s\"}\n",
                  static_cast<unsigned long long>(r.error().line), static_cast<int>(k.size()),
                  k.data());
      if (!r.error().frame_valid) continue;
    }
    std::printf(
        "{\"line\":%llu,\"t_ns\":%llu,\"iface\":\"%.*s\",\"id\":%u,\"ext\":%s,\"rtr\":%s,\"fd\":%s,"
        "\"brs\":%s,\"esi\":%s,\"err\":%s,\"len\":%u,\"len8_dlc\":%u,\"dir\":\"%s\",\"data\":\"",
        static_cast<unsigned long long>(r.line_number()),
        static_cast<unsigned long long>(f.timestamp_ns), static_cast<int>(f.iface_length),
        f.iface.data(), f.id, f.extended ? "true" : "false", f.remote ? "true" : "false",
        f.fd ? "true" : "false", f.brs() ? "true" : "false", f.esi() ? "true" : "false",
        f.error ? "true" : "false", unsigned{f.length}, unsigned{f.len8_dlc},
        f.direction == Direction::rx   ? "R"
        : f.direction == Direction::tx ? "T"
                                       : "");
    if (!f.remote) {
      for (unsigned i = 0; i < f.length; ++i) std::printf("%02X", f.data[i]);
    }
    std::printf("\"}\n");
  }
  return r.error_counts().total() == 0 ? 0 : 1;
}

uint32_t g_seed = 12345;
uint32_t rnd() {
  g_seed = g_seed * 1664525u + 1013904223u;
  return g_seed >> 8;
}

int write_sample(const char* path) {
  OutputBuffer out;
  if (!out.open_file(path)) {
    std::fprintf(stderr, "%s\n", out.error().c_str());
    return 2;
  }
  LogWriter w(out);
  uint64_t t = 1'700'000'000'000'000'000ull;
  constexpr uint8_t kFdLengths[] = {0, 1, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  for (int i = 0; i < 400; ++i) {
    LogFrame f;
    t += (1 + rnd() % 5000) * 1000u;  // whole microseconds, as candump writes
    f.timestamp_ns = t;
    f.set_interface(i % 5 == 4 ? "can1" : "can0");
    const int kind = i % 8;
    f.extended = (rnd() & 1) != 0;
    f.id = f.extended ? rnd() & 0x1FFFFFFF : rnd() & 0x7FF;
    if (kind == 0 || kind == 1) {  // classic data
      f.length = static_cast<uint8_t>(rnd() % 9);
    } else if (kind == 2) {  // remote
      f.remote = true;
      f.length = static_cast<uint8_t>(rnd() % 9);
    } else if (kind <= 5) {  // FD, all flag combinations
      f.fd = true;
      f.fd_flags = static_cast<uint8_t>(rnd() % 4);
      f.length = kFdLengths[rnd() % sizeof kFdLengths];
    } else if (kind == 6) {  // error frame: bus error, or another class with its data
      f.extended = false;
      f.error = true;
      f.id = (rnd() & 1) ? kCanErrBusError : 0x4;  // CAN_ERR_CRTL
      f.length = 8;
    } else {  // classic, 8 bytes with a raw DLC 9..15
      f.length = 8;
      f.len8_dlc = static_cast<uint8_t>(9 + rnd() % 7);
    }
    for (unsigned k = 0; k < f.length; ++k) f.data[k] = static_cast<uint8_t>(rnd());
    if (f.error && f.id == kCanErrBusError) std::memset(f.data.data(), 0, 8);
    w.write(f);
  }
  return out.flush() ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "dump") == 0) return dump(argv[2]);
  if (argc == 3 && std::strcmp(argv[1], "write-sample") == 0) return write_sample(argv[2]);
  std::fprintf(stderr, "usage: can_log_probe dump LOG | write-sample OUT\n");
  return 2;
}
