// The virtual CAN bus: broadcast, filters, loopback, latency and jitter, per-sender order, loss,
// queues and overflow, FD vs classic ports, injected faults, arbitration, occupancy.
#include "hal/virtual_can_bus.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "hal/can_frame_time.hpp"

namespace {

using namespace tjc::hal;

// A classic frame whose first four bytes carry a sequence number.
CanFrame make_frame(uint32_t id, uint32_t seq = 0, uint8_t length = 8, bool extended = false) {
  CanFrame f;
  f.id = id;
  f.extended = extended;
  f.length = length;
  for (int i = 0; i < 4; ++i) f.data[i] = static_cast<uint8_t>(seq >> (8 * i));
  return f;
}

uint32_t seq_of(const CanFrame& f) {
  return uint32_t{f.data[0]} | uint32_t{f.data[1]} << 8 | uint32_t{f.data[2]} << 16 |
         uint32_t{f.data[3]} << 24;
}

std::vector<CanFrame> drain(VirtualCanPort& port) {
  std::vector<CanFrame> out;
  CanFrame f;
  while (port.receive(f) == CanStatus::ok) out.push_back(f);
  return out;
}

std::vector<CanEvent> drain_events(VirtualCanPort& port) {
  std::vector<CanEvent> out;
  CanEvent e;
  while (port.poll_event(e)) out.push_back(e);
  return out;
}

VirtualCanBusConfig ideal_bus() {
  VirtualCanBusConfig c;
  c.nominal_bitrate = 0;  // frames take no time: latency alone decides
  return c;
}

static_assert(CanPort<VirtualCanPort>);
static_assert(RecoverableCanPort<VirtualCanPort>);

// ---- Broadcast, filters, loopback --------------------------------------------------------------

TEST(VirtualCanBus, EveryOtherPortReceivesEachFrameOnce) {
  VirtualCanBus bus;
  std::array<VirtualCanPort*, 4> ports{&bus.create_port(), &bus.create_port(), &bus.create_port(),
                                       &bus.create_port()};
  CanFrame sent = make_frame(0x123, 0xA5A5);
  sent.data[7] = 0x77;
  ASSERT_EQ(ports[0]->send(sent), CanStatus::ok);
  bus.advance_to(1000);
  EXPECT_TRUE(drain(*ports[0]).empty()) << "no loopback by default";
  for (int i = 1; i < 4; ++i) {
    const std::vector<CanFrame> got = drain(*ports[i]);
    ASSERT_EQ(got.size(), 1u) << "port " << i;
    EXPECT_EQ(got[0].id, 0x123u);
    EXPECT_EQ(got[0].length, 8);
    EXPECT_EQ(seq_of(got[0]), 0xA5A5u);
    EXPECT_EQ(got[0].data[7], 0x77);
    EXPECT_EQ(ports[i]->stats().rx_frames, 1u);
  }
  EXPECT_EQ(ports[0]->stats().tx_frames, 1u);
  EXPECT_EQ(bus.stats().frames_transmitted, 1u);
  EXPECT_TRUE(bus.idle());
}

TEST(VirtualCanBus, FiltersExactMaskedAndExtended) {
  VirtualCanBus bus(ideal_bus());
  VirtualCanPort& tx = bus.create_port();
  VirtualCanPort& exact = bus.create_port();
  VirtualCanPort& masked = bus.create_port();
  VirtualCanPort& ext = bus.create_port();
  const std::array<CanFilter, 1> f_exact{CanFilter{0x123, kCanStdIdMax, false}};
  const std::array<CanFilter, 1> f_masked{CanFilter{0x100, 0x700, false}};
  const std::array<CanFilter, 1> f_ext{CanFilter{0x0123, kCanExtIdMax, true}};
  ASSERT_TRUE(exact.set_filters(f_exact));
  ASSERT_TRUE(masked.set_filters(f_masked));
  ASSERT_TRUE(ext.set_filters(f_ext));

  ASSERT_EQ(tx.send(make_frame(0x123)), CanStatus::ok);
  ASSERT_EQ(tx.send(make_frame(0x1FF)), CanStatus::ok);
  ASSERT_EQ(tx.send(make_frame(0x223)), CanStatus::ok);
  ASSERT_EQ(tx.send(make_frame(0x123, 0, 8, true)), CanStatus::ok);  // extended 0x123
  bus.advance_to(10);

  const auto ids = [](const std::vector<CanFrame>& v) {
    std::vector<std::pair<uint32_t, bool>> out;
    for (const CanFrame& f : v) out.emplace_back(f.id, f.extended);
    return out;
  };
  using Ids = std::vector<std::pair<uint32_t, bool>>;
  EXPECT_EQ(ids(drain(exact)), (Ids{{0x123, false}}));
  EXPECT_EQ(ids(drain(masked)), (Ids{{0x123, false}, {0x1FF, false}}));
  EXPECT_EQ(ids(drain(ext)), (Ids{{0x123, true}})) << "IDE must match";
}

TEST(VirtualCanBus, SetFiltersRefusesBadListsAndKeepsTheOldOne) {
  VirtualCanBus bus(ideal_bus());
  VirtualCanPort& tx = bus.create_port();
  VirtualCanPortConfig small;
  small.max_filters = 2;
  VirtualCanPort& rx = bus.create_port(small);
  const std::array<CanFilter, 1> one{CanFilter{0x10, kCanStdIdMax, false}};
  ASSERT_TRUE(rx.set_filters(one));
  const std::array<CanFilter, 1> invalid{CanFilter{0x800, kCanStdIdMax, false}};
  EXPECT_FALSE(rx.set_filters(invalid));
  const std::array<CanFilter, 3> too_many{};
  EXPECT_FALSE(rx.set_filters(too_many));
  tx.send(make_frame(0x10));
  tx.send(make_frame(0x11));
  bus.advance_to(1);
  std::vector<CanFrame> got = drain(rx);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, 0x10u);
  // An empty list accepts everything again.
  EXPECT_TRUE(rx.set_filters({}));
  tx.send(make_frame(0x11));
  bus.advance_to(2);
  EXPECT_EQ(drain(rx).size(), 1u);
}

