// One SIL joint board (plant + Joint + CanEndpoint) and a host port on a virtual CAN bus, stepped
// one control period at a time, with what the host hears collected: the safety tests' rig.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "hal/virtual_can_bus.hpp"
#include "protocol/protocol.hpp"
#include "sil_board.hpp"
#include "sil_config.hpp"

namespace tjc::safety_test {

namespace p = tjc::protocol;

struct Rig {
  using Board = sil::SilBoard<hal::VirtualCanPort>;

  explicit Rig(const sil::SilConfig& c = sil::default_config(),
               std::optional<app::ResetCause> reset = std::nullopt,
               const app::CanEndpointConfig& endpoint = endpoint_config())
      : config(c),
        bus(hal::VirtualCanBusConfig{}),
        host(bus.create_port({.fd = false, .rx_queue_capacity = 4096})),
        port(bus.create_port({.fd = false, .rx_queue_capacity = 256})),
        board(config, control::Compensation::dob, port, endpoint),
        node(endpoint.node) {
    if (reset) board.joint().report_reset_cause(*reset);
  }

  static app::CanEndpointConfig endpoint_config() {
    app::CanEndpointConfig e;
    e.node = 1;
    return e;
  }

  template <class Msg>
  void send(const Msg& m) {
    p::Frame f;
    if (p::encode_frame(m, node, false, f) != p::EncodeStatus::ok) return;
    hal::CanFrame out{};
    out.id = f.id;
    out.length = f.length;
    for (uint8_t i = 0; i < f.length; ++i) out.data[i] = f.data[i];
    host.send(out);
  }

  // One control period: frames delivered, the board's tick, the plant; then what the host heard.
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
    const double tau = std::fabs(board.sim().plant().joint_torque_nm());
    max_true_torque_nm = std::max(max_true_torque_nm, tau);
  }
  void run(int ticks) {
    for (int i = 0; i < ticks; ++i) step();
  }

  void state(p::Command c, p::Mode m = p::Mode::torque) { send(p::StateCommand{c, m}); }
  void enable(p::Mode m) {
    state(p::Command::select_mode, m);
    state(p::Command::enable, m);
    step();
  }
  void torque(float nm) {
    p::TorqueSetpoint s;
    s.torque_nm = nm;
    s.sequence = ++seq;
    send(s);
  }
  void position(float angle, float velocity = 0) {
    p::PositionSetpoint s;
    s.angle_rad = angle;
    s.velocity_rad_s = velocity;
    s.sequence = ++seq;
    send(s);
  }
  void write_param(p::ParamId id, p::ParamType type, uint32_t bits) {
    p::ParamWrite w;
    w.param_id = static_cast<uint16_t>(id);
    w.type = type;
    w.value = bits;
    send(w);
    step();
  }
  void write_float(p::ParamId id, float v) {
    write_param(id, p::ParamType::float32, p::param_bits(v));
  }

  app::Joint<sim::SilJoint::Hal, float>& joint() { return board.joint(); }
  sim::SilJoint& sim() { return board.sim(); }
  uint32_t tick() { return joint().telemetry().tick; }

  // The first fault report whose new bits include `bits`.
  std::optional<p::FaultReport> report_with(uint16_t bits) const {
    for (const auto& r : reports) {
      if ((r.new_faults & bits) == bits) return r;
    }
    return std::nullopt;
  }

  struct Collector {
    Rig* rig;
    void on(const p::FaultReport& m, uint8_t) { rig->reports.push_back(m); }
    void on(const p::ParamResponse& m, uint8_t) { rig->param_responses.push_back(m); }
    template <class Other>
    void on(const Other&, uint8_t) {}
  };

  sil::SilConfig config;
  hal::VirtualCanBus bus;
  hal::VirtualCanPort& host;
  hal::VirtualCanPort& port;
  Board board;
  uint8_t node;
  std::vector<p::FaultReport> reports;
  std::vector<p::ParamResponse> param_responses;
  double max_true_torque_nm = 0;
  uint64_t t_us = 0;
  uint8_t seq = 0;
};

}  // namespace tjc::safety_test
