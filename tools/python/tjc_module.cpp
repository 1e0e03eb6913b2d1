// tjc._core: the C++ host library (tools/joint_client) for Python. The package tjc
// (tjc/__init__.py) gives it its Python shape; this module keeps every bus wait, every frame and
// the telemetry collection in C++, with the GIL released while it waits on the bus.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "joint_client.hpp"
#include "metrics.hpp"
#include "param_toml.hpp"
#include "recording_bus.hpp"
#include "scenarios.hpp"
#include "sil_config.hpp"
#include "sil_runner.hpp"
#include "sil_transport.hpp"
#ifdef TJC_HAVE_SOCKETCAN
#include "socketcan_transport.hpp"
#endif

namespace py = pybind11;
namespace p = tjc::protocol;
namespace client = tjc::client;
namespace sil = tjc::sil;

namespace {

// The exception classes (created in PYBIND11_MODULE).
struct Errors {
  PyObject* joint = nullptr;
  PyObject* fault = nullptr;
  PyObject* timeout = nullptr;
  PyObject* refused = nullptr;
  PyObject* transport = nullptr;
  PyObject* mismatch = nullptr;
  PyObject* config = nullptr;
};
Errors errors;

std::vector<std::string> fault_list(uint16_t faults) {
  std::vector<std::string> names;
  for (const p::EnumValueInfo& v : p::kEnumValues) {
    if (v.enum_name == "fault" && v.value < 16 && (faults & (1u << v.value)) != 0) {
      names.emplace_back(v.name);
    }
  }
  return names;
}

[[noreturn]] void raise(PyObject* cls, const std::string& message,
                        std::optional<uint16_t> faults = std::nullopt) {
  py::object e = py::reinterpret_borrow<py::object>(cls)(message);
  if (faults) e.attr("faults") = fault_list(*faults);
  PyErr_SetObject(cls, e.ptr());
  throw py::error_already_set();
}

[[noreturn]] void raise(const client::ClientError& e, std::optional<uint16_t> faults) {
  switch (e.code) {
    case client::ErrorCode::timeout:
      raise(errors.timeout, e.message);
    case client::ErrorCode::refused:
      raise(errors.refused, e.message);
    case client::ErrorCode::fault:
      raise(errors.fault, e.message, faults.value_or(0));
    case client::ErrorCode::transport:
      raise(errors.transport, e.message);
    case client::ErrorCode::invalid_argument:
      throw py::value_error(e.message);
    case client::ErrorCode::mismatch:
      raise(errors.mismatch, e.message);
  }
  raise(errors.joint, e.message);
}

const p::ParamInfo& param_named(const std::string& name) {
  const p::ParamInfo* info = client::JointClient::find_param(name);
  if (info == nullptr)
    throw py::key_error("no parameter '" + name + "' (Joint.parameters lists them)");
  return *info;
}

std::string range_text(const p::ParamInfo& info) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%g..%g", info.min, info.max);
  std::string s = buf;
  if (!info.unit.empty()) s += " " + std::string(info.unit);
  return s;
}

// A Python value (label, bool, int, float) as the parameter's bits; ValueError naming the range.
uint32_t to_bits(const p::ParamInfo& info, const py::handle& value) {
  const std::string name(info.name);
  const auto labels = client::param_enum_labels(info);
  if (!labels.empty() && py::isinstance<py::str>(value)) {
    const auto label = value.cast<std::string>();
    for (size_t i = 0; i < labels.size(); ++i) {
      if (labels[i] == label && p::param_value_in_range(info, static_cast<uint32_t>(i))) {
        return static_cast<uint32_t>(i);
      }
    }
    std::string names;
    for (size_t i = 0; i < labels.size(); ++i) {
      if (!p::param_value_in_range(info, static_cast<uint32_t>(i))) continue;
      names += (names.empty() ? "'" : ", '") + std::string(labels[i]) + "'";
    }
    throw py::value_error(name + ": '" + label + "' is not one of " + names);
  }
  if (py::isinstance<py::str>(value)) {
    throw py::type_error(name + " takes a number, not a string");
  }
  uint32_t bits = 0;
  double v = 0;
  switch (info.type) {
    case p::ParamType::boolean:
      bits = PyObject_IsTrue(value.ptr()) == 1 ? 1u : 0u;
      v = bits;
      break;
    case p::ParamType::float32:
      v = value.cast<double>();
      bits = p::param_bits(static_cast<float>(v));
      break;
    default: {
      if (!py::isinstance<py::int_>(value)) {
        const double d = value.cast<double>();
        if (d != std::floor(d))
          throw py::value_error(name + " takes an integer, not " + std::to_string(d));
      }
      const double d = value.cast<double>();
      v = d;
      if (d < info.min || d > info.max || !std::isfinite(d)) break;
      bits = info.type == p::ParamType::int32 ? p::param_bits(static_cast<int32_t>(d))
                                              : static_cast<uint32_t>(d);
    }
  }
  if (!std::isfinite(v) || v < info.min || v > info.max || !p::param_value_in_range(info, bits)) {
    char got[48];
    std::snprintf(got, sizeof got, "%g", v);
    throw py::value_error(name + " = " + got + " is outside its range " + range_text(info));
  }
  return bits;
}

