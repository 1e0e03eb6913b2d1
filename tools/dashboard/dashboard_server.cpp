#include "dashboard_server.hpp"

#include <httplib.h>

#include <toml++/toml.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <future>
#include <limits>
#include <mutex>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

namespace tjc::dashboard {
namespace {

namespace p = tjc::protocol;
using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

// ---- JSON text (the page's only input format; nothing here parses JSON) -------------------------

void json_string(std::string& out, std::string_view s) {
  out += '"';
  for (const char ch : s) {
    switch (ch) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      default:
        if (static_cast<unsigned char>(ch) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", ch);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  out += '"';
}
std::string jstr(std::string_view s) {
  std::string out;
  json_string(out, s);
  return out;
}
void json_number(std::string& out, double v, const char* format = "%.6g") {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, format, v);
  out += buf;
}
std::string error_json(const std::string& message) {
  return "{\"ok\":false,\"error\":" + jstr(message) + "}";
}

// A column of samples for one batch: "name":[v,v,...].
struct Column {
  std::string text;
  void add(float v) { add(static_cast<double>(v)); }
  void add(double v, const char* format = "%.6g") {
    text += text.empty() ? '[' : ',';
    json_number(text, v, format);
  }
  void emit(std::string& out, const char* name) const {
    out += '"';
    out += name;
    out += "\":";
    out += text.empty() ? "[]" : text + "]";
  }
  void clear() { text.clear(); }
};

// The enum names of a parameter's values, where the spec has them (the *_reaction parameters take
// enum reaction's values; booleans are off/on).
std::vector<std::string_view> enum_names(const p::ParamInfo& info) {
  std::vector<std::string_view> names;
  const std::string_view name = info.name;
  if (name.size() > 9 && name.substr(name.size() - 9) == "_reaction") {
    for (const p::EnumValueInfo& v : p::kEnumValues) {
      if (v.enum_name == "reaction") names.push_back(v.name);
    }
  }
  return names;
}

// Parameters a backup leaves out: the node id (a restore onto another joint must not move it) and
// the store command.
bool in_backup(const p::ParamInfo& info) {
  const auto id = static_cast<p::ParamId>(info.id);
  return info.writable && id != p::ParamId::node_id && id != p::ParamId::store_parameters;
}

bool is_loopback(const std::string& host) {
  return host == "127.0.0.1" || host == "localhost" || host == "::1";
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

std::string make_token() {
  std::random_device rd;
  std::string t;
  for (int i = 0; i < 4; ++i) {
    char buf[9];
    std::snprintf(buf, sizeof buf, "%08x", static_cast<unsigned>(rd()));
    t += buf;
  }
  return t;
}

// One open page: the text waiting to be sent to it on its event stream.
struct Page {
  std::mutex m;
  std::condition_variable cv;
  std::deque<std::string> queue;
  bool closed = false;
  uint64_t dropped = 0;  // batches a page too slow to take them lost (drawing only)
};

struct Dashboard::Impl {
  // What the dashboard knows and does about one joint (owner thread only).
  struct Joint {
    uint8_t node = 0;
    bool driven = false;  // enabled by the dashboard: setpoints re-sent, disabled at the end
    p::Mode kind = p::Mode::torque;
    float torque_nm = 0, angle_rad = 0;
    double max_torque_nm = kNaN, min_angle_rad = kNaN, max_angle_rad = kNaN,
           command_timeout_s = kNaN;
    std::string message;  // the last thing that went wrong, for the page
    uint64_t samples = 0, gaps = 0;
    int last_seq = -1;
    Column t, tq, q, v, mt, dob, qr, sp, slow_t, tr;
  };

  // A torque step on one driven joint: 0.2 s at the present setpoint, `amplitude` more for
  // kStepHoldUs, then back; the measured torque is kept and its step metrics sent to the pages.
  struct StepTest {
    uint8_t node = 0;
    float base_nm = 0, amplitude_nm = 0;
    uint64_t start_us = 0, step_us = 0, back_us = 0;
    bool stepped = false;
    std::vector<std::pair<double, double>> samples;  // s after the step, measured Nm
  };
  std::optional<StepTest> step_test;

  // A sine sweep on one driven joint: the torque setpoint base + amplitude sin(2 pi f t) at each
  // frequency in turn (one cycle to settle, then whole cycles measured). The fundamental of the
  // measured torque against that of the setpoint at the same instants gives the gain and phase
  // of the closed torque loop (the Bode plot).
  struct Sweep {
    uint8_t node = 0;
    float base_nm = 0, amplitude_nm = 0;
    std::vector<double> hz;
    std::size_t index = 0;
    uint64_t start_us = 0, measure_us = 0, end_us = 0, sent_us = 0;
    double ys = 0, yc = 0, us = 0, uc = 0;  // correlations with sin and cos
    std::string gain_db, phase_deg, done_hz;
  };
  std::optional<Sweep> sweep;
  static constexpr uint64_t kStepLeadUs = 200'000, kStepHoldUs = 800'000;

  Impl(client::JointClient& c, DashboardOptions o, DashboardHooks h)
      : client(c), options(std::move(o)), hooks(std::move(h)) {
    server_id = make_token().substr(0, 12);
    for (const uint8_t n : options.nodes) {
      Joint j;
      j.node = n;
      joints.push_back(std::move(j));
    }
  }

  client::JointClient& client;
  DashboardOptions options;
  DashboardHooks hooks;
  std::string server_id;
  std::string info_json;
  httplib::Server http;
  std::thread http_thread;
  std::vector<Joint> joints;

  std::mutex queue_m;
  std::deque<std::packaged_task<std::string()>> queue;

  std::mutex pages_m;
  std::vector<std::shared_ptr<Page>> pages;
  std::atomic<int> page_count{0};
  int pages_seen = 0;  // owner: the count at the last look

  bool recording = false;
  std::string recording_path, bus_message;
  bool bus_lost_sim = false;
  uint64_t next_heartbeat_us = 0, next_setpoint_us = 0;
  static constexpr uint64_t kHeartbeatUs = 20'000;
  // Well inside the default command timeout (50 ms) and any sane one.
  static constexpr uint64_t kSetpointUs = 10'000;
  static constexpr uint64_t kOfflineUs = 300'000;

  Joint* joint(uint8_t node) {
    for (Joint& j : joints) {
      if (j.node == node) return &j;
    }
    return nullptr;
  }

  // ---- HTTP side ------------------------------------------------------------------------------

  // Runs `fn` on the owner thread; its JSON answer, or an error if the owner does not get to it.
  std::string on_owner(std::function<std::string()> fn) {
    std::packaged_task<std::string()> task(std::move(fn));
    std::future<std::string> answer = task.get_future();
    {
      std::lock_guard l(queue_m);
      queue.push_back(std::move(task));
    }
    if (answer.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
      return error_json("the dashboard's bus thread did not answer in 10 s");
    }
    return answer.get();
  }

  void broadcast(const std::string& event) {
    std::lock_guard l(pages_m);
    for (const auto& page : pages) {
      std::lock_guard pl(page->m);
      // About 10 s of batches: a page that takes none for that long loses the oldest (drawing
      // only; the recording has every frame).
      if (page->queue.size() > 300) {
        page->queue.pop_front();
        ++page->dropped;
      }
      page->queue.push_back(event);
      page->cv.notify_one();
    }
  }

  void open_events(const httplib::Request&, httplib::Response& res) {
    auto page = std::make_shared<Page>();
    // retry: a page whose stream broke (the server restarted) reconnects after 1 s, not 3.
    page->queue.push_back("retry: 1000\nevent: hello\ndata: " + info_json + "\n\n");
    {
      std::lock_guard l(pages_m);
      pages.push_back(page);
      page_count.store(static_cast<int>(pages.size()));
    }
    res.set_header("Cache-Control", "no-store");
    res.set_chunked_content_provider(
        "text/event-stream",
        [page](size_t, httplib::DataSink& sink) {
          std::deque<std::string> out;
          {
            std::unique_lock l(page->m);
            page->cv.wait_for(l, std::chrono::milliseconds(250),
                              [&] { return !page->queue.empty() || page->closed; });
            if (page->closed) return false;
            out.swap(page->queue);
          }
          // A comment line keeps the connection (and the page's liveness check) busy when idle;
          // a failed write is how a closed page is noticed.
          if (out.empty()) out.emplace_back(": idle\n\n");
          for (const std::string& s : out) {
            if (!sink.write(s.data(), s.size())) return false;
          }
          return true;
        },
        [this, page](bool) {
          std::lock_guard l(pages_m);
          std::erase(pages, page);
          page_count.store(static_cast<int>(pages.size()));
        });
  }

  bool authorised(const httplib::Request& req) const {
    if (options.token.empty()) {
      // Loopback only: refuse pages of other sites reaching it through a renamed host (DNS
      // rebinding) by the Host header.
      const std::string host = req.get_header_value("Host");
      const std::string port = ":" + std::to_string(bound_port);
      return host == "127.0.0.1" + port || host == "localhost" + port || host == "[::1]" + port;
    }
    return req.get_param_value("token") == options.token ||
           req.get_header_value("X-Tjc-Token") == options.token;
  }

  int bound_port = 0;

  static int node_param(const httplib::Request& req) {
    const std::string s = req.get_param_value("node");
    int n = 0;
    for (const char ch : s) {
      if (ch < '0' || ch > '9' || n > 63) return -1;
      n = n * 10 + (ch - '0');
    }
    return s.empty() ? -1 : n;
  }

  void route() {
    http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
      if (authorised(req)) return httplib::Server::HandlerResponse::Unhandled;
      res.status = 403;
      res.set_content("access token missing or wrong (see the URL jointctl printed)\n",
                      "text/plain");
      return httplib::Server::HandlerResponse::Handled;
    });
    const auto asset = [](const std::string& path, const char* type) {
      return [path, type](const httplib::Request&, httplib::Response& res) {
        const std::string body = read_file(path);
        if (body.empty()) {
          res.status = 404;
          res.set_content("missing " + path + "\n", "text/plain");
          return;
        }
        res.set_header("Cache-Control", "no-store");
        res.set_content(body, type);
      };
    };
    const std::string& a = options.assets_dir;
    http.Get("/", asset(a + "/index.html", "text/html; charset=utf-8"));
    http.Get("/dashboard.js", asset(a + "/dashboard.js", "text/javascript"));
    http.Get("/dashboard.css", asset(a + "/dashboard.css", "text/css"));
    http.Get("/uPlot.iife.min.js", asset(a + "/uPlot.iife.min.js", "text/javascript"));
    http.Get("/uPlot.min.css", asset(a + "/uPlot.min.css", "text/css"));
    http.Get("/events",
             [this](const httplib::Request& q, httplib::Response& r) { open_events(q, r); });

    // Commands: POST, answered with {"ok":true,...} or {"ok":false,"error":"..."}.
    const auto json = [](httplib::Response& res, const std::string& body) {
      res.set_header("Cache-Control", "no-store");
      res.set_content(body, "application/json");
    };
    const auto per_node = [this, json](auto fn) {
      return [this, json, fn](const httplib::Request& req, httplib::Response& res) {
        const int n = node_param(req);
        if (n < 0 || joint(static_cast<uint8_t>(n)) == nullptr) {
          res.status = 400;
          json(res, error_json("no joint '" + req.get_param_value("node") + "' on this dashboard"));
          return;
        }
        json(res, fn(static_cast<uint8_t>(n), req));
      };
    };
    http.Post("/api/state", per_node([this](uint8_t n, const httplib::Request& req) {
                const std::string op = req.get_param_value("op");
                return on_owner([this, n, op] { return state_command(n, op); });
              }));
    http.Post("/api/mode", per_node([this](uint8_t n, const httplib::Request& req) {
                const std::string m = req.get_param_value("mode");
                return on_owner([this, n, m] { return select_mode(n, m); });
              }));
    http.Post("/api/setpoint", per_node([this](uint8_t n, const httplib::Request& req) {
                const std::string v = req.get_param_value("value");
                return on_owner([this, n, v] { return setpoint(n, v); });
              }));
    http.Get("/api/params", per_node([this](uint8_t n, const httplib::Request&) {
               // One parameter per turn of the owner, so setpoints and heartbeats go on between.
               std::string out = "{\"ok\":true,\"params\":[";
               bool first = true;
               for (const p::ParamInfo& info : p::kParameters) {
                 if (!first) out += ',';
                 first = false;
                 out += on_owner([this, n, &info] { return read_param(n, info); });
               }
               return out + "]}";
             }));
    http.Post("/api/param", per_node([this](uint8_t n, const httplib::Request& req) {
                const std::string name = req.get_param_value("name");
                const std::string value = req.get_param_value("value");
                return on_owner([this, n, name, value] { return write_param(n, name, value); });
              }));
    http.Post("/api/store", per_node([this](uint8_t n, const httplib::Request&) {
                return on_owner([this, n] {
                  const auto v =
                      client.set_param(n, static_cast<uint16_t>(p::ParamId::store_parameters), 1);
                  return v ? std::string("{\"ok\":true}") : error_json(v.error().message);
                });
              }));
    http.Get("/api/backup", [this](const httplib::Request& req, httplib::Response& res) {
      const int n = node_param(req);
      if (n < 0 || joint(static_cast<uint8_t>(n)) == nullptr) {
        res.status = 400;
        res.set_content("no such joint\n", "text/plain");
        return;
      }
      std::string toml = "# Parameters of joint " + std::to_string(n) +
                         ", saved by jointctl dashboard. Restore with the dashboard's Restore.\n"
                         "[parameters]\n";
      for (const p::ParamInfo& info : p::kParameters) {
        if (!in_backup(info)) continue;
        const std::string line = on_owner([this, n, &info]() -> std::string {
          const auto v = client.get_param(static_cast<uint8_t>(n), info.id);
          if (!v) return "";
          char buf[64];
          if (info.type == p::ParamType::float32) {
            std::snprintf(buf, sizeof buf, "%.9g", v->as_double());
            // TOML floats need a point or exponent.
            if (std::string_view(buf).find_first_of(".e") == std::string_view::npos) {
              std::strncat(buf, ".0", sizeof buf - std::strlen(buf) - 1);
            }
          } else if (info.type == p::ParamType::boolean) {
            std::snprintf(buf, sizeof buf, "%s", v->bits != 0 ? "true" : "false");
          } else {
            std::snprintf(buf, sizeof buf, "%.0f", v->as_double());
          }
          std::string l = std::string(info.name) + " = " + buf;
          if (!info.unit.empty()) l += "  # " + std::string(info.unit);
          return l + "\n";
        });
        if (line.empty() || line.front() == '{') {
          res.status = 502;
          res.set_content(
              "joint " + std::to_string(n) + " did not answer for " + std::string(info.name) + "\n",
              "text/plain");
          return;
        }
        toml += line;
      }
      res.set_header("Content-Disposition",
                     "attachment; filename=\"joint" + std::to_string(n) + ".toml\"");
      res.set_content(toml, "application/toml");
    });
    http.Post("/api/restore", per_node([this](uint8_t n, const httplib::Request& req) {
                return restore(n, req.body);
              }));
    http.Post("/api/record", [this, json](const httplib::Request& req, httplib::Response& res) {
      const std::string op = req.get_param_value("op");
      const std::string path = req.get_param_value("path");
      json(res, on_owner([this, op, path] { return record(op, path); }));
    });
    http.Post("/api/step", per_node([this](uint8_t n, const httplib::Request& req) {
                const std::string amp = req.get_param_value("amplitude");
                return on_owner([this, n, amp] { return start_step(n, amp); });
              }));
    http.Post("/api/sweep", per_node([this](uint8_t n, const httplib::Request& req) {
                return on_owner([this, n, q = req.params] { return start_sweep(n, q); });
              }));
    http.Post("/api/sil/bus", [this, json](const httplib::Request& req, httplib::Response& res) {
      const bool lost = req.get_param_value("lost") == "1";
      json(res, on_owner([this, lost] {
             if (!hooks.set_bus_lost) return error_json("only the simulated bus can be cut");
             hooks.set_bus_lost(lost);
             bus_lost_sim = lost;
             return std::string("{\"ok\":true}");
           }));
    });
  }

  // ---- Owner side: everything that touches the JointClient ------------------------------------

  std::string status_of(const client::Status& s) {
    return s ? std::string("{\"ok\":true}") : error_json(s.error().message);
  }

  std::string state_command(uint8_t n, const std::string& op) {
    Joint& j = *joint(n);
    client::Status s = client::Done{};
    if (op == "enable") {
      if (page_count.load() == 0) return error_json("no page is open to keep the joint covered");
      const client::JointView& v = client.view(n);
      if (!v.fast) return error_json("node " + std::to_string(n) + " sends no telemetry");
      // Start from where the joint is: zero torque, or hold the present angle.
      j.kind = v.fast->mode;
      j.torque_nm = 0;
      j.angle_rad = v.fast->link_angle_rad;
      s = client.enable(n);
      if (s) {
        j.driven = true;
        send_setpoint(j);
      }
    } else if (op == "disable") {
      j.driven = false;
      s = client.disable(n);
    } else if (op == "quick_stop") {
      j.driven = false;
      s = client.quick_stop(n);
    } else if (op == "clear_faults") {
      s = client.clear_faults(n);
    } else {
      return error_json("no state command '" + op + "'");
    }
    if (!s) j.message = s.error().message;
    return status_of(s);
  }

  std::string select_mode(uint8_t n, const std::string& m) {
    if (m != "torque" && m != "position") return error_json("no mode '" + m + "'");
    Joint& j = *joint(n);
    const p::Mode mode = m == "torque" ? p::Mode::torque : p::Mode::position;
    const client::JointView& v = client.view(n);
    j.torque_nm = 0;
    if (v.fast) j.angle_rad = v.fast->link_angle_rad;
    j.kind = mode;
    const client::Status s = client.select_mode(n, mode);
    if (!s) j.message = s.error().message;
    return status_of(s);
  }

  std::string setpoint(uint8_t n, const std::string& text) {
    Joint& j = *joint(n);
    char* end = nullptr;
    const double value = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(value)) {
      return error_json("setpoint '" + text + "' is not a number");
    }
    char buf[160];
    if (j.kind == p::Mode::torque) {
      if (!(std::fabs(value) <= j.max_torque_nm)) {
        std::snprintf(buf, sizeof buf, "%g Nm is beyond the joint's max_joint_torque_nm (%g Nm)",
                      value, j.max_torque_nm);
        return error_json(buf);
      }
      j.torque_nm = static_cast<float>(value);
    } else {
      if (!(value >= j.min_angle_rad && value <= j.max_angle_rad)) {
        std::snprintf(buf, sizeof buf, "%g rad is outside the joint's angle limits [%g, %g] rad",
                      value, j.min_angle_rad, j.max_angle_rad);
        return error_json(buf);
      }
      j.angle_rad = static_cast<float>(value);
    }
    if (!j.driven) return error_json("the dashboard has not enabled this joint");
    send_setpoint(j);
    return "{\"ok\":true}";
  }

