// Test support for the bootloader core and the updater: images, a simulated joint with a
// bootloader (BootloaderNode over SimFlash) and a stand-in application, and a HostBus over the
// virtual bus that can duplicate and reorder what the host sends.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <random>
#include <vector>

#include "boot/bootloader.hpp"
#include "boot/bootloader_node.hpp"
#include "boot/image_header.hpp"
#include "hal/virtual_can_bus.hpp"
#include "host_bus.hpp"
#include "protocol/protocol.hpp"
#include "sim_hal/sim_flash.hpp"
#include "storage/param_store.hpp"

namespace tjc::boot::test {

inline constexpr uint32_t kVersion1 = 0x010000u;  // 1.0.0
inline constexpr uint32_t kVersion2 = 0x010203u;  // 1.2.3

// An image file: header + `image_bytes` deterministic bytes (a seed per image).
inline std::vector<uint8_t> make_image(uint32_t image_bytes, uint32_t version, uint32_t seed,
                                       uint32_t board = kBoardStm32f405Joint,
                                       uint32_t load_address = kStm32f405Slot.load_address) {
  std::vector<uint8_t> file(kHeaderBytes + image_bytes);
  std::mt19937 rng(seed);
  for (uint32_t i = kHeaderBytes; i < file.size(); ++i) file[i] = static_cast<uint8_t>(rng());
  write_header(file, std::span<const uint8_t>(file).subspan(kHeaderBytes), version,
               protocol::kSpecHash, board, load_address);
  return file;
}

// The parameter banks of the F405 (sectors 10 and 11), as the board configures its store.
inline storage::ParamStoreConfig param_config() {
  storage::ParamStoreConfig c;
  c.bank_a_sector = 10;
  c.bank_b_sector = 11;
  return c;
}

// The bootloader's side of a whole update without a bus: erase, the stream in order in classic
// frames, verify, boot. The first result that is not ok ends it (a power cut: flash_error).
template <hal::SectorFlash Flash>
protocol::UpdateResult run_update(Flash& flash, const SlotLayout& slot,
                                  std::span<const uint8_t> file) {
  using protocol::UpdateResult;
  UpdateSession<Flash> s(flash, slot, UpdateResult::no_image);
  protocol::UpdateStatus st;
  protocol::UpdateCommand c;
  c.op = protocol::UpdateOp::erase;
  c.value = static_cast<uint32_t>(file.size());
  s.on_command(c, st);
  if (st.state != protocol::BootState::erasing) return st.result;
  while (s.state() == protocol::BootState::erasing && !s.poll(st)) {
  }
  if (st.state != protocol::BootState::receiving) return st.result;
  for (uint32_t off = 0; off < file.size(); off += 5) {
    protocol::UpdateData d;
    d.offset = off;
    d.data.fill(0xFF);
    for (uint32_t i = 0; i < 5 && off + i < file.size(); ++i) d.data[i] = file[off + i];
    s.on_data(d, st);
    if (st.result != UpdateResult::ok) return st.result;
  }
  c.op = protocol::UpdateOp::verify;
  c.value = storage::crc32(file);
  s.on_command(c, st);
  if (st.state != protocol::BootState::verified) return st.result;
  c.op = protocol::UpdateOp::boot;
  c.value = 0;
  if (s.on_command(c, st) != BootAction::boot) return st.result;
  return UpdateResult::ok;
}

// DS8626 (STM32F405 datasheet, flash at x32): the longest erase of a sector of `bytes`.
constexpr uint64_t f405_erase_worst_us(uint32_t bytes) {
  return bytes <= 16384 ? 500'000 : bytes <= 65536 ? 1'100'000 : 2'000'000;
}
// And the longest word program.
inline constexpr uint64_t kF405ProgramWorstUs = 100;

// A joint: at power-on the boot decision, then the bootloader on the bus or a stand-in
// application (the endpoint's update_command answers, firmware_version, heartbeats, the confirm
// after its first heartbeat).
class SimJoint {
 public:
  SimJoint(sim::SimFlash& flash, hal::VirtualCanPort& port, uint8_t node)
      : flash_(flash), port_(port), node_(node) {}