py::object from_bits(const p::ParamInfo& info, uint32_t bits) {
  const auto labels = client::param_enum_labels(info);
  if (!labels.empty() && bits < labels.size()) return py::str(std::string(labels[bits]));
  switch (info.type) {
    case p::ParamType::boolean:
      return py::bool_(bits != 0);
    case p::ParamType::float32: {
      // The shortest decimal of the float32, as a Python float (0.010878, not 0.010877999...).
      const std::string text = client::param_toml_value(info, bits);
      return py::float_(std::stod(text));
    }
    case p::ParamType::int32:
      return py::int_(p::param_int(bits));
    default:
      return py::int_(bits);
  }
}

// Telemetry_fast frames as columns, and the samples lost on the way (gaps in each node's seq).
struct Collector {
  std::vector<double> t_s, torque, angle, velocity, motor_torque, dob;
  std::vector<uint8_t> node, state, mode;
  std::vector<uint8_t> seq;
  std::array<int, 64> last_seq{};
  uint64_t lost = 0;

  Collector() { last_seq.fill(-1); }
  void on_frame(const tjc::hal::CanFrame& f) {
    if (f.extended || f.remote || p::function_of(f.id) != p::TelemetryFast::kFunction) return;
    p::TelemetryFast t;
    if (p::decode(f.payload(), &t) != p::DecodeStatus::ok) return;
    const uint8_t n = p::node_of(f.id);
    // seq is the spec's 4-bit counter: a gap of k frames shows as (seq - last - 1) mod 16.
    if (last_seq[n] >= 0) lost += static_cast<unsigned>(t.seq - last_seq[n] - 1) & 0x0Fu;
    last_seq[n] = t.seq;
    t_s.push_back(static_cast<double>(f.timestamp_us) * 1e-6);
    node.push_back(n);
    state.push_back(static_cast<uint8_t>(t.state));
    mode.push_back(static_cast<uint8_t>(t.mode));
    seq.push_back(t.seq);
    torque.push_back(static_cast<double>(t.joint_torque_nm));
    angle.push_back(static_cast<double>(t.link_angle_rad));
    velocity.push_back(static_cast<double>(t.link_velocity_rad_s));
    motor_torque.push_back(static_cast<double>(t.motor_torque_nm));
    dob.push_back(static_cast<double>(t.dob_estimate_nm));
  }
};

template <class T>
py::array_t<T> array(const std::vector<T>& v) {
  return py::array_t<T>(static_cast<py::ssize_t>(v.size()), v.data());
}

std::string label_of(std::string_view enum_name, uint8_t value) {
  for (const p::EnumValueInfo& e : p::kEnumValues) {
    if (e.enum_name == enum_name && e.value == value) return std::string(e.name);
  }
  return std::to_string(value);
}

py::dict telemetry_dict(const p::TelemetryFast& t, uint64_t t_us) {
  py::dict d;
  d["time_s"] = static_cast<double>(t_us) * 1e-6;
  d["state"] = std::string(p::to_string(t.state));
  d["mode"] = std::string(p::to_string(t.mode));
  d["joint_torque_nm"] = static_cast<double>(t.joint_torque_nm);
  d["link_angle_rad"] = static_cast<double>(t.link_angle_rad);
  d["link_velocity_rad_s"] = static_cast<double>(t.link_velocity_rad_s);
  d["motor_torque_nm"] = static_cast<double>(t.motor_torque_nm);
  d["dob_estimate_nm"] = static_cast<double>(t.dob_estimate_nm);
  d["output_saturated"] = t.output_saturated;
  d["torque_ref_limited"] = t.torque_ref_limited;
  d["seq"] = t.seq;
  return d;
}