  void send_setpoint(Joint& j) {
    const client::Status s = j.kind == p::Mode::torque ? client.torque(j.node, j.torque_nm)
                                                       : client.position(j.node, j.angle_rad);
    if (!s) {
      bus_message = s.error().message;
      j.message = s.error().message;
    }
  }

  std::string param_json(const client::ParamValue& v) {
    std::string out = "{\"ok\":true,\"name\":" + jstr(v.info->name) + ",\"value\":";
    json_number(out, v.as_double(), "%.9g");
    out += ",\"text\":" + jstr(v.to_string()) + "}";
    return out;
  }

  std::string read_param(uint8_t n, const p::ParamInfo& info) {
    const auto v = client.get_param(n, info.id);
    if (!v) {
      return "{\"ok\":false,\"name\":" + jstr(info.name) + ",\"error\":" + jstr(v.error().message) +
             "}";
    }
    note_limit(*joint(n), info, v->as_double());
    return param_json(*v);
  }

  void note_limit(Joint& j, const p::ParamInfo& info, double value) {
    switch (static_cast<p::ParamId>(info.id)) {
      case p::ParamId::max_joint_torque_nm:
        j.max_torque_nm = value;
        break;
      case p::ParamId::min_angle_rad:
        j.min_angle_rad = value;
        break;
      case p::ParamId::max_angle_rad:
        j.max_angle_rad = value;
        break;
      case p::ParamId::command_timeout_s:
        j.command_timeout_s = value;
        break;
      default:
        break;
    }
  }