TEST(VirtualCanBus, LoopbackDeliversOwnFramesAfterTheBus) {
  VirtualCanBus bus;  // 1 Mbit/s
  VirtualCanPortConfig lb;
  lb.loopback = true;
  VirtualCanPort& a = bus.create_port(lb);
  VirtualCanPort& b = bus.create_port();
  ASSERT_EQ(a.send(make_frame(0x42, 7)), CanStatus::ok);
  ASSERT_EQ(b.send(make_frame(0x43, 8)), CanStatus::ok);
  bus.advance_to(10'000);
  const std::vector<CanFrame> own = drain(a);
  ASSERT_EQ(own.size(), 2u) << "its own frame and b's";
  EXPECT_EQ(own[0].id, 0x42u);
  EXPECT_EQ(own[0].timestamp_us, 135u) << "echoed when the frame has been on the bus";
  EXPECT_EQ(own[1].id, 0x43u);
  const std::vector<CanFrame> at_b = drain(b);
  ASSERT_EQ(at_b.size(), 1u) << "b has no loopback";
  EXPECT_EQ(at_b[0].id, 0x42u);
  // Loopback can be switched off.
  a.set_loopback(false);
  a.send(make_frame(0x42));
  bus.advance_by(1000);
  EXPECT_TRUE(drain(a).empty());
}

// ---- Latency, jitter, ordering -----------------------------------------------------------------

TEST(VirtualCanBus, FrameIsReceivableExactlyAtItsDeliveryTime) {
  VirtualCanBusConfig cfg = ideal_bus();
  cfg.latency_us = 500;
  VirtualCanBus bus(cfg);
  VirtualCanPort& a = bus.create_port();
  VirtualCanPort& b = bus.create_port();
  bus.advance_to(100);
  ASSERT_EQ(a.send(make_frame(0x10)), CanStatus::ok);
  CanFrame f;
  bus.advance_to(599);
  EXPECT_EQ(b.receive(f), CanStatus::would_block) << "1 us before delivery";
  bus.advance_to(600);
  ASSERT_EQ(b.receive(f), CanStatus::ok);
  EXPECT_EQ(f.timestamp_us, 600u) << "timestamp = delivery time";
  EXPECT_EQ(bus.now_us(), 600u);
}

TEST(VirtualCanBus, LatencyAddsToTheFrameTime) {
  VirtualCanBusConfig cfg;  // 1 Mbit/s: an 8-byte standard frame is 135 us
  cfg.latency_us = 500;
  VirtualCanBus bus(cfg);
  VirtualCanPort& a = bus.create_port();
  VirtualCanPort& b = bus.create_port();
  bus.advance_to(100);
  a.send(make_frame(0x10));
  CanFrame f;
  bus.advance_to(734);
  EXPECT_EQ(b.receive(f), CanStatus::would_block);
  bus.advance_to(735);
  ASSERT_EQ(b.receive(f), CanStatus::ok);
  EXPECT_EQ(f.timestamp_us, 100u + 500u + 135u);
}

TEST(VirtualCanBus, NothingMovesUntilTheClockDoes) {
  VirtualCanBus bus(ideal_bus());
  VirtualCanPort& a = bus.create_port();
  VirtualCanPort& b = bus.create_port();
  a.send(make_frame(0x10));
  CanFrame f;
  EXPECT_EQ(b.receive(f), CanStatus::would_block);
  bus.advance_to(bus.now_us());  // settle at the same instant
  EXPECT_EQ(b.receive(f), CanStatus::ok);
  bus.advance_to(50);
  bus.advance_to(10);  // time never goes back
  EXPECT_EQ(bus.now_us(), 50u);
}

TEST(VirtualCanBus, JitterStaysWithinItsBoundsAndIsUsed) {
  VirtualCanBusConfig cfg = ideal_bus();
  cfg.latency_us = 200;
  cfg.jitter_us = 300;
  cfg.seed = 7;
  VirtualCanBus bus(cfg);
  VirtualCanPort& a = bus.create_port();
  VirtualCanPort& b = bus.create_port();
  uint64_t lo = UINT64_MAX;
  uint64_t hi = 0;
  for (int i = 0; i < 500; ++i) {
    const uint64_t sent = bus.now_us();
    ASSERT_EQ(a.send(make_frame(0x10, static_cast<uint32_t>(i))), CanStatus::ok);
    bus.advance_by(1000);  // one frame at a time: no ordering constraint between them
    CanFrame f;
    ASSERT_EQ(b.receive(f), CanStatus::ok);
    const uint64_t delay = f.timestamp_us - sent;
    EXPECT_GE(delay, 200u);
    EXPECT_LE(delay, 500u);
    lo = std::min(lo, delay);
    hi = std::max(hi, delay);
  }
  // 500 uniform draws over 301 values: the extremes are all but certain to come close.
  EXPECT_LE(lo, 220u);
  EXPECT_GE(hi, 480u);
}

TEST(VirtualCanBus, EachSendersFramesKeepTheirOrderWhateverTheJitter) {
  VirtualCanBusConfig cfg = ideal_bus();
  cfg.latency_us = 100;
  cfg.jitter_us = 900;
  VirtualCanBus bus(cfg);
  VirtualCanPortConfig deep;
  deep.tx_queue_capacity = 256;
  VirtualCanPort& a = bus.create_port(deep);
  VirtualCanPort& b = bus.create_port(deep);
  VirtualCanPortConfig big_rx;
  big_rx.rx_queue_capacity = 1024;
  VirtualCanPort& rx = bus.create_port(big_rx);
  for (uint32_t i = 0; i < 200; ++i) {
    ASSERT_EQ(a.send(make_frame(0x100, i)), CanStatus::ok);
    ASSERT_EQ(b.send(make_frame(0x080, i)), CanStatus::ok);
    if (i % 10 == 9) bus.advance_by(37);
  }
  bus.advance_by(10'000);
  const std::vector<CanFrame> got = drain(rx);
  ASSERT_EQ(got.size(), 400u);
  uint32_t next_a = 0;
  uint32_t next_b = 0;
  uint64_t last_t = 0;
  for (const CanFrame& f : got) {
    EXPECT_GE(f.timestamp_us, last_t) << "received in delivery order";
    last_t = f.timestamp_us;
    if (f.id == 0x100) {
      EXPECT_EQ(seq_of(f), next_a++);
    } else {
      EXPECT_EQ(seq_of(f), next_b++);
    }
  }
  EXPECT_EQ(next_a, 200u);
  EXPECT_EQ(next_b, 200u);
}

// ---- Loss --------------------------------------------------------------------------------------

// Sends n frames one at a time; returns which arrived.
std::vector<bool> arrivals(uint64_t seed, double p, int n) {
  VirtualCanBusConfig cfg = ideal_bus();
  cfg.loss_probability = p;
  cfg.seed = seed;
  cfg.jitter_us = 3;
  VirtualCanBus bus(cfg);
  VirtualCanPort& a = bus.create_port();
  VirtualCanPort& b = bus.create_port();
  std::vector<bool> got(static_cast<std::size_t>(n), false);
  for (int i = 0; i < n; ++i) {
    a.send(make_frame(0x10, static_cast<uint32_t>(i)));
    bus.advance_by(5);
    CanFrame f;
    while (b.receive(f) == CanStatus::ok) got[seq_of(f)] = true;
  }
  EXPECT_EQ(a.stats().tx_frames, static_cast<uint64_t>(n)) << "the sender cannot tell";
  EXPECT_EQ(bus.stats().frames_lost + b.stats().rx_frames, static_cast<uint64_t>(n));
  return got;
}

TEST(VirtualCanBus, LossRateWithinABinomialBound) {
  constexpr int kN = 20'000;
  constexpr double kP = 0.2;
  const std::vector<bool> got = arrivals(42, kP, kN);
  int lost = 0;
  for (bool g : got) lost += g ? 0 : 1;
  // Binomial(20000, 0.2): mean 4000, sigma sqrt(20000 * 0.2 * 0.8) = 56.6; allow 5 sigma.
  const double sigma = std::sqrt(kN * kP * (1.0 - kP));
  EXPECT_NEAR(lost, kN * kP, 5.0 * sigma);
}

TEST(VirtualCanBus, SameSeedSameLossesOtherSeedOthers) {
  const std::vector<bool> first = arrivals(1234, 0.3, 2000);
  EXPECT_EQ(arrivals(1234, 0.3, 2000), first);
  EXPECT_NE(arrivals(1235, 0.3, 2000), first);
}

TEST(VirtualCanBus, LossProbabilityIsClampedAndAdjustable) {
  VirtualCanBusConfig cfg = ideal_bus();
  cfg.loss_probability = 7.0;
  VirtualCanBus bus(cfg);
  EXPECT_EQ(bus.config().loss_probability, 1.0);
  VirtualCanPort& a = bus.create_port();
  VirtualCanPort& b = bus.create_port();
  a.send(make_frame(1));
  bus.advance_by(1);
  EXPECT_EQ(b.rx_pending(), 0u) << "p = 1 loses everything";
  bus.set_loss_probability(std::nan(""));
  EXPECT_EQ(bus.config().loss_probability, 0.0);
  a.send(make_frame(1));
  bus.advance_by(1);
  EXPECT_EQ(b.rx_pending(), 1u);
}

// ---- Queues ------------------------------------------------------------------------------------

TEST(VirtualCanBus, RxOverflowIsCountedAndReportedOnce) {
  VirtualCanBus bus(ideal_bus());
  VirtualCanPort& a = bus.create_port();
  VirtualCanPortConfig small;
  small.rx_queue_capacity = 4;
  VirtualCanPort& b = bus.create_port(small);
  for (uint32_t i = 0; i < 10; ++i) a.send(make_frame(0x10, i));
  bus.advance_to(1);
  const std::vector<CanFrame> got = drain(b);
  ASSERT_EQ(got.size(), 4u);
  EXPECT_EQ(seq_of(got.front()), 0u) << "the oldest frames are kept";
  EXPECT_EQ(b.stats().rx_frames, 4u);
  EXPECT_EQ(b.stats().rx_dropped, 6u);
  const std::vector<CanEvent> events = drain_events(b);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, CanEventKind::rx_overflow);
  EXPECT_EQ(events[0].count, 6u);
  EXPECT_EQ(events[0].timestamp_us, 0u);
}

TEST(VirtualCanBus, FullTxQueueWouldBlockWithoutCountingADrop) {
  VirtualCanBus bus;
  VirtualCanPortConfig small;
  small.tx_queue_capacity = 2;
  VirtualCanPort& a = bus.create_port(small);
  VirtualCanPort& b = bus.create_port();
  EXPECT_EQ(a.send(make_frame(1)), CanStatus::ok);
  EXPECT_EQ(a.send(make_frame(2)), CanStatus::ok);
  EXPECT_EQ(a.send(make_frame(3)), CanStatus::would_block);
  EXPECT_EQ(a.stats().tx_frames, 2u);
  EXPECT_EQ(a.stats().tx_dropped, 0u) << "the caller still owns the refused frame";
  bus.advance_to(1);  // the first frame is on the wire: a slot is free
  EXPECT_EQ(a.send(make_frame(3)), CanStatus::ok);
  bus.advance_to(1000);
  EXPECT_EQ(drain(b).size(), 3u);
}

TEST(VirtualCanBus, EventQueueOverflowIsCounted) {
  VirtualCanBus bus;
  VirtualCanPortConfig small;
  small.event_queue_capacity = 2;
  VirtualCanPort& a = bus.create_port(small);
  for (int i = 0; i < 5; ++i) a.inject_bus_error(CanErrorType::crc);
  EXPECT_EQ(drain_events(a).size(), 2u);
  EXPECT_EQ(a.events_dropped(), 3u);
  EXPECT_EQ(a.stats().errors, 5u);
}

// ---- FD and classic ports ----------------------------------------------------------------------

TEST(VirtualCanBus, FdFrameIsAnErrorOnAClassicPort) {
  VirtualCanBus bus;
  VirtualCanPortConfig fd;
  fd.fd = true;
  VirtualCanPort& a = bus.create_port(fd);
  VirtualCanPort& b = bus.create_port(fd);
  VirtualCanPort& classic = bus.create_port();
  CanFrame f = make_frame(0x55, 1, 12);
  f.fd = true;
  f.brs = true;
  f.data[11] = 0xEE;
  ASSERT_EQ(a.send(f), CanStatus::ok);
  bus.advance_to(1000);
  const std::vector<CanFrame> at_b = drain(b);
  ASSERT_EQ(at_b.size(), 1u);
  EXPECT_TRUE(at_b[0].fd);
  EXPECT_TRUE(at_b[0].brs);
  EXPECT_EQ(at_b[0].length, 12);
  EXPECT_EQ(at_b[0].data[11], 0xEE);

  EXPECT_TRUE(drain(classic).empty());
  EXPECT_EQ(classic.stats().errors, 1u);
  EXPECT_EQ(classic.stats().rx_frames, 0u);
  EXPECT_EQ(classic.error_counters().rx, 1u);
  const std::vector<CanEvent> events = drain_events(classic);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, CanEventKind::bus_error);
  EXPECT_EQ(events[0].error, CanErrorType::form);

  // Classic frames from the FD port reach the classic port.
  ASSERT_EQ(a.send(make_frame(0x56)), CanStatus::ok);
  bus.advance_by(1000);
  EXPECT_EQ(drain(classic).size(), 1u);
}