std::vector<std::pair<std::string, std::string>> sources_of(const py::list& layers) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const py::handle h : layers) {
    const auto pair = h.cast<std::pair<std::string, std::string>>();
    out.push_back(pair);
  }
  return out;
}

// The default configuration with each (TOML text, name) layered over it.
sil::SilConfig sil_config_of(const std::vector<std::pair<std::string, std::string>>& layers) {
  sil::SilConfig config = sil::default_config();
  for (const auto& [text, name] : layers) {
    sil::SilConfig next;
    auto issues = sil::parse_config(text, name, config, &next);
    if (issues.empty()) issues = sil::validate(next, name);
    if (!issues.empty()) {
      std::string msg;
      for (const auto& i : issues) msg += (msg.empty() ? "" : "\n") + i.to_string();
      raise(errors.config, msg);
    }
    config = next;
  }
  return config;
}

// One bus: its transport, the recorder every frame passes, the client. Every call holds the bus's
// mutex (one request at a time, as the client requires); one that waits on a device releases the
// GIL (locked()).
class Bus {
  static uint8_t check_node(int node) {
    if (node < 1 || node > 63)
      throw py::value_error("node " + std::to_string(node) + " is outside 1..63");
    return static_cast<uint8_t>(node);
  }
  static uint16_t latched_faults(const client::JointView& v) {
    return v.fault_report ? v.fault_report->faults : (v.slow ? v.slow->faults : uint16_t{0});
  }