  void read_limits(Joint& j) {
    for (const p::ParamId id : {p::ParamId::max_joint_torque_nm, p::ParamId::min_angle_rad,
                                p::ParamId::max_angle_rad, p::ParamId::command_timeout_s}) {
      const auto v = client.get_param(j.node, static_cast<uint16_t>(id));
      if (v) {
        note_limit(j, *v->info, v->as_double());
      } else {
        j.message = v.error().message;
      }
    }
  }

  std::string write_param(uint8_t n, const std::string& name, const std::string& text) {
    const p::ParamInfo* info = client::JointClient::find_param(name);
    if (info == nullptr) return error_json("no parameter '" + name + "'");
    // Enum values by name as well as by number.
    std::string value = text;
    const auto names = enum_names(*info);
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == text) value = std::to_string(i);
    }
    const auto bits = client::JointClient::parse_param_value(*info, value);
    if (!bits) return error_json(bits.error().message);
    const auto v = client.set_param(n, info->id, *bits);
    if (!v) return error_json(v.error().message);
    note_limit(*joint(n), *info, v->as_double());
    return param_json(*v);
  }

  std::string restore(uint8_t n, const std::string& body) {
    toml::table table;
    try {
      table = toml::parse(std::string_view(body), std::string_view("restore"));
    } catch (const toml::parse_error& e) {
      std::ostringstream s;
      s << "not a TOML file: " << e.description() << " (line " << e.source().begin.line << ")";
      return error_json(s.str());
    }
    const toml::table* params = table["parameters"].as_table();
    if (params == nullptr) return error_json("the file has no [parameters] table");
    std::string errors;
    int applied = 0;
    const auto add_error = [&](const std::string& e) {
      errors += errors.empty() ? "" : ",";
      json_string(errors, e);
    };
    for (const auto& [key, node] : *params) {
      const std::string name(key.str());
      const p::ParamInfo* info = client::JointClient::find_param(name);
      if (info == nullptr || !in_backup(*info)) {
        add_error(name + ": not a parameter a backup restores");
        continue;
      }
      std::string text;
      if (const auto* b = node.as_boolean()) {
        text = b->get() ? "1" : "0";
      } else if (const auto* i = node.as_integer()) {
        text = std::to_string(i->get());
      } else if (const auto* f = node.as_floating_point()) {
        char buf[40];
        std::snprintf(buf, sizeof buf, "%.9g", f->get());
        text = buf;
      } else {
        add_error(name + ": not a number");
        continue;
      }
      const std::string answer = on_owner_inline(n, name, text);
      if (answer.empty()) {
        ++applied;
      } else {
        add_error(answer);
      }
    }
    return "{\"ok\":" + std::string(errors.empty() ? "true" : "false") +
           ",\"applied\":" + std::to_string(applied) + ",\"errors\":[" + errors + "]" +
           (errors.empty() ? "" : ",\"error\":\"some parameters were not restored\"") + "}";
  }
  // One write of a restore, on the owner thread; "" when it was taken.
  std::string on_owner_inline(uint8_t n, const std::string& name, const std::string& text) {
    // By value: a write the owner reaches after on_owner gave up must not see dead locals.
    const std::string r = on_owner([this, n, name, text] { return write_param(n, name, text); });
    if (r.rfind("{\"ok\":true", 0) == 0) return "";
    const auto at = r.find("\"error\":");
    return at == std::string::npos ? r : r.substr(at + 9, r.size() - at - 11);
  }

  std::string record(const std::string& op, const std::string& path) {
    if (!hooks.start_recording) return error_json("recording is not available here");
    if (op == "start") {
      if (recording) return error_json("already recording to " + recording_path);
      // A file name in the working directory: a page must not pick paths elsewhere.
      if (path.empty() || path.find('/') != std::string::npos || path.front() == '.' ||
          path.size() < 5 || path.substr(path.size() - 4) != ".log") {
        return error_json("record to a file name ending in .log (no directories)");
      }
      const std::string e = hooks.start_recording(path);
      if (!e.empty()) return error_json(e);
      recording = true;
      recording_path = path;
      return "{\"ok\":true}";
    }
    if (op == "stop") {
      if (!recording) return error_json("not recording");
      const uint64_t frames = hooks.recorded_frames ? hooks.recorded_frames() : 0;
      recording = false;
      const std::string e = hooks.stop_recording();
      if (!e.empty()) return error_json(recording_path + ": " + e);
      return "{\"ok\":true,\"path\":" + jstr(recording_path) +
             ",\"frames\":" + std::to_string(frames) + "}";
    }
    return error_json("no recording operation '" + op + "'");
  }

  // Telemetry into the joints' batch columns (the JointClient's on_frame).
  void on_frame(const hal::CanFrame& f) {
    if (f.extended || f.remote) return;
    Joint* jp = joint(p::node_of(f.id));
    if (jp == nullptr) return;
    Joint& j = *jp;
    const double t = static_cast<double>(f.timestamp_us) * 1e-6;
    if (p::function_of(f.id) == p::TelemetryFast::kFunction) {
      p::TelemetryFast m;
      if (p::decode(f.payload(), &m) != p::DecodeStatus::ok) return;
      if (j.last_seq >= 0 && m.seq != ((j.last_seq + 1) & 15)) ++j.gaps;
      j.last_seq = m.seq;
      ++j.samples;
      j.t.add(t, "%.6f");
      j.tq.add(m.joint_torque_nm);
      if (sweep && sweep->node == j.node && f.timestamp_us >= sweep->measure_us &&
          f.timestamp_us < sweep->end_us) {
        Sweep& w = *sweep;
        const double ph =
            2 * kPi * w.hz[w.index] * (static_cast<double>(f.timestamp_us - w.start_us) * 1e-6);
        const auto y = static_cast<double>(m.joint_torque_nm);
        const auto u = static_cast<double>(j.torque_nm);
        w.ys += y * std::sin(ph);
        w.yc += y * std::cos(ph);
        w.us += u * std::sin(ph);
        w.uc += u * std::cos(ph);
      }
      if (step_test && step_test->node == j.node && f.timestamp_us >= step_test->start_us) {
        step_test->samples.emplace_back(
            (static_cast<double>(f.timestamp_us) - static_cast<double>(step_test->step_us)) * 1e-6,
            static_cast<double>(m.joint_torque_nm));
      }
      j.q.add(m.link_angle_rad);
      j.v.add(m.link_velocity_rad_s);
      if (f.fd) {
        j.mt.add(m.motor_torque_nm);
        j.dob.add(m.dob_estimate_nm);
      } else {
        j.mt.add(kNaN);  // the classic layout does not carry them
        j.dob.add(kNaN);
      }
      const bool driving = j.driven && m.state == p::State::enabled;
      j.qr.add(driving && j.kind == p::Mode::position ? static_cast<double>(j.angle_rad) : kNaN);
      j.sp.add(driving && j.kind == p::Mode::torque ? static_cast<double>(j.torque_nm) : kNaN);
    } else if (p::function_of(f.id) == p::TelemetrySlow::kFunction) {
      p::TelemetrySlow m;
      if (p::decode(f.payload(), &m) != p::DecodeStatus::ok) return;
      j.slow_t.add(t, "%.6f");
      j.tr.add(m.torque_ref_nm);
    }
  }

  void flush_batch() {
    std::string out = "event: t\ndata: {\"j\":{";
    bool first = true;
    for (Joint& j : joints) {
      if (!first) out += ',';
      first = false;
      out += '"' + std::to_string(j.node) + "\":{";
      j.t.emit(out, "t");
      const std::pair<Column*, const char*> cols[] = {
          {&j.tq, "tq"}, {&j.q, "q"},   {&j.v, "v"},       {&j.mt, "mt"}, {&j.dob, "dob"},
          {&j.qr, "qr"}, {&j.sp, "sp"}, {&j.slow_t, "st"}, {&j.tr, "tr"}};
      for (const auto& [col, name] : cols) {
        out += ',';
        col->emit(out, name);
        col->clear();
      }
      j.t.clear();
      out += '}';
    }
    out += "}}\n\n";
    broadcast(out);
  }

  void flush_status() {
    const uint64_t now = client.bus().now_us();
    std::string out =
        "event: s\ndata: {\"pages\":" + std::to_string(page_count.load()) +
        ",\"bus\":" + jstr(bus_message) + ",\"bus_cut\":" + (bus_lost_sim ? "true" : "false") +
        ",\"recording\":" + (recording ? jstr(recording_path) : "null") + ",\"recorded\":" +
        std::to_string(recording && hooks.recorded_frames ? hooks.recorded_frames() : 0) +
        ",\"joints\":[";
    bool first = true;
    for (const Joint& j : joints) {
      const client::JointView& v = client.view(j.node);
      if (!first) out += ',';
      first = false;
      const bool online = v.fast && now - v.fast_time_us < kOfflineUs;
      out += "{\"node\":" + std::to_string(j.node) + ",\"online\":" + (online ? "true" : "false");
      out += ",\"age_ms\":";
      json_number(out, v.fast ? static_cast<double>(now - v.fast_time_us) * 1e-3 : kNaN, "%.0f");
      if (v.fast) {
        out += ",\"state\":" + jstr(p::to_string(v.fast->state)) +
               ",\"mode\":" + jstr(p::to_string(v.fast->mode));
      }
      const uint16_t faults =
          v.fault_report ? v.fault_report->faults : (v.slow ? v.slow->faults : uint16_t{0});
      const bool latched = v.fast && v.fast->state == p::State::fault;
      out += ",\"faults\":" + jstr(latched ? client::fault_names(faults) : "none");
      out += ",\"driven\":" + std::string(j.driven ? "true" : "false");
      out += ",\"kind\":" + jstr(p::to_string(j.kind)) + ",\"setpoint\":";
      json_number(out, static_cast<double>(j.kind == p::Mode::torque ? j.torque_nm : j.angle_rad));
      out += ",\"max_torque\":";
      json_number(out, j.max_torque_nm);
      out += ",\"min_angle\":";
      json_number(out, j.min_angle_rad);
      out += ",\"max_angle\":";
      json_number(out, j.max_angle_rad);
      out += ",\"command_timeout\":";
      json_number(out, j.command_timeout_s);
      out += ",\"samples\":" + std::to_string(j.samples) + ",\"gaps\":" + std::to_string(j.gaps);
      out += ",\"message\":" + jstr(j.message);
      if (v.error_report) {
        out += ",\"joint_error\":" + jstr(client::describe(*v.error_report)) + ",\"error_age_ms\":";
        json_number(out, static_cast<double>(now - v.error_time_us) * 1e-3, "%.0f");
      }
      out += '}';
    }
    out += "]}\n\n";
    broadcast(out);
  }

  // Heartbeats and setpoints while a page is open; the joints the dashboard drove disabled when
  // the last one closes.
  std::string start_step(uint8_t n, const std::string& text) {
    Joint& j = *joint(n);
    char* end = nullptr;
    const double amplitude = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(amplitude) ||
        amplitude == 0) {
      return error_json("step amplitude '" + text + "' is not a non-zero number");
    }
    if (step_test || sweep) return error_json("a step test or sweep is running");
    if (!j.driven || j.kind != p::Mode::torque) {
      return error_json("enable the joint in torque mode from the dashboard first");
    }
    if (!(std::fabs(static_cast<double>(j.torque_nm) + amplitude) <= j.max_torque_nm)) {
      return error_json("the step would go beyond max_joint_torque_nm");
    }
    StepTest t;
    t.node = n;
    t.base_nm = j.torque_nm;
    t.amplitude_nm = static_cast<float>(amplitude);
    t.start_us = client.bus().now_us();
    t.step_us = t.start_us + kStepLeadUs;
    t.back_us = t.step_us + kStepHoldUs;
    step_test = std::move(t);
    return "{\"ok\":true}";
  }

  // Step metrics of the measured torque, smoothed over 10 samples (10 ms at 1 kHz) against the
  // sensor's noise: rise 10 -> 90 %, overshoot, settling into a 5 % band, final error.
  void run_step() {
    if (!step_test) return;
    StepTest& t = *step_test;
    Joint& j = *joint(t.node);
    const uint64_t now = client.bus().now_us();
    if (!j.driven) {
      step_test.reset();
      broadcast("event: step\ndata: " + error_json("the joint stopped being driven") + "\n\n");
      return;
    }
    if (!t.stepped && now >= t.step_us) {
      t.stepped = true;
      t.step_us = now;
      j.torque_nm = t.base_nm + t.amplitude_nm;
      send_setpoint(j);
    }
    if (now < t.back_us) return;
    j.torque_nm = t.base_nm;
    send_setpoint(j);
    std::vector<std::pair<double, double>> y;
    double sum = 0;
    for (std::size_t i = 0; i < t.samples.size(); ++i) {
      sum += t.samples[i].second;
      if (i >= 10) sum -= t.samples[i - 10].second;
      if (i >= 9) y.emplace_back(t.samples[i].first, sum / 10);
    }
    const auto a = static_cast<double>(t.amplitude_nm);
    double y0 = 0, yend = 0;
    int n0 = 0, nend = 0;
    for (const auto& [ts, v] : y) {
      if (ts < 0) {
        y0 += v;
        ++n0;
      }
      if (ts > static_cast<double>(kStepHoldUs) * 1e-6 - 0.2) {
        yend += v;
        ++nend;
      }
    }
    y0 = n0 ? y0 / n0 : static_cast<double>(t.base_nm);
    yend = nend ? yend / nend : kNaN;
    const double target = static_cast<double>(t.base_nm) + a;
    double t10 = kNaN, t90 = kNaN, peak = 0, settle = 0;
    for (const auto& [ts, v] : y) {
      if (ts < 0) continue;
      const double frac = (v - y0) / a;
      if (std::isnan(t10) && frac >= 0.1) t10 = ts;
      if (std::isnan(t90) && frac >= 0.9) t90 = ts;
      peak = std::max(peak, frac);
      if (std::fabs(v - target) > 0.05 * std::fabs(a)) settle = ts;
    }
    std::string out =
        "event: step\ndata: {\"ok\":true,\"node\":" + std::to_string(t.node) + ",\"amplitude\":";
    json_number(out, a);
    out += ",\"rise_s\":";
    json_number(out, t90 - t10);
    out += ",\"overshoot_pct\":";
    json_number(out, 100 * std::max(0.0, peak - 1));
    out += ",\"settling_s\":";
    json_number(out, settle);
    out += ",\"final_error_nm\":";
    json_number(out, target - yend);
    Column ct, cy;
    const std::size_t stride = std::max<std::size_t>(1, y.size() / 500);
    for (std::size_t i = 0; i < y.size(); i += stride) {
      ct.add(y[i].first, "%.4f");
      cy.add(y[i].second);
    }
    out += ',';
    ct.emit(out, "t");
    out += ',';
    cy.emit(out, "y");
    out += "}\n\n";
    broadcast(out);
    step_test.reset();
  }

  std::string start_sweep(uint8_t n, const httplib::Params& params) {
    Joint& j = *joint(n);
    const auto number = [&](const char* key, double fallback) {
      const auto it = params.find(key);
      if (it == params.end() || it->second.empty()) return fallback;
      const std::string& text = it->second;
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      return end == text.c_str() + text.size() && std::isfinite(v) ? v : kNaN;
    };
    const double amplitude = number("amplitude", 0.5), lo = number("fmin", 1),
                 hi = number("fmax", 50), points = number("points", 10);
    if (!(amplitude != 0 && lo >= 0.1 && hi <= 200 && lo < hi && points >= 2 && points <= 40)) {
      return error_json("sweep: amplitude non-zero Nm, 0.1 <= fmin < fmax <= 200 Hz, 2..40 points");
    }
    if (step_test || sweep) return error_json("a step test or sweep is running");
    if (!j.driven || j.kind != p::Mode::torque) {
      return error_json("enable the joint in torque mode from the dashboard first");
    }
    if (!(std::fabs(static_cast<double>(j.torque_nm)) + std::fabs(amplitude) <= j.max_torque_nm)) {
      return error_json("the sweep would go beyond max_joint_torque_nm");
    }
    Sweep w;
    w.node = n;
    w.base_nm = j.torque_nm;
    w.amplitude_nm = static_cast<float>(amplitude);
    const auto count = static_cast<int>(points);
    for (int i = 0; i < count; ++i) w.hz.push_back(lo * std::pow(hi / lo, i / (count - 1.0)));
    sweep = std::move(w);
    begin_segment(client.bus().now_us());
    return "{\"ok\":true}";
  }

  // The next frequency: one cycle (at least 0.1 s) to settle, then whole cycles for 0.5 s or two.
  void begin_segment(uint64_t now) {
    Sweep& w = *sweep;
    const double f = w.hz[w.index];
    const double cycles = std::max(2.0, std::ceil(0.5 * f));
    w.start_us = now;
    w.measure_us = now + static_cast<uint64_t>(std::max(1 / f, 0.1) * 1e6);
    w.end_us = w.measure_us + static_cast<uint64_t>(cycles / f * 1e6);
    w.ys = w.yc = w.us = w.uc = 0;
  }

  void run_sweep() {
    if (!sweep) return;
    Sweep& w = *sweep;
    Joint& j = *joint(w.node);
    if (!j.driven) {
      sweep.reset();
      broadcast("event: sweep\ndata: " + error_json("the joint stopped being driven") + "\n\n");
      return;
    }
    const uint64_t now = client.bus().now_us();
    if (now >= w.end_us) {
      const double f = w.hz[w.index];
      const double gain = std::hypot(w.ys, w.yc) / std::hypot(w.us, w.uc);
      double phase = (std::atan2(w.yc, w.ys) - std::atan2(w.uc, w.us)) * 180 / kPi;
      while (phase > 180) phase -= 360;
      while (phase <= -180) phase += 360;
      const auto add = [](std::string& list, double v) {
        list += list.empty() ? "" : ",";
        json_number(list, v, "%.5g");
      };
      add(w.done_hz, f);
      add(w.gain_db, 20 * std::log10(gain));
      add(w.phase_deg, phase);
      if (++w.index == w.hz.size()) {
        j.torque_nm = w.base_nm;
        send_setpoint(j);
        broadcast("event: sweep\ndata: {\"ok\":true,\"node\":" + std::to_string(w.node) +
                  ",\"hz\":[" + w.done_hz + "],\"gain_db\":[" + w.gain_db + "],\"phase_deg\":[" +
                  w.phase_deg + "]}\n\n");
        sweep.reset();
        return;
      }
      begin_segment(now);
    }
    // Setpoints at up to 1 kHz while sweeping (the owner turns at least every millisecond).
    if (now - w.sent_us >= 1000) {
      w.sent_us = now;
      const double ph = 2 * kPi * w.hz[w.index] * (static_cast<double>(now - w.start_us) * 1e-6);
      j.torque_nm = w.base_nm + w.amplitude_nm * static_cast<float>(std::sin(ph));
      send_setpoint(j);
    }
  }

  void keep_covered() {
    run_step();
    run_sweep();
    const int pages_now = page_count.load();
    if (pages_now == 0 && pages_seen > 0) {
      for (Joint& j : joints) {
        if (!j.driven) continue;
        j.driven = false;
        const client::Status s = client.disable(j.node);
        j.message = s ? "disabled: the last dashboard page closed" : s.error().message;
        std::fprintf(stderr, "jointctl dashboard: node %u %s\n", j.node, j.message.c_str());
      }
    }
    pages_seen = pages_now;
    if (pages_now == 0) return;
    const uint64_t now = client.bus().now_us();
    if (now >= next_heartbeat_us) {
      next_heartbeat_us = now + kHeartbeatUs;
      for (const Joint& j : joints) {
        if (const client::Status s = client.host_heartbeat(j.node); !s) {
          bus_message = s.error().message;
        }
      }
    }
    if (now >= next_setpoint_us) {
      next_setpoint_us = now + kSetpointUs;
      for (Joint& j : joints) {
        if (!j.driven) continue;
        const client::JointView& v = client.view(j.node);
        if (!v.fast || now - v.fast_time_us > kOfflineUs) {
          // No telemetry: the joint's own timeouts stop it; do not take it up again silently.
          j.driven = false;
          j.message = "no telemetry for 0.3 s: the dashboard stopped driving this joint";
          continue;
        }
        if (v.fast->state != p::State::enabled) {
          j.driven = false;
          j.message = "left the enabled state (" + std::string(p::to_string(v.fast->state)) +
                      "): the dashboard stopped driving it";
          continue;
        }
        send_setpoint(j);
      }
    }
  }

  void make_info() {
    std::string out = "{\"server\":" + jstr(server_id) + ",\"label\":" + jstr(options.label) +
                      ",\"fd\":" + (client.bus().fd() ? "true" : "false") +
                      ",\"sil\":" + (hooks.set_bus_lost ? "true" : "false") +
                      ",\"recording\":" + (hooks.start_recording ? "true" : "false") +
                      ",\"nodes\":[";
    for (std::size_t i = 0; i < joints.size(); ++i) {
      out += (i ? "," : "") + std::to_string(joints[i].node);
    }
    out += "],\"params\":[";
    bool first = true;
    for (const p::ParamInfo& info : p::kParameters) {
      if (!first) out += ',';
      first = false;
      out += "{\"id\":" + std::to_string(info.id) + ",\"name\":" + jstr(info.name) +
             ",\"type\":" + jstr(p::to_string(info.type)) +
             ",\"writable\":" + (info.writable ? "true" : "false") + ",\"min\":";
      json_number(out, info.min, "%.10g");
      out += ",\"max\":";
      json_number(out, info.max, "%.10g");
      out += ",\"unit\":" + jstr(info.unit) + ",\"enum\":[";
      const auto names = enum_names(info);
      for (std::size_t i = 0; i < names.size(); ++i) out += (i ? "," : "") + jstr(names[i]);
      out += "]}";
    }
    out += "]}";
    info_json = out;
  }

  void run(const std::atomic<bool>& stop) {
    client.on_frame = [this](const hal::CanFrame& f) { on_frame(f); };
    for (Joint& j : joints) read_limits(j);
    const auto wall0 = Clock::now();
    const uint64_t bus0 = client.bus().now_us();
    auto next_batch = wall0, next_status = wall0;
    const auto batch_period = std::chrono::duration<double>(options.batch_period_s);
    const auto status_period = std::chrono::duration<double>(options.status_period_s);
    while (!stop.load()) {
      keep_covered();
      // The HTTP threads' commands, one per turn so the bus keeps being served between them.
      std::optional<std::packaged_task<std::string()>> task;
      {
        std::lock_guard l(queue_m);
        if (!queue.empty()) {
          task.emplace(std::move(queue.front()));
          queue.pop_front();
        }
      }
      if (task) (*task)();
      // Keep the bus's clock with the wall clock: on SocketCAN they are the same and listen()
      // waits for frames; the simulated joints run as far as the wall clock has come.
      const auto wall = Clock::now();
      const auto elapsed =
          std::chrono::duration_cast<std::chrono::microseconds>(wall - wall0).count();
      const uint64_t target = bus0 + static_cast<uint64_t>(elapsed);
      const uint64_t now = client.bus().now_us();
      if (now < target + 2000) {
        // Shorter turns while a sweep sends setpoints at 1 kHz.
        const uint64_t turn = sweep ? 1000 : 2000;
        client.listen(std::clamp<uint64_t>(target > now ? target - now : 0, 500, turn));
      } else {
        std::this_thread::sleep_for(std::chrono::microseconds(500));
      }
      if (wall >= next_batch) {
        flush_batch();
        next_batch += std::chrono::duration_cast<Clock::duration>(batch_period);
        if (next_batch < wall) next_batch = wall;
      }
      if (wall >= next_status) {
        flush_status();
        next_status = wall + std::chrono::duration_cast<Clock::duration>(status_period);
      }
    }
    // Leave nothing driven behind.
    for (Joint& j : joints) {
      if (j.driven) client.disable(j.node);
      j.driven = false;
    }
    client.on_frame = nullptr;
  }
};