TEST(VirtualCanBus, DecodeErrorsEscalateTheStateAt96And128) {
  VirtualCanBus bus(ideal_bus());
  VirtualCanPortConfig fd;
  fd.fd = true;
  fd.tx_queue_capacity = 256;
  VirtualCanPort& a = bus.create_port(fd);
  VirtualCanPortConfig classic_cfg;
  classic_cfg.event_queue_capacity = 512;
  VirtualCanPort& classic = bus.create_port(classic_cfg);
  CanFrame f = make_frame(0x55);
  f.fd = true;
  for (int i = 0; i < 128; ++i) a.send(f);
  bus.advance_to(1);
  EXPECT_EQ(classic.error_counters().rx, 128u);
  EXPECT_EQ(classic.state(), CanBusState::error_passive);
  std::vector<CanBusState> changes;
  for (const CanEvent& e : drain_events(classic)) {
    if (e.kind == CanEventKind::state_changed) changes.push_back(e.state);
  }
  EXPECT_EQ(changes,
            (std::vector<CanBusState>{CanBusState::error_warning, CanBusState::error_passive}));
}

TEST(VirtualCanBus, ClassicPortRejectsLongAndFdFrames) {
  VirtualCanBus bus;
  VirtualCanPort& classic = bus.create_port();
  VirtualCanPortConfig fd;
  fd.fd = true;
  VirtualCanPort& fd_port = bus.create_port(fd);
  for (uint8_t len = 9; len <= 64; ++len) {
    EXPECT_EQ(classic.send(make_frame(0x10, 0, len)), CanStatus::invalid_frame) << int{len};
    EXPECT_EQ(fd_port.send(make_frame(0x10, 0, len)), CanStatus::invalid_frame)
        << "classic frame, 9+ bytes, on an FD port: " << int{len};
  }
  CanFrame f = make_frame(0x10, 0, 8);
  f.fd = true;
  EXPECT_EQ(classic.send(f), CanStatus::invalid_frame) << "FD frame on a classic port";
  EXPECT_EQ(fd_port.send(f), CanStatus::ok);
  f.length = 13;
  EXPECT_EQ(fd_port.send(f), CanStatus::invalid_frame) << "13 is not an FD length";
  EXPECT_EQ(classic.send(make_frame(0x800)), CanStatus::invalid_frame) << "11-bit id";
  EXPECT_EQ(classic.stats().tx_frames, 0u);
  EXPECT_EQ(classic.tx_pending(), 0u);
}

