#include "cmd_update.hpp"

#include <cstdio>
#include <span>

#include "boot/image_header.hpp"
#include "exit_status.hpp"
#include "protocol/protocol.hpp"
#include "storage/crc32.hpp"
#include "tool_common/exit_codes.hpp"
#include "tool_common/files.hpp"
#include "updater.hpp"

namespace tjc::jointctl {
namespace {

// Larger than any slot, so an oversized file is read and named as such.
constexpr std::size_t kMaxFileBytes = std::size_t{1} << 20;

// An image the bootloader refuses is a bad input file (8), not a usage error.
int update_exit_code(client::ErrorCode c) {
  return c == client::ErrorCode::invalid_argument ? tools::kInput : exit_code(c);
}

const char* board_name(uint32_t id) {
  switch (id) {
    case boot::kBoardStm32f405Joint:
      return "STM32F405 joint board";
    case boot::kBoardSilJoint:
      return "joint_sil";
    default:
      return "unknown board";
  }
}

// The file's bytes, or an exit code with the message printed.
int read_image(const std::string& path, std::vector<uint8_t>& bytes) {
  std::string text;
  if (const std::string e = tools::read_regular_file(path, kMaxFileBytes, &text); !e.empty()) {
    std::fprintf(stderr, "jointctl: update: %s\n", e.c_str());
    return tools::kInput;
  }
  bytes.assign(text.begin(), text.end());
  return tools::kOk;
}

}  // namespace

std::unique_ptr<UpdateCommand> add_update_command(CLI::App& parent) {
  auto u = std::make_unique<UpdateCommand>();
  u->app = parent.add_subcommand(
      "update", "firmware update over CAN: take the joint into its bootloader, send FILE, boot it");
  u->app->add_option("file", u->file, "update image (the build's <image>.bin with its header)")
      ->required();
  u->app->add_option("-n,--node", u->nodes, "joint(s) to update, one after the other")
      ->check(CLI::Range(1, 63));
  u->app->add_flag("--force", u->force,
                   "send an image for another board or protocol spec (the joint's bootloader "
                   "still refuses another board's)");
  u->app->add_flag("--inspect", u->inspect, "print FILE's header and checks; talk to no joint");
  u->app->add_option("--window", u->window, "update_data frames in flight (bxCAN keeps 3)")
      ->check(CLI::Range(1, 64));
  return u;
}

bool update_inspect_only(const CLI::App& parent, const UpdateCommand& u) {
  const auto subs = parent.get_subcommands();
  return u.inspect && subs.size() == 1 && subs.front() == u.app;
}

int run_update_inspect(const UpdateCommand& u) {
  std::vector<uint8_t> bytes;
  if (const int rc = read_image(u.file, bytes); rc != tools::kOk) return rc;
  boot::ImageHeader h;
  const std::string why = update::check_file(bytes, &h);
  if (!why.empty()) {
    std::fprintf(stderr, "jointctl: update: %s: refused: %s\n", u.file.c_str(), why.c_str());
    return tools::kInput;
  }
  std::printf("%s: tjc update image, format %u, %zu bytes\n", u.file.c_str(),
              unsigned{h.format_version}, bytes.size());
  std::printf("  image:         %u bytes, CRC-32 0x%08X (ok)\n", h.image_size, h.image_crc);
  std::printf("  firmware:      %s\n", update::version_text(h.firmware_version).c_str());
  std::printf("  protocol spec: 0x%08X (%s)\n", h.spec_hash,
              h.spec_hash == protocol::kSpecHash ? "this jointctl's"
                                                 : "differs from this jointctl's: --force");
  std::printf("  board:         0x%08X (%s)\n", h.board_id, board_name(h.board_id));
  std::printf("  load address:  0x%08X\n", h.load_address);
  std::printf("  stream CRC-32: 0x%08X (what verify checks)\n", storage::crc32(bytes));
  return tools::kOk;
}

int run_update(const UpdateCommand& u, client::HostBus& bus, bool fd, int default_node) {
  if (u.inspect) return run_update_inspect(u);
  std::vector<uint8_t> bytes;
  if (const int rc = read_image(u.file, bytes); rc != tools::kOk) return rc;
  boot::ImageHeader h;
  if (const std::string why = update::check_file(bytes, &h); !why.empty()) {
    std::fprintf(stderr, "jointctl: update: %s: refused: %s\n", u.file.c_str(), why.c_str());
    return tools::kInput;
  }
  std::vector<int> nodes = u.nodes;
  if (nodes.empty()) nodes.push_back(default_node);
  update::Options o;
  o.fd = fd;
  o.force = u.force;
  o.window = u.window;
  update::Updater updater(bus, o);
  for (const int node : nodes) {
    int last_percent = -1;
    std::string last_phase;
    const auto progress = [&](const char* phase, uint32_t done, uint32_t total) {
      if (last_phase != phase) {
        last_phase = phase;
        last_percent = -1;
        if (total == 0 || done == total || std::string_view(phase) != "receiving") {
          std::fprintf(stderr, "node %d: %s\n", node, phase);
        }
      }
      if (total == 0 || std::string_view(phase) != "receiving") return;
      const int percent = static_cast<int>(uint64_t{done} * 100 / total);
      if (percent / 10 != last_percent / 10) {
        last_percent = percent;
        std::fprintf(stderr, "node %d: sending %3d %% (%u of %u bytes)\n", node, percent, done,
                     total);
      }
    };
    const update::Outcome out = updater.update(static_cast<uint8_t>(node), bytes, progress);
    if (!out.ok) {
      std::fprintf(stderr, "jointctl: update node %d: %s\n", node, out.message.c_str());
      return update_exit_code(out.code);
    }
    const double s = static_cast<double>(out.elapsed_us) * 1e-6;
    std::printf(
        "node %d: updated to %s in %.2f s (%zu bytes, %llu data frames, %llu sent again, "
        "%.1f KiB/s)\n",
        node, update::version_text(out.firmware_version).c_str(), s, bytes.size(),
        static_cast<unsigned long long>(out.data_frames),
        static_cast<unsigned long long>(out.retransmitted),
        s > 0 ? static_cast<double>(bytes.size()) / 1024.0 / s : 0.0);
  }
  return tools::kOk;
}

}  // namespace tjc::jointctl
