// Where a scenario runs: the in-process SIL (deterministic, can inject faults) or a joint on a
// SocketCAN interface (joint_sil --can or a real board). Both are a HostBus for the host library
// plus, for the SIL, a handle on the simulated joint.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "host_bus.hpp"
#include "scenario.hpp"
#include "sil_transport.hpp"
#ifdef TJC_HAVE_SOCKETCAN
#include "socketcan_transport.hpp"
#endif

namespace tjc::bench {

class Target {
 public:
  virtual ~Target() = default;
  virtual client::HostBus& bus() = 0;
  virtual uint8_t node() const = 0;
  virtual std::string describe() const = 0;
  // SIL faults (sensor faults, slip, overload); false if this target cannot.
  virtual bool inject(Injection injection, double value) = 0;
  virtual bool can_inject() const = 0;
};

// A fresh simulated joint (node 1) per scenario, set up as the scenario's [sil] table says.
class SilTarget : public Target {
 public:
  SilTarget(const sil::SilConfig& config, const SilSetup& setup)
      : transport_(config, std::array<uint8_t, 1>{1}, options(setup)) {}

  client::HostBus& bus() override { return transport_; }
  uint8_t node() const override { return 1; }
  std::string describe() const override { return "sil (in-process, node 1)"; }
  bool can_inject() const override { return true; }
  bool inject(Injection injection, double value) override {
    sim::SilJoint& joint = transport_.world().board(0).sim();
    sim::SilJoint::InjectedFaults& f = joint.faults();
    switch (injection) {
      case Injection::none:
        f = {};
        joint.plant().set_external_link_torque(0.0);
        return true;
      case Injection::torque_sensor_stuck:
        f.torque_sensor_stuck = true;
        return true;
      case Injection::torque_sensor_offset:
        f.torque_sensor_offset_nm = value;
        return true;
      case Injection::motor_encoder_slip:
        f.motor_encoder_slip_counts += static_cast<int32_t>(value);
        return true;
      case Injection::link_encoder_slip:
        f.link_encoder_slip_counts += static_cast<int32_t>(value);
        return true;
      case Injection::overload:
        joint.plant().set_external_link_torque(value);
        return true;
      case Injection::lost_commands:
        return false;  // the runner drops setpoints itself, on every target
    }
    return false;
  }
  sil::SilBus& world() { return transport_.world(); }

 private:
  static sil::SilBusOptions options(const SilSetup& s) {
    sil::SilBusOptions o;
    o.compensation = s.controller;
    o.link_locked = s.link_locked;
    return o;
  }
  client::SilTransport transport_;
};

#ifdef TJC_HAVE_SOCKETCAN
class CanTarget : public Target {
 public:
  CanTarget(std::unique_ptr<client::SocketCanTransport> transport, std::string iface, uint8_t node)
      : transport_(std::move(transport)), iface_(std::move(iface)), node_(node) {}
  client::HostBus& bus() override { return *transport_; }
  uint8_t node() const override { return node_; }
  std::string describe() const override {
    return "can (" + iface_ + ", node " + std::to_string(node_) + ")";
  }
  bool can_inject() const override { return false; }
  bool inject(Injection, double) override { return false; }

 private:
  std::unique_ptr<client::SocketCanTransport> transport_;
  std::string iface_;
  uint8_t node_;
};
#endif

}  // namespace tjc::bench