Dashboard::Dashboard(client::JointClient& client, DashboardOptions options, DashboardHooks hooks)
    : impl_(std::make_unique<Impl>(client, std::move(options), std::move(hooks))) {}

Dashboard::~Dashboard() {
  if (impl_->http_thread.joinable()) {
    impl_->http.stop();
    {
      std::lock_guard l(impl_->pages_m);
      for (const auto& page : impl_->pages) {
        std::lock_guard pl(page->m);
        page->closed = true;
        page->cv.notify_one();
      }
    }
    impl_->http_thread.join();
  }
}

bool Dashboard::start() {
  Impl& d = *impl_;
  if (!is_loopback(d.options.host) && !d.options.allow_remote) {
    error_ = d.options.host + " is not a loopback address: pass --remote to serve other hosts";
    return false;
  }
  if (d.options.allow_remote && d.options.token.empty()) d.options.token = make_token();
  d.make_info();
  d.route();
  // One thread per open page's event stream plus the requests: more than the default 8.
  d.http.new_task_queue = [] { return new httplib::ThreadPool(24); };
  if (d.options.port == 0) {
    bound_port_ = d.http.bind_to_any_port(d.options.host);
  } else {
    bound_port_ = d.http.bind_to_port(d.options.host, d.options.port) ? d.options.port : -1;
  }
  if (bound_port_ <= 0) {
    error_ = "cannot listen on " + d.options.host + ":" + std::to_string(d.options.port) +
             " (in use, or not an address of this host)";
    return false;
  }
  d.bound_port = bound_port_;
  d.http_thread = std::thread([&d] { d.http.listen_after_bind(); });
  return true;
}

void Dashboard::run(const std::atomic<bool>& stop) {
  impl_->run(stop);
}

const std::string& Dashboard::token() const {
  return impl_->options.token;
}

}  // namespace tjc::dashboard
