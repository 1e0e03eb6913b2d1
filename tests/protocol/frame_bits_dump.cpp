// hal/can_frame_time.hpp's worst-case bit counts for every message of the codec (and every
// payload length) as JSON, for check_frame_bits.py to compare with the generator's.
#include <cstdint>
#include <cstdio>

#include "hal/can_frame_time.hpp"
#include "protocol/protocol.hpp"

namespace {

constexpr tjc::hal::CanFrameFormat kClassic{};
constexpr tjc::hal::CanFrameFormat kFd{.extended = false, .fd = true, .brs = true};

void print_bits(uint32_t classic_length, uint32_t fd_length) {
  const tjc::hal::CanFrameBits c = tjc::hal::worst_case_frame_bits(classic_length, kClassic);
  const tjc::hal::CanFrameBits f = tjc::hal::worst_case_frame_bits(fd_length, kFd);
  std::printf("\"classic_bits\": %u, \"fd_nominal_bits\": %u, \"fd_data_bits\": %u}",
              static_cast<unsigned>(c.total()), static_cast<unsigned>(f.nominal),
              static_cast<unsigned>(f.data));
}

}  // namespace

int main() {
  std::printf("{\"messages\": [\n");
  bool first = true;
  for (const tjc::protocol::MessageInfo& m : tjc::protocol::kMessages) {
    std::printf("%s  {\"name\": \"%.*s\", ", first ? "" : ",\n", static_cast<int>(m.name.size()),
                m.name.data());
    print_bits(m.classic_length, m.fd_length);
    first = false;
  }
  // Every payload length: classic ones up to 8 (longer: the FD bits only).
  std::printf("\n], \"lengths\": [\n");
  for (uint32_t n = 0; n <= 64; ++n) {
    std::printf("%s  {\"length\": %u, ", n == 0 ? "" : ",\n", static_cast<unsigned>(n));
    print_bits(n <= 8 ? n : 8, n);
  }
  std::printf("\n]}\n");
  return std::ferror(stdout) != 0 || std::fflush(stdout) != 0 ? 1 : 0;
}