// ---- Faults ------------------------------------------------------------------------------------

TEST(VirtualCanBus, BusOffRefusesToSendUntilRecover) {
  VirtualCanBus bus;
  VirtualCanPort& a = bus.create_port();
  VirtualCanPort& b = bus.create_port();
  ASSERT_EQ(a.send(make_frame(1)), CanStatus::ok);
  ASSERT_EQ(a.send(make_frame(2)), CanStatus::ok);
  bus.advance_to(10);  // frame 1 on the wire, frame 2 queued
  a.force_state(CanBusState::bus_off, {256, 3});
  EXPECT_EQ(a.state(), CanBusState::bus_off);
  EXPECT_EQ(a.error_counters().tx, 256u);
  EXPECT_EQ(a.error_counters().rx, 3u);
  EXPECT_EQ(a.stats().tx_dropped, 1u) << "the queued frame is discarded";
  EXPECT_EQ(a.send(make_frame(3)), CanStatus::bus_off);
  EXPECT_EQ(a.stats().tx_frames, 2u);

  // A bus-off node receives nothing either.
  b.send(make_frame(9));
  bus.advance_to(2000);
  EXPECT_EQ(drain(b).size(), 1u) << "frame 1 was already on the wire";
  EXPECT_TRUE(drain(a).empty());

  std::vector<CanEvent> events = drain_events(a);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, CanEventKind::state_changed);
  EXPECT_EQ(events[0].state, CanBusState::bus_off);
  EXPECT_EQ(events[0].counters.tx, 256u);
  EXPECT_EQ(events[0].timestamp_us, 10u);

  EXPECT_TRUE(a.recover());
  EXPECT_EQ(a.state(), CanBusState::error_active);
  EXPECT_EQ(a.error_counters().tx, 0u);
  events = drain_events(a);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, CanEventKind::state_changed);
  EXPECT_EQ(events[0].state, CanBusState::error_active);
  EXPECT_EQ(a.send(make_frame(3)), CanStatus::ok);
  bus.advance_by(1000);
  EXPECT_EQ(drain(b).size(), 1u);
}