  // The latched faults once the joint's fault_report is in (the telemetry showing the fault
  // state can arrive first; a report is sent on every change of the bits, so the latest counts).
  uint16_t wait_faults(uint8_t n) {
    py::gil_scoped_release release;
    std::lock_guard lock(mutex_);
    const client::JointView& v = client_->view(n);
    const uint64_t deadline = client_->bus().now_us() + client_->options().timeout_us;
    while ((!v.fault_report || v.fault_report->faults == 0) && client_->bus().now_us() < deadline) {
      client_->listen(2'000);
    }
    return latched_faults(v);
  }

  // How long a call may wait on the bus, which decides whether it lets the GIL go.
  enum class Wait {
    none,      // only sends (setpoints)
    exchange,  // one request and its answer
    long_wait  // many exchanges, or a wait of the caller's length
  };

  // Runs f() holding the bus's mutex. A wait on a device (SocketCAN) runs without the GIL. The
  // SIL never blocks (the simulator runs until the answer is in), so its exchanges keep the GIL,
  // unless another thread holds the bus: letting the GIL go and taking it back was ~500 of the
  // ~15,000 instructions of an echo (callgrind). Whoever holds the mutex never waits for the GIL.
  template <class F>
  auto locked(Wait wait, F f) {
    if (wait == Wait::none || (wait == Wait::exchange && is_sil_)) {
      std::unique_lock lock(mutex_, std::try_to_lock);
      if (lock.owns_lock()) return f();
    }
    py::gil_scoped_release release;
    std::lock_guard lock(mutex_);
    return f();
  }

  // Runs f() (see locked); raises its error (a fault with the node's faults).
  template <class F>
  auto call(F f, int node = 0, Wait wait = Wait::exchange) {
    std::optional<decltype(f())> r;
    r.emplace(locked(wait, f));
    if (!*r) {
      std::optional<uint16_t> faults;
      if (r->error().code == client::ErrorCode::fault && node >= 1 && node <= 63) {
        faults = wait_faults(static_cast<uint8_t>(node));
      }
      raise(r->error(), faults);
    }
    return std::move(*r);
  }
  template <class F>
  void status(int node, F f) {
    const uint8_t n = check_node(node);
    call([&] { return f(n); }, node);
  }
  // A setpoint: refused here if the joint's last telemetry shows it in fault (it would be ignored).
  template <class F>
  void setpoint(int node, F f) {
    const uint8_t n = check_node(node);
    const client::Status s = locked(Wait::none, [&] {
      client_->poll();
      return f(n);
    });
    if (!s) raise(s.error(), std::nullopt);
    const client::JointView& v = client_->view(n);
    if (v.fast && v.fast->state == p::State::fault) {
      const uint16_t faults = wait_faults(n);
      raise(errors.fault,
            "node " + std::to_string(n) + " is in fault (" + client::fault_names(faults) + ")",
            faults);
    }
  }

 public:
  static std::unique_ptr<Bus> sil(const std::vector<int>& nodes, const py::list& layers, bool fd) {
    std::vector<uint8_t> ids;
    for (const int n : nodes) {
      if (n < 1 || n > 63) throw py::value_error("node " + std::to_string(n) + " is outside 1..63");
      for (const uint8_t seen : ids) {
        if (seen == n) throw py::value_error("node " + std::to_string(n) + " given twice");
      }
      ids.push_back(static_cast<uint8_t>(n));
    }
    if (ids.empty()) throw py::value_error("a SIL bus needs at least one node");
    const sil::SilConfig config = sil_config_of(sources_of(layers));
    sil::SilBusOptions options;
    options.fd = fd;
    if (fd) options.bus.data_bitrate = 5'000'000;
    return std::unique_ptr<Bus>(
        new Bus(std::make_unique<client::SilTransport>(config, ids, options), "sil", true));
  }

  static std::unique_ptr<Bus> socketcan(const std::string& iface, bool fd) {
#ifdef TJC_HAVE_SOCKETCAN
    auto opened = client::SocketCanTransport::open(iface, fd);
    if (!opened) raise(errors.transport, opened.error());
    return std::unique_ptr<Bus>(new Bus(std::move(*opened), iface, false));
#else
    (void)iface;
    (void)fd;
    raise(errors.transport, "tjc was built without SocketCAN support (hal/socketcan)");
#endif
  }

  static void check(int node) {
    check_node(node);
  }
  bool is_sil() const {
    return is_sil_;
  }
  const std::string& iface() const {
    return iface_;
  }
  double timeout_s() const {
    return static_cast<double>(client_->options().timeout_us) * 1e-6;
  }

  py::list discover(double window_s) {
    const auto r = call([&] { return client_->discover(static_cast<uint64_t>(window_s * 1e6)); }, 0,
                        Wait::long_wait);
    py::list out;
    for (const client::NodeInfo& n : *r) {
      py::dict d;
      d["node"] = n.node;
      d["protocol"] = std::to_string(n.protocol_major) + "." + std::to_string(n.protocol_minor);
      d["spec_hash"] = n.spec_hash;
      d["fd_capable"] = n.fd_capable;
      d["compatible"] = n.compatible();
      out.append(d);
    }
    return out;
  }

  void enable(int node) {
    status(node, [&](uint8_t n) { return client_->enable(n); });
  }
  void disable(int node) {
    status(node, [&](uint8_t n) { return client_->disable(n); });
  }
  void quick_stop(int node) {
    status(node, [&](uint8_t n) { return client_->quick_stop(n); });
  }
  void clear_faults(int node) {
    status(node, [&](uint8_t n) { return client_->clear_faults(n); });
  }
  void select_mode(int node, const std::string& mode) {
    p::Mode m = p::Mode::torque;
    if (mode == "position") {
      m = p::Mode::position;
    } else if (mode != "torque") {
      throw py::value_error("mode '" + mode + "' is not one of 'torque', 'position'");
    }
    status(node, [&](uint8_t n) { return client_->select_mode(n, m); });
  }

  void torque(int node, double nm) {
    if (!std::isfinite(nm)) throw py::value_error("torque_nm is not a finite number");
    setpoint(node, [&](uint8_t n) { return client_->torque(n, static_cast<float>(nm)); });
  }
  void position(int node, double angle, double velocity, double ff) {
    if (!std::isfinite(angle) || !std::isfinite(velocity) || !std::isfinite(ff)) {
      throw py::value_error("a position setpoint takes finite numbers");
    }
    setpoint(node, [&](uint8_t n) {
      return client_->position(n, static_cast<float>(angle), static_cast<float>(velocity),
                               static_cast<float>(ff));
    });
  }
  void heartbeat(int node) {
    setpoint(node, [&](uint8_t n) { return client_->host_heartbeat(n); });
  }

  // Waits `seconds` on the bus (the SIL runs meanwhile), keeping the views and the stream current.
  void sleep(double seconds) {
    if (!std::isfinite(seconds) || seconds < 0) throw py::value_error("sleep takes seconds >= 0");
    py::gil_scoped_release release;
    std::lock_guard lock(mutex_);
    client_->listen(static_cast<uint64_t>(seconds * 1e6));
  }
  double now() {
    std::lock_guard lock(mutex_);
    return static_cast<double>(client_->bus().now_us()) * 1e-6;
  }

  py::object get_param(int node, const std::string& name) {
    const p::ParamInfo& info = param_named(name);
    const auto r = call([&] { return client_->get_param(check_node(node), info.id); }, node);
    return from_bits(info, r->bits);
  }
  py::object set_param(int node, const std::string& name, const py::handle& value) {
    const p::ParamInfo& info = param_named(name);
    if (!info.writable) throw py::value_error(name + " is read-only");
    const uint32_t bits = to_bits(info, value);
    const auto r = call([&] { return client_->set_param(check_node(node), info.id, bits); }, node);
    return from_bits(info, r->bits);
  }

  py::dict telemetry(int node) {
    const uint8_t n = check_node(node);
    const auto r = call([&] { return client_->next_telemetry(n); }, node);
    return telemetry_dict(*r, client_->view(n).fast_time_us);
  }

  // The joint's state and latched faults (as its last telemetry and fault_report show them).
  py::tuple faults(int node) {
    const uint8_t n = check_node(node);
    call([&] { return client_->next_telemetry(n); }, node);
    {
      py::gil_scoped_release release;
      std::lock_guard lock(mutex_);
      client_->listen(20'000);  // a telemetry_slow (100 Hz) with the fault bits
    }
    const client::JointView& v = client_->view(n);
    const bool latched = v.fast && v.fast->state == p::State::fault;
    return py::make_tuple(std::string(p::to_string(v.fast->state)),
                          latched ? fault_list(wait_faults(n)) : std::vector<std::string>{});
  }

  // One echo request and its answer (a single request-answer exchange, for timing the Python call
  // itself); the round trip on the bus's clock in microseconds.
  double echo(int node) {
    const uint8_t n = check_node(node);
    return *call([&] { return client_->echo(n); }, node);
  }
  py::dict latency(int node, int count, double interval_s) {
    if (count < 1 || count > 1'000'000) throw py::value_error("count is outside 1..1000000");
    const uint8_t n = check_node(node);
    const auto r =
        call([&] { return client_->latency(n, count, static_cast<uint64_t>(interval_s * 1e6)); },
             node, Wait::long_wait);
    py::dict d;
    d["sent"] = r->sent;
    d["received"] = r->received;
    d["min_us"] = r->min_us;
    d["median_us"] = r->median_us;
    d["p99_us"] = r->p99_us;
    d["max_us"] = r->max_us;
    d["mean_us"] = r->mean_us;
    return d;
  }

  void stream_start() {
    std::lock_guard lock(mutex_);
    collector_.emplace();
  }
  py::dict stream_stop() {
    std::optional<Collector> c;
    {
      std::lock_guard lock(mutex_);
      c.swap(collector_);
    }
    if (!c) throw py::value_error("no stream is running");
    py::dict d;
    d["time_s"] = array(c->t_s);
    d["node"] = array(c->node);
    d["state"] = array(c->state);
    d["mode"] = array(c->mode);
    d["seq"] = array(c->seq);
    d["joint_torque_nm"] = array(c->torque);
    d["link_angle_rad"] = array(c->angle);
    d["link_velocity_rad_s"] = array(c->velocity);
    d["motor_torque_nm"] = array(c->motor_torque);
    d["dob_estimate_nm"] = array(c->dob);
    d["lost"] = c->lost;
    return d;
  }

  void record_start(const std::string& path) {
    std::lock_guard lock(mutex_);
    if (log_) throw py::value_error("a recording is already running");
    auto log = std::make_unique<client::FrameLog>();
    if (!log->open(path, iface_)) raise(errors.transport, "record: " + log->error());
    log_ = std::move(log);
    recorder_->attach(log_.get());
  }
  uint64_t record_stop() {
    std::unique_ptr<client::FrameLog> log;
    {
      std::lock_guard lock(mutex_);
      if (!log_) throw py::value_error("no recording is running");
      recorder_->detach(log_.get());
      log.swap(log_);
    }
    if (!log->close()) throw py::value_error("record: " + log->error());
    return log->frames();
  }

  std::string config_toml(int node) {
    const uint8_t n = check_node(node);
    const auto values =
        call([&] { return client::read_file_params(*client_, n); }, node, Wait::long_wait);
    const auto version = call(
        [&] { return client_->get_param(n, static_cast<uint16_t>(p::ParamId::firmware_version)); },
        node);
    char head[128];
    std::snprintf(head, sizeof head, "node %u, firmware_version %u, spec_hash 0x%08x", n,
                  version->bits, p::kSpecHash);
    return client::format_params_toml(*values, {"tjc joint parameters (tjc Joint.save_config)",
                                                head, "Load with: jointctl load FILE [--store]"});
  }
  size_t load_config(int node, const std::string& text, const std::string& file_name, bool store) {
    const uint8_t n = check_node(node);
    const auto compensation = call([&] { return client::read_compensation(*client_, n); }, node);
    const client::ParsedParamFile parsed =
        client::parse_params_toml(text, file_name, *compensation);
    if (!parsed.issues.empty()) {
      std::string msg;
      for (const auto& i : parsed.issues) msg += (msg.empty() ? "" : "\n") + i.to_string();
      raise(errors.config, msg + "\n" + file_name + " refused, nothing written");
    }
    call([&] { return client::write_params(*client_, n, parsed.entries, file_name, store); }, node,
         Wait::long_wait);
    return parsed.entries.size();
  }

 private:
  Bus(std::unique_ptr<client::HostBus> transport, std::string iface, bool is_sil)
      : transport_(std::move(transport)),
        recorder_(std::make_unique<client::RecordingBus>(*transport_)),
        client_(std::make_unique<client::JointClient>(*recorder_)),
        iface_(std::move(iface)),
        is_sil_(is_sil) {
    client_->on_frame = [this](const tjc::hal::CanFrame& f) {
      if (collector_) collector_->on_frame(f);
    };
  }

  std::unique_ptr<client::HostBus> transport_;
  std::unique_ptr<client::RecordingBus> recorder_;
  std::unique_ptr<client::JointClient> client_;
  std::string iface_;
  bool is_sil_;
  std::mutex mutex_;
  std::optional<Collector> collector_;
  std::unique_ptr<client::FrameLog> log_;
};

// A joint's per-call methods (echo, torque, heartbeat) as plain CPython methods of a small object
// bound to (bus, node), for loops that call them thousands of times a second. A SIL echo is
// ~14,700 instructions; through a pybind11 method a Python loop of them took ~4,000 more a call
// (a bound method and an argument tuple made, the overloads tried, the self type looked up, the
// GIL let go and taken back), through this ~1,200, most of it the loop itself (callgrind).
struct JointCalls {
  PyObject ob_base;  // PyObject_HEAD
  PyObject* owner;   // the _core.Bus, kept alive while this lives
  Bus* bus;
  int node;
};
PyObject* joint_calls_type = nullptr;

// Runs f() for CPython: a C++ exception (a py::error_already_set the raise() helpers throw, a
// py::value_error, ...) becomes the Python exception it stands for.
template <class F>
PyObject* guarded(F f) noexcept {
  try {
    return f();
  } catch (py::error_already_set& e) {
    e.restore();
  } catch (const py::builtin_exception& e) {
    e.set_error();
  } catch (const std::exception& e) {
    PyErr_SetString(PyExc_RuntimeError, e.what());
  }
  return nullptr;
}

JointCalls& joint_calls(PyObject* self) {
  return *reinterpret_cast<JointCalls*>(self);
}

PyObject* joint_calls_echo(PyObject* self, PyObject* /*unused*/) {
  return guarded([&] {
    const JointCalls& c = joint_calls(self);
    return PyFloat_FromDouble(c.bus->echo(c.node));
  });
}

PyObject* joint_calls_torque(PyObject* self, PyObject* arg) {
  const double nm = PyFloat_AsDouble(arg);
  if (nm == -1.0 && PyErr_Occurred() != nullptr) return nullptr;
  return guarded([&] {
    const JointCalls& c = joint_calls(self);
    c.bus->torque(c.node, nm);
    Py_RETURN_NONE;
  });
}

PyObject* joint_calls_heartbeat(PyObject* self, PyObject* /*unused*/) {
  return guarded([&] {
    const JointCalls& c = joint_calls(self);
    c.bus->heartbeat(c.node);
    Py_RETURN_NONE;
  });
}

void joint_calls_dealloc(PyObject* self) {
  PyTypeObject* type = Py_TYPE(self);
  Py_XDECREF(joint_calls(self).owner);
  type->tp_free(self);
  Py_DECREF(type);
}

PyMethodDef joint_calls_methods[] = {
    {"echo", joint_calls_echo, METH_NOARGS, "echo() -> round trip (us): as Bus.echo(node)"},
    {"torque", joint_calls_torque, METH_O, "torque(nm): as Bus.torque(node, nm)"},
    {"heartbeat", joint_calls_heartbeat, METH_NOARGS, "heartbeat(): as Bus.heartbeat(node)"},
    {nullptr, nullptr, 0, nullptr}};

PyType_Slot joint_calls_slots[] = {
    {Py_tp_dealloc, reinterpret_cast<void*>(joint_calls_dealloc)},
    {Py_tp_methods, joint_calls_methods},
    {Py_tp_doc, const_cast<char*>("One joint's echo, torque and heartbeat (Bus.joint_calls)")},
    {0, nullptr}};

PyType_Spec joint_calls_spec = {"tjc._core.JointCalls", sizeof(JointCalls), 0,
                                Py_TPFLAGS_DEFAULT | Py_TPFLAGS_DISALLOW_INSTANTIATION,
                                joint_calls_slots};

py::object make_joint_calls(const py::object& owner, int node) {
  Bus& bus = owner.cast<Bus&>();
  bus.check(node);
  auto* type = reinterpret_cast<PyTypeObject*>(joint_calls_type);
  PyObject* obj = type->tp_alloc(type, 0);
  if (obj == nullptr) throw py::error_already_set();
  JointCalls& c = joint_calls(obj);
  c.owner = owner.inc_ref().ptr();
  c.bus = &bus;
  c.node = node;
  return py::reinterpret_steal<py::object>(obj);
}

tjc::control::Compensation compensation_named(const std::string& name) {
  if (name == "dob") return tjc::control::Compensation::dob;
  if (name == "friction") return tjc::control::Compensation::friction;
  if (name == "none") return tjc::control::Compensation::none;
  throw py::value_error("compensation '" + name + "' is not one of 'dob', 'friction', 'none'");
}

// One joint_sil scenario run: every tick's sample as arrays, and the metrics joint_sil prints.
py::tuple run_scenario(const std::string& scenario, const std::string& compensation,
                       double duration_s, const py::list& layers) {
  const auto info = sil::find_scenario(scenario);
  if (!info) {
    std::string names;
    for (const auto& s : sil::scenarios()) names += (names.empty() ? "" : ", ") + s.name;
    throw py::value_error("no scenario '" + scenario + "' (one of " + names + ")");
  }
  if (!std::isfinite(duration_s) || duration_s < 0 || duration_s > 3600) {
    throw py::value_error("duration is outside 0..3600 s (0: the scenario's default)");
  }
  const sil::SilConfig config = sil_config_of(sources_of(layers));
  const tjc::control::Compensation comp = compensation_named(compensation);
  sil::RunOptions options;
  options.duration_s = duration_s;
  sil::RunResult run;
  sil::Metrics metrics;
  {
    py::gil_scoped_release release;
    run = sil::run_scenario(config, *info, comp, options);
    metrics = sil::compute_metrics(run, *info);
  }
  const size_t n = run.samples.size();
  const auto column = [&](auto field) {
    py::array_t<double> a(static_cast<py::ssize_t>(n));
    auto m = a.mutable_unchecked<1>();
    for (size_t i = 0; i < n; ++i) m(static_cast<py::ssize_t>(i)) = field(run.samples[i]);
    return a;
  };
  py::dict d;
  d["time_s"] = column([](const sil::Sample& s) { return s.t_s; });
  d["q_rad"] = column([](const sil::Sample& s) { return s.q_rad; });
  d["q_ref_rad"] = column([](const sil::Sample& s) { return s.q_ref_rad; });
  d["dq_rad_s"] = column([](const sil::Sample& s) { return s.dq_rad_s; });
  d["theta_m_rad"] = column([](const sil::Sample& s) { return s.theta_m_rad; });
  d["tau_nm"] = column([](const sil::Sample& s) { return s.tau_nm; });
  d["tau_true_nm"] = column([](const sil::Sample& s) { return s.tau_true_nm; });
  d["tau_ref_nm"] = column([](const sil::Sample& s) { return s.tau_ref_nm; });
  d["tau_m_nm"] = column([](const sil::Sample& s) { return s.tau_m_nm; });
  d["tau_e_nm"] = column([](const sil::Sample& s) { return s.tau_e_nm; });
  d["fault"] = column([](const sil::Sample& s) { return static_cast<double>(s.fault); });
  py::dict m;
  for (const auto& [name, value] : sil::metric_fields(metrics)) m[py::str(name)] = value;
  return py::make_tuple(d, m);
}

py::list parameter_table() {
  py::list out;
  for (const p::ParamInfo& info : p::kParameters) {
    py::dict d;
    d["name"] = std::string(info.name);
    d["id"] = info.id;
    d["type"] = label_of("param_type", static_cast<uint8_t>(info.type));
    d["writable"] = info.writable;
    d["min"] = info.min;
    d["max"] = info.max;
    d["unit"] = std::string(info.unit);
    std::vector<std::string> labels;
    for (const auto l : client::param_enum_labels(info)) labels.emplace_back(l);
    d["labels"] = labels;
    out.append(d);
  }
  return out;
}

PyObject* new_error(py::module_& m, const char* name, const char* doc, PyObject* base) {
  const std::string full = std::string("tjc.") + name;
  PyObject* cls = PyErr_NewExceptionWithDoc(full.c_str(), doc, base, nullptr);
  if (cls == nullptr) throw py::error_already_set();
  m.attr(name) = py::handle(cls);
  return cls;
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "tjc's C++ core: the host library (tools/joint_client) and the SIL. Use the tjc package.";

  errors.joint = new_error(m, "JointError", "A joint or the bus did not do what was asked.",
                           PyExc_RuntimeError);
  errors.fault = new_error(
      m, "FaultError", "The joint is in fault; .faults names the latched faults.", errors.joint);
  {
    py::tuple bases = py::make_tuple(py::handle(errors.joint), py::handle(PyExc_TimeoutError));
    PyObject* cls = PyErr_NewExceptionWithDoc(
        "tjc.JointTimeoutError", "The joint did not answer in time.", bases.ptr(), nullptr);
    if (cls == nullptr) throw py::error_already_set();
    m.attr("JointTimeoutError") = py::handle(cls);
    errors.timeout = cls;
  }
  errors.refused = new_error(m, "RefusedError",
                             "The joint answered no (state, range or consistency).", errors.joint);
  errors.transport =
      new_error(m, "TransportError", "The bus would not take or give a frame.", errors.joint);
  errors.mismatch = new_error(m, "MismatchError",
                              "The joint speaks another protocol version or spec.", errors.joint);
  errors.config =
      new_error(m, "ConfigError", "A configuration or parameter file was refused (file:line each).",
                PyExc_ValueError);

  joint_calls_type = PyType_FromSpec(&joint_calls_spec);
  if (joint_calls_type == nullptr) throw py::error_already_set();
  m.attr("JointCalls") = py::handle(joint_calls_type);

  py::class_<Bus>(m, "Bus")
      .def_static("sil", &Bus::sil, py::arg("nodes"), py::arg("layers"), py::arg("fd") = false)
      .def_static("socketcan", &Bus::socketcan, py::arg("iface"), py::arg("fd") = false)
      .def_property_readonly("is_sil", &Bus::is_sil)
      .def_property_readonly("iface", &Bus::iface)
      .def_property_readonly("timeout_s", &Bus::timeout_s)
      .def("discover", &Bus::discover, py::arg("window_s"))
      .def("enable", &Bus::enable)
      .def("disable", &Bus::disable)
      .def("quick_stop", &Bus::quick_stop)
      .def("clear_faults", &Bus::clear_faults)
      .def("select_mode", &Bus::select_mode)
      .def("torque", &Bus::torque)
      .def("position", &Bus::position)
      .def("heartbeat", &Bus::heartbeat)
      .def("sleep", &Bus::sleep)
      .def("now", &Bus::now)
      .def("get_param", &Bus::get_param)
      .def("set_param", &Bus::set_param)
      .def("telemetry", &Bus::telemetry)
      .def("faults", &Bus::faults)
      .def("echo", &Bus::echo)
      .def("joint_calls", &make_joint_calls, py::arg("node"))
      .def("latency", &Bus::latency)
      .def("stream_start", &Bus::stream_start)
      .def("stream_stop", &Bus::stream_stop)
      .def("record_start", &Bus::record_start)
      .def("record_stop", &Bus::record_stop)
      .def("config_toml", &Bus::config_toml)
      .def("load_config", &Bus::load_config);

  m.def("run_scenario", &run_scenario, py::arg("scenario"), py::arg("compensation"),
        py::arg("duration_s"), py::arg("layers"));
  m.def("scenarios", [] {
    std::vector<std::pair<std::string, std::string>> out;
    for (const auto& s : sil::scenarios()) out.emplace_back(s.name, s.description);
    return out;
  });
  m.def("parameter_table", &parameter_table);
  m.def("default_sil_config", [] { return sil::to_toml(sil::default_config()); });
  m.attr("spec_hash") = p::kSpecHash;
}
