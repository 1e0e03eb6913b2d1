#include "scenario.hpp"

#include "tool_common/files.hpp"

#include <toml++/toml.h>

#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "toml_section.hpp"

namespace tjc::bench {

namespace {

constexpr const char* kActions[] = {
    "enable",        "disable",     "quick_stop",  "clear_faults", "mode",
    "set_param",     "torque_step", "torque_sine", "torque_chirp", "position_step",
    "position_sine", "hold",        "wait",        "inject"};
constexpr const char* kInjections[] = {"none",
                                       "torque_sensor_stuck",
                                       "torque_sensor_offset",
                                       "motor_encoder_slip",
                                       "link_encoder_slip",
                                       "overload",
                                       "lost_commands"};
constexpr const char* kChecks[] = {
    "rms_torque_error", "max_torque_error", "rms_position_error", "max_position_error", "overshoot",
    "rise_time",        "settling_time",    "bandwidth",          "reaction_time",      "fault",
    "no_fault",         "final_state",      "max_joint_torque",   "resonance_peak"};
constexpr const char* kStates[] = {"disabled", "ready", "enabled", "quick_stop", "fault"};

template <size_t N>
std::string joined(const char* const (&names)[N]) {
  std::string s;
  for (size_t i = 0; i < N; ++i) s += (i ? ", " : "") + std::string(names[i]);
  return s;
}

template <size_t N>
int index_of(const char* const (&names)[N], const std::string& v) {
  for (size_t i = 0; i < N; ++i) {
    if (v == names[i]) return static_cast<int>(i);
  }
  return -1;
}

bool is_setpoint(Action a) {
  switch (a) {
    case Action::torque_step:
    case Action::torque_sine:
    case Action::torque_chirp:
    case Action::position_step:
    case Action::position_sine:
    case Action::hold:
    case Action::wait:
      return true;
    default:
      return false;
  }
}

void parse_step(sil::Section& t, int index, Step& s, std::vector<sil::ConfigIssue>& issues,
                const std::string& file) {
  s.line = t.line();
  std::string action;
  if (!t.text("action", action)) {
    issues.push_back({file, s.line,
                      "step " + std::to_string(index + 1) + ": 'action' is required (one of " +
                          joined(kActions) + ")"});
    return;
  }
  const int a = index_of(kActions, action);
  if (a < 0) {
    issues.push_back({file, s.line,
                      "step " + std::to_string(index + 1) + ": action '" + action +
                          "' is not one of " + joined(kActions)});
    return;
  }
  s.action = static_cast<Action>(a);
  s.label = "step " + std::to_string(index + 1);
  t.text("label", s.label);
  const auto need = [&](const char* key) {
    if (!t.has(key)) {
      issues.push_back(
          {file, s.line, "step '" + s.label + "' (" + action + "): '" + key + "' is required"});
    }
  };
  if (is_setpoint(s.action)) {
    need("duration_s");
    t.number("duration_s", s.duration_s, 1e-3, 3600.0);
  }
  switch (s.action) {
    case Action::mode: {
      need("mode");
      t.text("mode", s.mode);
      if (t.has("mode") && s.mode != "torque" && s.mode != "position") {
        issues.push_back({file, s.line, "step '" + s.label + "': mode must be torque or position"});
      }
      break;
    }
    case Action::set_param:
      need("name");
      need("value");
      t.text("name", s.param);
      t.number("value", s.value, -1e12, 1e12);
      break;
    case Action::torque_step:
      need("torque_nm");
      t.number("torque_nm", s.torque_nm, -1000.0, 1000.0);
      break;
    case Action::torque_sine:
      need("amplitude_nm");
      need("frequency_hz");
      t.number("amplitude_nm", s.amplitude, 0.0, 1000.0);
      t.number("frequency_hz", s.frequency_hz, 1e-3, 500.0);
      t.number("offset_nm", s.offset, -1000.0, 1000.0);
      break;
    case Action::torque_chirp: {
      need("amplitude_nm");
      need("f0_hz");
      need("f1_hz");
      t.number("amplitude_nm", s.amplitude, 0.0, 1000.0);
      t.number("f0_hz", s.f0_hz, 1e-3, 500.0);
      t.number("f1_hz", s.f1_hz, 1e-3, 500.0);
      t.number("offset_nm", s.offset, -1000.0, 1000.0);
      std::string sweep = "linear";
      t.text("sweep", sweep);
      if (sweep != "linear" && sweep != "log") {
        issues.push_back({file, s.line, "step '" + s.label + "': sweep must be linear or log"});
      }
      s.log_sweep = sweep == "log";
      break;
    }
    case Action::position_step:
      need("angle_rad");
      t.number("angle_rad", s.angle_rad, -10.0, 10.0);
      break;
    case Action::position_sine:
      need("amplitude_rad");
      need("frequency_hz");
      t.number("amplitude_rad", s.amplitude, 0.0, 10.0);
      t.number("frequency_hz", s.frequency_hz, 1e-3, 100.0);
      t.number("offset_rad", s.offset, -10.0, 10.0);
      break;
    case Action::inject: {
      need("fault");
      std::string fault;
      if (t.text("fault", fault)) {
        const int i = index_of(kInjections, fault);
        if (i < 0) {
          issues.push_back({file, s.line,
                            "step '" + s.label + "': fault '" + fault + "' is not one of " +
                                joined(kInjections)});
        } else {
          s.injection = static_cast<Injection>(i);
        }
      }
      t.number("value", s.value, -1e9, 1e9);
      if (s.injection == Injection::lost_commands && (s.value < 0.0 || s.value > 1.0)) {
        issues.push_back({file, s.line,
                          "step '" + s.label +
                              "': lost_commands value is a "
                              "probability, 0..1"});
      }
      break;
    }
    case Action::enable:
    case Action::disable:
    case Action::quick_stop:
    case Action::clear_faults:
      t.text("expect", s.expect);
      if (s.expect != "ok" && s.expect != "refused" && s.expect != "fault") {
        issues.push_back({file, s.line,
                          "step '" + s.label +
                              "': expect must be ok, refused or "
                              "fault"});
      }
      break;
    case Action::hold:
    case Action::wait:
      break;
  }
}

void parse_check(sil::Section& t, int index, Check& c, std::vector<sil::ConfigIssue>& issues,
                 const std::string& file) {
  c.line = t.line();
  std::string kind;
  if (!t.text("kind", kind)) {
    issues.push_back({file, c.line,
                      "check " + std::to_string(index + 1) + ": 'kind' is required (one of " +
                          joined(kChecks) + ")"});
    return;
  }
  const int k = index_of(kChecks, kind);
  if (k < 0) {
    issues.push_back({file, c.line,
                      "check " + std::to_string(index + 1) + ": kind '" + kind +
                          "' is not one of " + joined(kChecks)});
    return;
  }
  c.kind = static_cast<CheckKind>(k);
  t.text("step", c.step);
  t.number("from_s", c.from_s, 0.0, 3600.0);
  t.number("to_s", c.to_s, 0.0, 3600.0);
  const auto limit = [&](const char* key, double lo, double hi) {
    if (!t.has(key)) {
      issues.push_back({file, c.line, "check '" + kind + "': '" + key + "' is required"});
    }
    t.number(key, c.limit, lo, hi);
  };
  switch (c.kind) {
    case CheckKind::rms_torque_error:
    case CheckKind::max_torque_error:
    case CheckKind::max_joint_torque:
      limit("max_nm", 0.0, 1e4);
      break;
    case CheckKind::rms_position_error:
    case CheckKind::max_position_error:
      limit("max_rad", 0.0, 100.0);
      break;
    case CheckKind::overshoot:
      limit("max_percent", 0.0, 1e4);
      break;
    case CheckKind::rise_time:
      limit("max_s", 0.0, 3600.0);
      break;
    case CheckKind::settling_time:
      limit("max_s", 0.0, 3600.0);
      t.number("band_percent", c.band_percent, 0.01, 100.0);
      break;
    case CheckKind::bandwidth:
      limit("min_hz", 0.0, 1e4);
      break;
    case CheckKind::resonance_peak:
      limit("max_ratio", 0.0, 1e6);
      break;
    case CheckKind::reaction_time:
      limit("max_s", 0.0, 3600.0);
      [[fallthrough]];
    case CheckKind::final_state:
      if (!t.text("state", c.name)) {
        issues.push_back({file, c.line, "check '" + kind + "': 'state' is required"});
      } else if (index_of(kStates, c.name) < 0) {
        issues.push_back(
            {file, c.line,
             "check '" + kind + "': state '" + c.name + "' is not one of " + joined(kStates)});
      }
      break;
    case CheckKind::fault:
      if (!t.text("name", c.name)) {
        issues.push_back({file, c.line, "check 'fault': 'name' (the fault) is required"});
      }
      t.number("within_s", c.limit, 0.0, 3600.0);
      break;
    case CheckKind::no_fault:
      break;
  }
  if ((c.kind == CheckKind::overshoot || c.kind == CheckKind::rise_time ||
       c.kind == CheckKind::settling_time || c.kind == CheckKind::bandwidth ||
       c.kind == CheckKind::resonance_peak || c.kind == CheckKind::reaction_time ||
       c.kind == CheckKind::fault) &&
      c.step.empty()) {
    issues.push_back({file, c.line,
                      "check '" + kind +
                          "': 'step' (the label of the step it "
                          "measures) is required"});
  }
}

}  // namespace

const char* to_string(Action a) {
  return kActions[static_cast<int>(a)];
}
const char* to_string(Injection i) {
  return kInjections[static_cast<int>(i)];
}
const char* to_string(CheckKind k) {
  return kChecks[static_cast<int>(k)];
}

bool needs_sil(Injection i) {
  return i != Injection::lost_commands && i != Injection::none;
}

bool Scenario::needs_sil() const {
  for (const Step& s : steps) {
    if (s.action == Action::inject && bench::needs_sil(s.injection)) return true;
  }
  return false;
}

std::string Check::description() const {
  std::ostringstream o;
  o << to_string(kind);
  if (!name.empty()) o << " " << name;
  if (!step.empty()) o << " in '" << step << "'";
  return o.str();
}

std::vector<sil::ConfigIssue> parse_scenario(const std::string& toml_text,
                                             const std::string& file_name, Scenario* out) {
  std::vector<sil::ConfigIssue> issues;
  toml::table root;
  try {
    root = toml::parse(toml_text, file_name);
  } catch (const toml::parse_error& e) {
    issues.push_back(
        {file_name, static_cast<int>(e.source().begin.line), std::string(e.description())});
    return issues;
  }
  Scenario sc;
  sc.file = file_name;
  {
    sil::Section top(&root, "", file_name, &issues, nullptr);
    top.section("scenario", [&](sil::Section& s) {
      if (!s.text("name", sc.name)) {
        issues.push_back({file_name, s.line(), "[scenario] name is required"});
      }
      s.text("description", sc.description);
      s.number("setpoint_rate_hz", sc.setpoint_rate_hz, 1.0, 1000.0);
      s.number("settle_s", sc.settle_s, 0.0, 60.0);
      if (const toml::node* n = s.find("expect_faults")) {
        const toml::array* a = n->as_array();
        if (!a) {
          s.report(n->source().begin.line, "scenario.expect_faults: expected an array of names");
        } else {
          for (const toml::node& e : *a) {
            if (auto v = e.value_exact<std::string>()) {
              sc.expected_faults.push_back(*v);
            } else {
              s.report(e.source().begin.line, "scenario.expect_faults: expected strings");
            }
          }
        }
      }
    });
    if (!root.get("scenario")) issues.push_back({file_name, 1, "[scenario] table is required"});
    top.section("limits", [&](sil::Section& s) {
      s.number("max_joint_torque_nm", sc.limits.max_joint_torque_nm, 0.0, 1e4);
      s.number("max_link_velocity_rad_s", sc.limits.max_link_velocity_rad_s, 0.0, 1e3);
      s.number("min_angle_rad", sc.limits.min_angle_rad, -100.0, 100.0);
      s.number("max_angle_rad", sc.limits.max_angle_rad, -100.0, 100.0);
    });
    top.section("sil", [&](sil::Section& s) {
      s.choice("controller", sc.sil.controller, {"none", "dob", "friction"});
      std::string link = "free";
      s.text("link", link);
      if (link != "free" && link != "locked") {
        s.report(static_cast<uint32_t>(s.line()), "sil.link: expected free or locked");
      }
      sc.sil.link_locked = link == "locked";
      int64_t seed = -1;
      s.integer("seed", seed, 0, INT64_MAX);
      if (seed >= 0) sc.sil.seed = static_cast<uint64_t>(seed);
      s.text("config", sc.sil.config);
    });
    const auto array_of_tables = [&](const char* key, auto&& each) {
      const toml::node* n = top.find(key);
      if (!n) return;
      const toml::array* a = n->as_array();
      if (!a || !a->is_array_of_tables()) {
        top.report(n->source().begin.line, std::string(key) + ": expected [[" + key + "]] tables");
        return;
      }
      int i = 0;
      for (const toml::node& e : *a) {
        sil::Section t(e.as_table(), std::string(key) + "[" + std::to_string(i + 1) + "]",
                       file_name, &issues, nullptr);
        each(t, i);
        ++i;
      }
    };
    array_of_tables("step", [&](sil::Section& t, int i) {
      Step s;
      parse_step(t, i, s, issues, file_name);
      sc.steps.push_back(s);
    });
    array_of_tables("check", [&](sil::Section& t, int i) {
      Check c;
      parse_check(t, i, c, issues, file_name);
      sc.checks.push_back(c);
    });
  }  // unknown keys are reported when the sections close
  if (sc.steps.empty()) issues.push_back({file_name, 1, "a scenario needs at least one [[step]]"});
  if (sc.limits.min_angle_rad >= sc.limits.max_angle_rad) {
    issues.push_back({file_name, 1, "limits: min_angle_rad must be below max_angle_rad"});
  }
  std::set<std::string> labels;
  for (const Step& s : sc.steps) {
    if (!labels.insert(s.label).second) {
      issues.push_back({file_name, s.line, "step label '" + s.label + "' is used twice"});
    }
  }
  for (const Check& c : sc.checks) {
    if (!c.step.empty() && !labels.count(c.step)) {
      issues.push_back(
          {file_name, c.line,
           "check '" + std::string(to_string(c.kind)) + "': no step is labelled '" + c.step + "'"});
    }
  }
  if (issues.empty()) *out = std::move(sc);
  return issues;
}

std::vector<sil::ConfigIssue> load_scenario(const std::string& path, Scenario* out) {
  std::string text;
  if (std::string e = tools::read_regular_file(path, tools::kMaxConfigBytes, &text); !e.empty()) {
    return {{path, 0, e.substr(path.size() + 2)}};
  }
  return parse_scenario(text, path, out);
}

}  // namespace tjc::bench