TEST(VirtualCanBus, ErrorPassiveStillSendsAndReportsItsCounters) {
  VirtualCanBus bus;
  VirtualCanPort& a = bus.create_port();
  VirtualCanPort& b = bus.create_port();
  a.force_state(CanBusState::error_passive, {130, 5});
  EXPECT_EQ(a.state(), CanBusState::error_passive);
  EXPECT_EQ(a.error_counters().tx, 130u);
  CanEvent e;
  ASSERT_TRUE(a.poll_event(e));
  EXPECT_EQ(e.kind, CanEventKind::state_changed);
  EXPECT_EQ(e.state, CanBusState::error_passive);
  EXPECT_EQ(e.counters.rx, 5u);
  EXPECT_FALSE(a.poll_event(e));
  // Same state, new counters: no event.
  a.force_state(CanBusState::error_passive, {140, 5});
  EXPECT_FALSE(a.poll_event(e));
  EXPECT_EQ(a.send(make_frame(1)), CanStatus::ok);
  bus.advance_to(1000);
  EXPECT_EQ(drain(b).size(), 1u);
  EXPECT_TRUE(a.recover()) << "not bus-off: nothing to do";
  EXPECT_EQ(a.state(), CanBusState::error_passive);
}

TEST(VirtualCanBus, InjectedBusErrorIsAnEvent) {
  VirtualCanBus bus;
  VirtualCanPort& a = bus.create_port();
  bus.advance_to(77);
  a.inject_bus_error(CanErrorType::stuff);
  CanEvent e;
  ASSERT_TRUE(a.poll_event(e));
  EXPECT_EQ(e.kind, CanEventKind::bus_error);
  EXPECT_EQ(e.error, CanErrorType::stuff);
  EXPECT_EQ(e.timestamp_us, 77u);
  EXPECT_EQ(a.stats().errors, 1u);
}