  void power_on(uint64_t now_us) {
    port_.close();  // a reset drops what the controller held
    port_.open();
    const BootDecision d = decide_boot(flash_, kStm32f405Slot, stay_);
    stay_ = false;
    decisions.push_back(d);
    boot_.reset();
    in_app_ = d.jump;
    if (d.jump) {
      version_ = d.header.firmware_version;
      heartbeat_due_us_ = now_us;
      heartbeats_ = 0;
    } else {
      boot_.emplace(flash_, port_, kStm32f405Slot, node_, d.reason);
    }
  }

  void step(uint64_t now_us) {
    if (!powered) return;
    if (restart_) {
      if ((boot_ && !boot_->flush()) || port_.tx_pending() > 0) return;  // answers out first
      restart_ = false;
      power_on(now_us);
      return;
    }
    if (!in_app_) {
      if (now_us < stalled_until_us_) return;  // the CPU waits for the flash
      const Work before = work();
      if (boot_->service(now_us) != BootAction::none) restart_ = true;
      const Work after = work();
      const uint64_t programs =
          after.operations - before.operations - (after.erases - before.erases);
      stalled_until_us_ = now_us + (stall.erase ? after.erase_us - before.erase_us : 0) +
                          programs * stall.program_us;
      return;
    }
    app_step(now_us);
  }

  // The bootloader's CPU stalls while the flash erases or programs (its code runs from flash:
  // RM0090 3.5, a read waits for the operation to end), so nothing is taken from the port, whose
  // receive queue is then the bxCAN FIFO that fills and overruns. The stall follows the service
  // call that did the work, so the answers sent in it leave up to one stall early and the frames
  // that arrive during a call's several programs queue up at once: a pessimistic model.
  struct Stall {
    bool erase = false;       // DS8626's worst erase time per sector (f405_erase_worst_us)
    uint64_t program_us = 0;  // per word
  };
  Stall stall;

  bool in_application() const { return in_app_; }
  const BootloaderNode<sim::SimFlash, hal::VirtualCanPort>* bootloader() const {
    return boot_ ? &*boot_ : nullptr;
  }
  uint32_t version() const { return version_; }
  bool drive_enabled = false;
  bool powered = true;
  // A stand-in application that never sends its heartbeat (a broken image).
  bool app_silent = false;
  std::vector<BootDecision> decisions;

 private:
  template <class Msg>
  void send(const Msg& m) {
    protocol::Frame f;
    if (protocol::encode_frame(m, node_, false, f) != protocol::EncodeStatus::ok) return;
    hal::CanFrame out{};
    out.id = f.id;
    out.length = f.length;
    for (uint8_t i = 0; i < f.length; ++i) out.data[i] = f.data[i];
    (void)port_.send(out);
  }

  // The flash's work so far: operations, erases, and the erases' worst-case time.
  struct Work {
    uint64_t operations = 0;
    uint64_t erases = 0;
    uint64_t erase_us = 0;
  };
  Work work() const {
    Work w{flash_.operations(), 0, 0};
    for (uint32_t sec = 0; sec < flash_.sector_count(); ++sec) {
      w.erases += flash_.erase_count(sec);
      w.erase_us += flash_.erase_count(sec) * f405_erase_worst_us(flash_.sector_size(sec));
    }
    return w;
  }

