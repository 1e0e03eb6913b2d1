// `joint_sil --param-store FILE`: the SIL board with its parameter flash in a file (FileFlash).
// store_parameters over CAN writes the file, the next start loads it; a corrupted file leaves the
// defaults and says why; a file of the wrong size is refused with a message; storing with the
// drive on is refused as on the board.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "hal/virtual_can_bus.hpp"
#include "protocol/protocol.hpp"
#include "sil_board.hpp"
#include "sil_config.hpp"
#include "sim_hal/file_flash.hpp"

namespace {

using namespace tjc;
namespace p = tjc::protocol;
namespace fs = std::filesystem;

fs::path temp_file(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("tjc_sil_param_store_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path f = dir / name;
  fs::remove(f);
  return f;
}

// One SIL board with a parameter store on a virtual bus, and the host's side.
struct Start {
  explicit Start(sim::FileFlash& store, uint8_t node_id = 1)
      : host(bus.create_port({.fd = false, .rx_queue_capacity = 4096})),
        port(bus.create_port({.fd = false, .rx_queue_capacity = 256})),
        board(sil::default_config(), control::Compensation::dob, port, endpoint(node_id), false,
              &store),
        node(node_id) {}
  static app::CanEndpointConfig endpoint(uint8_t node) {
    app::CanEndpointConfig e;
    e.node = node;
    return e;
  }
  template <class Msg>
  void send(const Msg& m) {
    p::Frame f;
    ASSERT_EQ(p::encode_frame(m, node, false, f), p::EncodeStatus::ok);
    hal::CanFrame out{};
    out.id = f.id;
    out.length = f.length;
    for (uint8_t i = 0; i < f.length; ++i) out.data[i] = f.data[i];
    host.send(out);
  }
  void step() {
    t_us += 1000;
    bus.advance_to(t_us - 500);
    board.step(t_us - 500);
    bus.advance_to(t_us);
    hal::CanFrame f;
    while (host.receive(f) == hal::CanStatus::ok) {
      Collector c{this};
      p::decode_frame(f.id, f.payload(), c);
    }
  }
  // The answer to a write (or a read) of `id` within a few periods.
  std::optional<p::ParamResponse> write(p::ParamId id, p::ParamType type, uint32_t bits) {
    p::ParamWrite w;
    w.param_id = static_cast<uint16_t>(id);
    w.type = type;
    w.value = bits;
    responses.clear();
    send(w);
    return answer(id);
  }
  std::optional<p::ParamResponse> read(p::ParamId id) {
    p::ParamRead r;
    r.param_id = static_cast<uint16_t>(id);
    responses.clear();
    send(r);
    return answer(id);
  }
  std::optional<p::ParamResponse> answer(p::ParamId id) {
    for (int i = 0; i < 5; ++i) {
      step();
      for (const auto& r : responses) {
        if (r.param_id == static_cast<uint16_t>(id)) return r;
      }
    }
    return std::nullopt;
  }
  struct Collector {
    Start* s;
    void on(const p::ParamResponse& m, uint8_t) { s->responses.push_back(m); }
    template <class Other>
    void on(const Other&, uint8_t) {}
  };

  hal::VirtualCanBus bus{hal::VirtualCanBusConfig{}};
  hal::VirtualCanPort& host;
  hal::VirtualCanPort& port;
  sil::SilBoard<hal::VirtualCanPort> board;
  uint8_t node;
  std::vector<p::ParamResponse> responses;
  uint64_t t_us = 0;
};

TEST(SilParamStore, StoredParametersComeBackAtTheNextStart) {
  const fs::path file = temp_file("store.bin");
  const float default_kp = [&] {
    auto f = sim::FileFlash::open(file.string());
    EXPECT_TRUE(f) << f.error;
    Start s(*f.flash);
    return static_cast<float>(s.board.joint().config().control.pi.kp);
  }();
  {
    auto f = sim::FileFlash::open(file.string());  // missing file: an erased flash
    ASSERT_TRUE(f) << f.error;
    EXPECT_FALSE(f.flash->file_exists());
    Start s(*f.flash);
    EXPECT_EQ(s.board.param_load().status, app::ParamLoadStatus::no_record);
    EXPECT_EQ(sil::describe(s.board.param_load()), "params: no record (defaults)");
    const auto st = s.read(p::ParamId::param_load_status);
    ASSERT_TRUE(st);
    EXPECT_EQ(st->value, static_cast<uint32_t>(app::ParamLoadStatus::no_record));
    const float kp = default_kp * 1.5f;
    ASSERT_EQ(s.write(p::ParamId::pi_kp, p::ParamType::float32, p::param_bits(kp))->status,
              p::ParamStatus::ok);
    ASSERT_EQ(s.write(p::ParamId::telemetry_slow_divider, p::ParamType::uint16, 25)->status,
              p::ParamStatus::ok);
    EXPECT_FALSE(fs::exists(file));  // nothing written until a store
    const auto stored = s.write(p::ParamId::store_parameters, p::ParamType::boolean, 1);
    ASSERT_TRUE(stored);
    EXPECT_EQ(stored->status, p::ParamStatus::ok);
    ASSERT_NE(s.board.last_store(), nullptr);
    EXPECT_EQ(s.board.last_store()->outcome, app::StoreOutcome::stored);
    EXPECT_EQ(s.board.last_store()->store.bank, storage::Bank::a);
  }
  ASSERT_TRUE(fs::exists(file));
  EXPECT_EQ(fs::file_size(file), 2u * 16384u);
  {
    auto f = sim::FileFlash::open(file.string());
    ASSERT_TRUE(f) << f.error;
    Start s(*f.flash);
    ASSERT_EQ(s.board.param_load().status, app::ParamLoadStatus::loaded)
        << sil::describe(s.board.param_load());
    EXPECT_EQ(sil::describe(s.board.param_load()).rfind("params: loaded bank A seq 1 (", 0), 0u)
        << sil::describe(s.board.param_load());
    EXPECT_EQ(static_cast<float>(s.board.joint().config().control.pi.kp), default_kp * 1.5f);
    EXPECT_EQ(s.board.endpoint().config().telemetry_slow_divider, 25);
    const auto kp = s.read(p::ParamId::pi_kp);
    ASSERT_TRUE(kp);
    EXPECT_EQ(kp->value, p::param_bits(default_kp * 1.5f));
    // A second store goes to bank B with the next sequence; the start after finds it.
    ASSERT_EQ(s.write(p::ParamId::telemetry_slow_divider, p::ParamType::uint16, 40)->status,
              p::ParamStatus::ok);
    ASSERT_EQ(s.write(p::ParamId::store_parameters, p::ParamType::boolean, 1)->status,
              p::ParamStatus::ok);
  }
  auto f = sim::FileFlash::open(file.string());
  ASSERT_TRUE(f) << f.error;
  Start s(*f.flash);
  ASSERT_EQ(s.board.param_load().status, app::ParamLoadStatus::loaded);
  EXPECT_EQ(s.board.param_load().store.bank, storage::Bank::b);
  EXPECT_EQ(s.board.param_load().store.sequence, 2u);
  EXPECT_EQ(s.board.endpoint().config().telemetry_slow_divider, 40);
}

TEST(SilParamStore, CorruptedFileLeavesTheDefaultsAndSaysWhy) {
  const fs::path file = temp_file("corrupt.bin");
  {
    auto f = sim::FileFlash::open(file.string());
    ASSERT_TRUE(f) << f.error;
    Start s(*f.flash);
    ASSERT_EQ(s.write(p::ParamId::telemetry_slow_divider, p::ParamType::uint16, 25)->status,
              p::ParamStatus::ok);
    ASSERT_EQ(s.write(p::ParamId::store_parameters, p::ParamType::boolean, 1)->status,
              p::ParamStatus::ok);
  }
  {  // one byte of bank A's entries flipped (past the header)
    std::fstream io(file, std::ios::in | std::ios::out | std::ios::binary);
    io.seekg(100);
    char c = 0;
    io.read(&c, 1);
    c = static_cast<char>(c ^ 0x10);
    io.seekp(100);
    io.write(&c, 1);
  }
  auto f = sim::FileFlash::open(file.string());
  ASSERT_TRUE(f) << f.error;
  Start s(*f.flash);
  EXPECT_EQ(s.board.param_load().status, app::ParamLoadStatus::no_valid_record);
  EXPECT_EQ(s.board.param_load().store.bank_a, storage::RecordError::payload_crc_mismatch);
  EXPECT_EQ(sil::describe(s.board.param_load()),
            std::string("params: no valid record (defaults): bank A ") +
                storage::to_string(storage::RecordError::payload_crc_mismatch) + ", bank B " +
                storage::to_string(storage::RecordError::no_record));
  EXPECT_EQ(s.board.endpoint().config().telemetry_slow_divider,
            app::CanEndpointConfig{}.telemetry_slow_divider);
  // Storing again repairs it: the damaged bank is not the current one, so it is the target.
  ASSERT_EQ(s.write(p::ParamId::store_parameters, p::ParamType::boolean, 1)->status,
            p::ParamStatus::ok);
  auto again = sim::FileFlash::open(file.string());
  ASSERT_TRUE(again);
  Start t(*again.flash);
  EXPECT_EQ(t.board.param_load().status, app::ParamLoadStatus::loaded);
}

TEST(SilParamStore, FilesOfTheWrongSizeAreRefusedWithAMessage) {
  const fs::path file = temp_file("short.bin");
  {
    std::ofstream out(file, std::ios::binary);
    out << "not a flash image";
  }
  const auto f = sim::FileFlash::open(file.string());
  ASSERT_FALSE(f);
  EXPECT_NE(f.error.find("17 bytes, expected 32768"), std::string::npos) << f.error;
  EXPECT_NE(f.error.find(file.string()), std::string::npos) << f.error;
  {
    std::ofstream out(file, std::ios::binary);
    out << std::string(32769, '\xFF');
  }
  const auto big = sim::FileFlash::open(file.string());
  ASSERT_FALSE(big);
  EXPECT_NE(big.error.find("more than 32768 bytes"), std::string::npos) << big.error;
  const auto dir = sim::FileFlash::open(file.parent_path().string());  // a directory
  EXPECT_FALSE(dir);
  EXPECT_FALSE(dir.error.empty());
}

TEST(SilParamStore, StoringWithTheDriveOnIsRefusedAsOnTheBoard) {
  const fs::path file = temp_file("enabled.bin");
  auto f = sim::FileFlash::open(file.string());
  ASSERT_TRUE(f) << f.error;
  Start s(*f.flash);
  s.send(p::StateCommand{p::Command::select_mode, p::Mode::torque});
  s.send(p::StateCommand{p::Command::enable, p::Mode::torque});
  s.step();
  s.step();
  ASSERT_EQ(s.board.joint().state(), app::DriveState::enabled);
  const auto r = s.write(p::ParamId::store_parameters, p::ParamType::boolean, 1);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, p::ParamStatus::refused);
  EXPECT_FALSE(fs::exists(file));  // nothing erased or written
  s.send(p::StateCommand{p::Command::disable, p::Mode::torque});
  s.step();
  ASSERT_EQ(s.board.joint().state(), app::DriveState::disabled);
  EXPECT_EQ(s.write(p::ParamId::store_parameters, p::ParamType::boolean, 1)->status,
            p::ParamStatus::ok);
  EXPECT_TRUE(fs::exists(file));
}

}  // namespace