TEST(VirtualCanBus, ClosedPortIsNotOpen) {
  VirtualCanBus bus(ideal_bus());
  VirtualCanPort& a = bus.create_port();
  VirtualCanPort& b = bus.create_port();
  a.send(make_frame(1));
  b.close();
  bus.advance_to(1);
  CanFrame f;
  EXPECT_EQ(b.send(make_frame(2)), CanStatus::not_open);
  EXPECT_EQ(b.receive(f), CanStatus::not_open);
  EXPECT_FALSE(b.recover());
  b.open();
  EXPECT_EQ(b.receive(f), CanStatus::would_block) << "frames sent while closed are gone";
  a.send(make_frame(3));
  bus.advance_to(2);
  EXPECT_EQ(b.receive(f), CanStatus::ok);
}

// ---- Arbitration and occupancy -----------------------------------------------------------------

TEST(VirtualCanBus, LowestIdentifierWinsArbitration) {
  VirtualCanBus bus;  // 1 Mbit/s
  VirtualCanPortConfig report;
  report.report_arbitration_lost = true;
  VirtualCanPort& high = bus.create_port(report);
  VirtualCanPort& low = bus.create_port(report);
  VirtualCanPort& rx = bus.create_port();
  ASSERT_EQ(high.send(make_frame(0x300)), CanStatus::ok);  // created first, sent first
  ASSERT_EQ(low.send(make_frame(0x100)), CanStatus::ok);
  bus.advance_to(1000);
  const std::vector<CanFrame> got = drain(rx);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].id, 0x100u);
  EXPECT_EQ(got[0].timestamp_us, 135u);
  EXPECT_EQ(got[1].id, 0x300u);
  EXPECT_EQ(got[1].timestamp_us, 270u) << "waited for the winner to finish";
  const std::vector<CanEvent> lost = drain_events(high);
  ASSERT_EQ(lost.size(), 1u);
  EXPECT_EQ(lost[0].kind, CanEventKind::arbitration_lost);
  EXPECT_TRUE(drain_events(low).empty());
  EXPECT_EQ(bus.stats().arbitration_losses, 1u);
}