  void app_step(uint64_t now_us) {
    hal::CanFrame f;
    bool restart = false;
    while (!app_silent && port_.receive(f) == hal::CanStatus::ok) {
      if (f.extended || f.remote || protocol::node_of(f.id) != node_) continue;
      const uint8_t fn = protocol::function_of(f.id);
      if (fn == protocol::UpdateCommand::kFunction) {
        protocol::UpdateCommand c;
        if (protocol::decode(f.payload(), &c) != protocol::DecodeStatus::ok) continue;
        protocol::UpdateStatus s;
        s.state = protocol::BootState::application;
        s.value = kBoardStm32f405Joint;
        if (c.op == protocol::UpdateOp::reset || c.op == protocol::UpdateOp::enter_bootloader) {
          if (drive_enabled) {
            s.result = protocol::UpdateResult::drive_enabled;
          } else {
            restart = true;
            stay_ = c.op == protocol::UpdateOp::enter_bootloader;
          }
        } else if (c.op != protocol::UpdateOp::status) {
          s.result = protocol::UpdateResult::not_bootloader;
        }
        send(s);
      } else if (fn == protocol::ParamRead::kFunction) {
        protocol::ParamRead r;
        if (protocol::decode(f.payload(), &r) != protocol::DecodeStatus::ok) continue;
        protocol::ParamResponse a;
        a.param_id = r.param_id;
        a.type = protocol::ParamType::uint32;
        a.value = version_;
        a.status = r.param_id == static_cast<uint16_t>(protocol::ParamId::firmware_version)
                       ? protocol::ParamStatus::ok
                       : protocol::ParamStatus::unknown_param;
        send(a);
      }
    }
    if (!app_silent && now_us >= heartbeat_due_us_) {
      heartbeat_due_us_ = now_us + 100'000;
      protocol::Heartbeat hb;
      hb.counter = static_cast<uint8_t>(heartbeats_);
      send(hb);
      if (heartbeats_++ == 0) (void)confirm_image(flash_, kStm32f405Slot);
    }
    if (restart) restart_ = true;
  }

  sim::SimFlash& flash_;
  hal::VirtualCanPort& port_;
  uint8_t node_;
  bool stay_ = false;
  bool restart_ = false;
  bool in_app_ = false;
  uint32_t version_ = 0;
  uint64_t heartbeat_due_us_ = 0;
  uint32_t heartbeats_ = 0;
  uint64_t stalled_until_us_ = 0;
  std::optional<BootloaderNode<sim::SimFlash, hal::VirtualCanPort>> boot_;
};

// What the host's frames suffer on their way (besides the bus's own loss).
struct Mangle {
  double duplicate = 0;  // probability a frame is sent twice
  double reorder = 0;    // probability a frame is held back and sent after the next one
  uint32_t seed = 7;
};

// The host's side: a port on the virtual bus; waiting moves the clock in 50 us steps and runs
// the joints.
class TestHostBus : public client::HostBus {
 public:
  TestHostBus(hal::VirtualCanBus& bus, hal::VirtualCanPort& port, Mangle mangle = {})
      : bus_(bus), port_(port), mangle_(mangle), rng_(mangle.seed) {}

  std::vector<std::function<void(uint64_t)>> devices;
  // Called once per step with the time: a test cuts the power from here.
  std::function<void(uint64_t)> on_step;
  uint64_t sent = 0;

  bool send(const hal::CanFrame& f) override {
    ++sent;
    std::uniform_real_distribution<double> u(0, 1);
    if (held_ && port_.send(*held_) != hal::CanStatus::ok) return false;
    const bool had = held_.has_value();
    held_.reset();
    if (!had && u(rng_) < mangle_.reorder) {
      held_ = f;  // goes out after the next frame (or at the next wait)
      return true;
    }
    if (port_.send(f) != hal::CanStatus::ok) return false;
    if (u(rng_) < mangle_.duplicate) (void)port_.send(f);
    return true;
  }
  bool receive(hal::CanFrame& f) override { return port_.receive(f) == hal::CanStatus::ok; }
  uint64_t now_us() override { return bus_.now_us(); }
  void wait_until(uint64_t deadline_us) override {
    if (held_) {
      (void)port_.send(*held_);
      held_.reset();
    }
    while (bus_.now_us() < deadline_us) {
      bus_.advance_to(std::min(deadline_us, bus_.now_us() + 50));
      for (auto& d : devices) d(bus_.now_us());
      if (on_step) on_step(bus_.now_us());
      if (port_.rx_pending() > 0) return;
    }
  }
  bool fd() const override { return port_.fd_enabled(); }

 private:
  hal::VirtualCanBus& bus_;
  hal::VirtualCanPort& port_;
  Mangle mangle_;
  std::mt19937 rng_;
  std::optional<hal::CanFrame> held_;
};

}  // namespace tjc::boot::test
