// play_log on the virtual bus and its virtual clock: original timing, scaled speed, loops, node
// remapping, time going backwards, a full transmit queue, error frames and strict mode.
#include <gtest/gtest.h>

#include <string>
#include <thread>
#include <vector>

#include "can_replay/log_player.hpp"
#include "hal/virtual_can_bus.hpp"

namespace {

using namespace tjc::can_log;
using tjc::hal::CanFrame;
using tjc::hal::CanStatus;
using tjc::hal::VirtualCanBus;
using tjc::hal::VirtualCanBusConfig;
using tjc::hal::VirtualCanPortConfig;

struct BusClock {
  VirtualCanBus& bus;
  uint64_t now_us() const { return bus.now_us(); }
  void sleep_until_us(uint64_t t) { bus.advance_to(t); }
};
static_assert(PlayClock<BusClock>);
static_assert(FrameSource<LogReader>);

struct Rig {
  explicit Rig(uint32_t bitrate = 0, std::size_t tx_queue = 64) : bus(make_config(bitrate)) {
    VirtualCanPortConfig tx;
    tx.fd = true;
    tx.tx_queue_capacity = tx_queue;
    VirtualCanPortConfig rx;
    rx.fd = true;
    rx.rx_queue_capacity = 100000;
    sender = &bus.create_port(tx);
    receiver = &bus.create_port(rx);
    bus.advance_to(5000);  // start the clock somewhere other than 0
  }
  static VirtualCanBusConfig make_config(uint32_t bitrate) {
    VirtualCanBusConfig c;
    c.nominal_bitrate = bitrate;
    return c;
  }
  std::vector<CanFrame> drain() {
    bus.advance_by(100000);
    std::vector<CanFrame> out;
    CanFrame f;
    while (receiver->receive(f) == CanStatus::ok) out.push_back(f);
    return out;
  }
  VirtualCanBus bus;
  tjc::hal::VirtualCanPort* sender;
  tjc::hal::VirtualCanPort* receiver;
};

const char* const kLog =
    "(1700000000.000000) can0 181#01\n"
    "(1700000000.001000) can0 182#02\n"
    "(1700000000.002500) can0 12345681##1AABB\n"
    "(1700000000.010000) can0 1C1#R\n";

std::vector<uint64_t> offsets(const std::vector<CanFrame>& frames) {
  std::vector<uint64_t> out;
  for (const CanFrame& f : frames) out.push_back(f.timestamp_us - frames.front().timestamp_us);
  return out;
}

TEST(PlayLog, KeepsTheLogsTiming) {
  Rig rig;
  BusClock clock{rig.bus};
  LogReader r;
  r.open_memory(kLog);
  const PlayStats st = play_log(r, *rig.sender, clock, PlayOptions{});
  EXPECT_EQ(st.sent, 4u);
  const std::vector<CanFrame> rx = rig.drain();
  ASSERT_EQ(rx.size(), 4u);
  EXPECT_EQ(offsets(rx), (std::vector<uint64_t>{0, 1000, 2500, 10000}));
  EXPECT_GE(rx[0].timestamp_us, 5000u);
  EXPECT_LE(rx[0].timestamp_us, 5001u);
  EXPECT_EQ(rx[0].id, 0x181u);
  EXPECT_EQ(rx[0].data[0], 0x01);
  EXPECT_TRUE(rx[2].extended && rx[2].fd && rx[2].brs);
  EXPECT_EQ(rx[2].length, 2);
  EXPECT_TRUE(rx[3].remote);
}

TEST(PlayLog, ScalesSpeed) {
  for (const double speed : {2.0, 0.5}) {
    Rig rig;
    BusClock clock{rig.bus};
    LogReader r;
    r.open_memory(kLog);
    PlayOptions o;
    o.speed = speed;
    play_log(r, *rig.sender, clock, o);
    const std::vector<CanFrame> rx = rig.drain();
    ASSERT_EQ(rx.size(), 4u);
    const std::vector<uint64_t> expect = speed == 2.0 ? std::vector<uint64_t>{0, 500, 1250, 5000}
                                                      : std::vector<uint64_t>{0, 2000, 5000, 20000};
    EXPECT_EQ(offsets(rx), expect) << "speed " << speed;
  }
}

TEST(PlayLog, LoopsStartRightAfterTheLastFrame) {
  Rig rig;
  BusClock clock{rig.bus};
  LogReader r;
  r.open_memory(kLog);
  PlayOptions o;
  o.loops = 3;
  const PlayStats st = play_log(r, *rig.sender, clock, o);
  EXPECT_EQ(st.loops_done, 3u);
  EXPECT_EQ(st.sent, 12u);
  const std::vector<CanFrame> rx = rig.drain();
  ASSERT_EQ(rx.size(), 12u);
  EXPECT_EQ(offsets(rx), (std::vector<uint64_t>{0, 1000, 2500, 10000, 10000, 11000, 12500, 20000,
                                                20000, 21000, 22500, 30000}));
}

TEST(PlayLog, RemapsNodesOfStandardIdentifiersOnly) {
  Rig rig;
  BusClock clock{rig.bus};
  LogReader r;
  r.open_memory(kLog);
  PlayOptions o;
  o.remap = {{1, 5}, {2, 1}};
  const PlayStats st = play_log(r, *rig.sender, clock, o);
  EXPECT_EQ(st.remapped, 3u);  // 181, 182, 1C1; not the extended frame
  const std::vector<CanFrame> rx = rig.drain();
  ASSERT_EQ(rx.size(), 4u);
  EXPECT_EQ(rx[0].id, 0x185u);
  EXPECT_EQ(rx[1].id, 0x181u);
  EXPECT_EQ(rx[2].id, 0x12345681u);
  EXPECT_EQ(rx[3].id, 0x1C5u);
}

TEST(PlayLog, TimeGoingBackwardsStartsANewTimeBase) {
  Rig rig;
  BusClock clock{rig.bus};
  LogReader r;
  r.open_memory(
      "(10.000000) can0 181#01\n"
      "(10.001000) can0 181#02\n"
      "(5.000000) can0 181#03\n"  // back in time: goes out right after the previous one
      "(5.001500) can0 181#04\n"
      "(10.000000) can0 20000080#0000000000000000\n");  // error frame: not sent
  std::vector<ErrorKind> errors;
  const PlayStats st = play_log(r, *rig.sender, clock, PlayOptions{},
                                [&](const LogError& e) { errors.push_back(e.kind); });
  EXPECT_EQ(st.sent, 4u);
  EXPECT_EQ(st.error_frames_skipped, 1u);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], ErrorKind::non_monotonic);
  const std::vector<CanFrame> rx = rig.drain();
  ASSERT_EQ(rx.size(), 4u);
  EXPECT_EQ(offsets(rx), (std::vector<uint64_t>{0, 1000, 1000, 2500}));
}