TEST(VirtualCanBus, StandardBeatsExtendedWithTheSameBaseAndDataBeatsRemote) {
  VirtualCanBus bus;
  VirtualCanPort& ext = bus.create_port();
  VirtualCanPort& remote = bus.create_port();
  VirtualCanPort& data = bus.create_port();
  VirtualCanPort& rx = bus.create_port();
  ext.send(make_frame(0x123u << 18, 0, 8, true));  // same 11-bit base as 0x123
  CanFrame r = make_frame(0x123);
  r.remote = true;
  remote.send(r);
  data.send(make_frame(0x123));
  bus.advance_to(1000);
  const std::vector<CanFrame> got = drain(rx);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_FALSE(got[0].remote);
  EXPECT_FALSE(got[0].extended);
  EXPECT_TRUE(got[1].remote);
  EXPECT_TRUE(got[2].extended);
}

TEST(VirtualCanBus, SerialisationDelaysAFrameQueuedWhileTheBusIsBusy) {
  VirtualCanBus bus;  // 1 Mbit/s: 8-byte standard frame = 135 us
  VirtualCanPort& a = bus.create_port();
  VirtualCanPort& b = bus.create_port();
  VirtualCanPort& rx = bus.create_port();
  ASSERT_EQ(a.send(make_frame(0x200)), CanStatus::ok);  // on the wire 0..135
  bus.advance_to(10);
  ASSERT_EQ(b.send(make_frame(0x100)), CanStatus::ok);  // ready at 10, bus busy until 135
  EXPECT_FALSE(bus.idle());
  bus.advance_to(269);
  std::vector<CanFrame> got = drain(rx);
  ASSERT_EQ(got.size(), 1u) << "a lower id cannot pre-empt a frame already on the wire";
  EXPECT_EQ(got[0].id, 0x200u);
  EXPECT_EQ(got[0].timestamp_us, 135u);
  bus.advance_to(270);
  got = drain(rx);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].id, 0x100u);
  EXPECT_EQ(got[0].timestamp_us, 270u) << "started when the bus became free, 135 + 135";
  EXPECT_TRUE(bus.idle());
}

TEST(VirtualCanBus, UtilisationOfAThousandFramesPerSecond) {
  // Standard 11-bit data frame, 8 bytes: 44 + 8 * 8 = 108 bits before stuffing, worst-case
  // stuffing on the 34 + 64 = 98 stuffable bits floor(97 / 4) = 24, interframe space 3:
  // 135 bits = 135 us at 1 Mbit/s. 1000 of them per second occupy 135 ms of each second: 13.5 %.
  VirtualCanBus bus;
  VirtualCanPort& a = bus.create_port();
  VirtualCanPortConfig big_rx;
  big_rx.rx_queue_capacity = 2000;
  VirtualCanPort& b = bus.create_port(big_rx);
  EXPECT_EQ(bus.utilisation(), 0.0);
  ASSERT_EQ(worst_case_frame_bits(make_frame(0x10)).total(), 135u);
  for (uint32_t i = 0; i < 1000; ++i) {
    bus.advance_to(uint64_t{i} * 1000);
    ASSERT_EQ(a.send(make_frame(0x10, i)), CanStatus::ok);
  }
  bus.advance_to(1'000'000);
  EXPECT_DOUBLE_EQ(bus.utilisation(), 0.135);
  EXPECT_EQ(bus.stats().busy_ns, 135'000'000u);
  EXPECT_EQ(b.stats().rx_frames, 1000u);
  // Half a second later the 1 s window holds the last 500 frames: 67.5 ms.
  bus.advance_to(1'500'000);
  EXPECT_DOUBLE_EQ(bus.utilisation(), 0.0675);
  bus.advance_to(3'000'000);
  EXPECT_EQ(bus.utilisation(), 0.0);
}

TEST(VirtualCanBus, UtilisationAtHalfTheBitrateAndPartWayThroughAFrame) {
  VirtualCanBusConfig cfg;
  cfg.nominal_bitrate = 500'000;  // 8-byte standard frame: 270 us
  cfg.utilisation_window_us = 1000;
  VirtualCanBus bus(cfg);
  VirtualCanPort& a = bus.create_port();
  bus.create_port();
  a.send(make_frame(0x10));
  bus.advance_to(100);
  EXPECT_DOUBLE_EQ(bus.utilisation(), 1.0) << "busy all of the first 100 us";
  bus.advance_to(1000);
  EXPECT_DOUBLE_EQ(bus.utilisation(), 0.27);
}

TEST(VirtualCanBus, FdDataPhaseRunsAtTheDataBitrate) {
  VirtualCanBusConfig cfg;
  cfg.data_bitrate = 5'000'000;
  VirtualCanBus bus(cfg);
  VirtualCanPortConfig fd;
  fd.fd = true;
  VirtualCanPort& a = bus.create_port(fd);
  VirtualCanPort& b = bus.create_port(fd);
  CanFrame f = make_frame(0x10, 0, 64);
  f.fd = true;
  f.brs = true;
  a.send(f);
  bus.advance_to(1000);
  CanFrame got;
  ASSERT_EQ(b.receive(got), CanStatus::ok);
  // 33 nominal bits at 1 Mbit/s + 679 data bits at 5 Mbit/s = 168.8 us, delivered at 169.
  EXPECT_EQ(got.timestamp_us, 169u);
  EXPECT_EQ(bus.stats().busy_ns, 168'800u);
}

}  // namespace