TEST(PlayLog, FullTransmitQueueIsRetriedNotDropped) {
  Rig rig(1'000'000, 2);  // real frame times at 1 Mbit/s, a 2-frame transmit queue
  BusClock clock{rig.bus};
  std::string text;
  for (int i = 0; i < 50; ++i) text += "(1.000000) can0 181#0011223344556677\n";  // all at once
  LogReader r;
  r.open_memory(text);
  const PlayStats st = play_log(r, *rig.sender, clock, PlayOptions{});
  EXPECT_EQ(st.sent, 50u);
  EXPECT_EQ(st.dropped, 0u);
  EXPECT_EQ(rig.drain().size(), 50u);
}

TEST(PlayLog, StrictStopsAtTheFirstBadLine) {
  Rig rig;
  BusClock clock{rig.bus};
  LogReader r;
  r.open_memory("(1.0) can0 181#01\n(1.1) can0 18#01\n(1.2) can0 181#02\n");
  PlayOptions o;
  o.strict = true;
  const PlayStats st = play_log(r, *rig.sender, clock, o);
  EXPECT_TRUE(st.stopped_by_error);
  EXPECT_EQ(st.sent, 1u);
  EXPECT_EQ(st.read_errors[ErrorKind::bad_id], 1u);
  LogReader r2;
  r2.open_memory("(1.0) can0 181#01\n(1.1) can0 18#01\n(1.2) can0 181#02\n");
  const PlayStats lenient = play_log(r2, *rig.sender, clock, PlayOptions{});
  EXPECT_EQ(lenient.sent, 2u);
}

TEST(PlayLog, StopFlagEndsAnEndlessLoop) {
  Rig rig;
  BusClock clock{rig.bus};
  LogReader r;
  r.open_memory(kLog);
  PlayOptions o;
  o.loops = 0;
  std::atomic<bool> stop{false};
  // A port wrapper that raises the flag after 25 frames.
  struct StoppingPort {
    tjc::hal::VirtualCanPort& p;
    std::atomic<bool>& stop;
    int n = 0;
    CanStatus send(const CanFrame& f) {
      if (++n == 25) stop = true;
      return p.send(f);
    }
    CanStatus receive(CanFrame& f) { return p.receive(f); }
    bool set_filters(std::span<const tjc::hal::CanFilter> fl) { return p.set_filters(fl); }
    tjc::hal::CanBusState state() const { return p.state(); }
    tjc::hal::CanErrorCounters error_counters() const { return p.error_counters(); }
    bool poll_event(tjc::hal::CanEvent& e) { return p.poll_event(e); }
    tjc::hal::CanPortStats stats() const { return p.stats(); }
    bool fd_enabled() const { return p.fd_enabled(); }
  } port{*rig.sender, stop};
  const PlayStats st = play_log(r, port, clock, o, {}, &stop);
  EXPECT_TRUE(st.stopped);
  EXPECT_EQ(st.sent, 25u);
}

// Ctrl-C during the wait for a frame's time (a long gap in the log): the frame is not sent.
TEST(PlayLog, StopDuringTheWaitSendsNothingMore) {
  Rig rig;
  std::atomic<bool> stop{false};
  struct InterruptedClock {
    VirtualCanBus& bus;
    std::atomic<bool>& stop;
    uint64_t now_us() const { return bus.now_us(); }
    void sleep_until_us(uint64_t t) {
      bus.advance_to(bus.now_us() + (t - bus.now_us()) / 2);  // the signal comes mid-gap
      stop = true;
    }
  } clock{rig.bus, stop};
  LogReader r;
  r.open_memory("(1000.000000) can0 181#01\n(2000.000000) can0 182#02\n");
  const PlayStats st = play_log(r, *rig.sender, clock, PlayOptions{}, {}, &stop);
  EXPECT_TRUE(st.stopped);
  EXPECT_EQ(st.sent, 1u);
  EXPECT_EQ(rig.drain().size(), 1u);
}

// The wall clock with a stop flag: a sleep into a 1000 s gap returns once the flag is up (this
// would hang, not run slow, if the flag were not looked at).
TEST(SteadyClock, SleepReturnsWhenTheStopFlagIsRaised) {
  std::atomic<bool> stop{true};
  const SteadyClock clock(&stop);
  clock.sleep_until_us(clock.now_us() + 1'000'000'000);
  EXPECT_LT(clock.now_us(), 1'000'000'000u);
  std::atomic<bool> later{false};
  const SteadyClock clock2(&later);
  std::thread raiser([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    later = true;
  });
  clock2.sleep_until_us(clock2.now_us() + 1'000'000'000);
  raiser.join();
  EXPECT_TRUE(later.load());
}

}  // namespace
