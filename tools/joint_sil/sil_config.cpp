#include "sil_config.hpp"

#include "tool_common/files.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <initializer_list>
#include <map>
#include <set>
#include <sstream>

#include "toml_section.hpp"

namespace tjc::sil {

namespace {

// Every field of the TOML form, declared once. The parser and the writer both walk this list, so
// a field cannot be readable but not printable, or the other way round.
template <class Visitor>
void visit_gains(Visitor& v, GainSet& g) {
  v.number("torque_kp", g.torque_kp, 0.0, 100.0);
  v.number("torque_ki", g.torque_ki, 0.0, 1e4);
  v.number("position_kp", g.position_kp, 0.0, 1e4);
  v.number("position_kd", g.position_kd, 0.0, 1e3);
}

// The simulated joint's sections. `torque_constant` (the firmware's, for the gains) only in the
// whole configuration: a plant file has none.
template <class Visitor>
void visit_plant(Visitor& top, TruePlant& c, double* torque_constant) {
  top.section("plant", [&](auto& s) {
    sim::PlantParams& p = c.plant;
    s.number("motor_inertia_kg_m2", p.motor_inertia_kg_m2, 1e-10, 1.0);
    s.number("motor_damping_nm_s_per_rad", p.motor_damping_nm_s_per_rad, 0.0, 1.0);
    s.number("link_mass_kg", p.link_mass_kg, 1e-6, 1e3);
    s.number("link_com_m", p.link_com_m, 0.0, 10.0);
    s.number("link_inertia_kg_m2", p.link_inertia_kg_m2, 1e-6, 1e3);
    s.number("joint_stiffness_nm_per_rad", p.joint_stiffness_nm_per_rad, 1e-3, 1e7);
    s.number("joint_damping_nm_s_per_rad", p.joint_damping_nm_s_per_rad, 0.0, 1e4);
    s.number("gear_ratio", p.gear_ratio, 1.0, 1e4);
    s.number("gravity_m_s2", p.gravity_m_s2, 0.0, 100.0);
    s.boolean("link_locked", p.link_locked);
    s.number("locked_angle_rad", p.locked_angle_rad, -100.0, 100.0);
    s.section("friction", [&](auto& f) {
      f.number("coulomb_nm", p.friction.coulomb_nm, 0.0, 10.0);
      f.number("viscous_nm_s_per_rad", p.friction.viscous_nm_s_per_rad, 0.0, 1.0);
      f.number("stribeck_nm", p.friction.stribeck_nm, 0.0, 10.0);
      f.number("stribeck_velocity_rad_s", p.friction.stribeck_velocity_rad_s, 1e-6, 1e4);
      f.number("smoothing_velocity_rad_s", p.friction.smoothing_velocity_rad_s, 1e-6, 1e3);
    });
    s.section("disturbance", [&](auto& d) {
      d.number("step_nm", p.disturbance.step_nm, -10.0, 10.0);
      d.number("step_time_s", p.disturbance.step_time_s, 0.0, 1e6);
      d.number("ripple_amplitude_nm", p.disturbance.ripple_amplitude_nm, 0.0, 10.0);
      d.number("ripple_per_motor_rev", p.disturbance.ripple_per_motor_rev, 0.0, 1e3);
      d.number("ripple_phase_rad", p.disturbance.ripple_phase_rad, -100.0, 100.0);
    });
  });
  // delay_ticks: the ticks between a sensor's sample (or the drive's set value) and its effect,
  // the board's by default (sim_hal/sensor_models.hpp).
  constexpr int kMaxDelay = sim::kMaxSampleDelayTicks;
  top.section("motor_encoder", [&](auto& s) {
    s.integer("counts_per_rev", c.motor_encoder.counts_per_rev, 4, 1 << 24);
    s.integer("delay_ticks", c.motor_encoder.delay_ticks, 0, kMaxDelay);
    s.boolean("inverted", c.motor_encoder.inverted);
  });
  top.section("link_encoder", [&](auto& s) {
    s.integer("bits", c.link_encoder.bits, 8, 24);
    s.integer("delay_ticks", c.link_encoder.delay_ticks, 0, kMaxDelay);
    s.boolean("inverted", c.link_encoder.inverted);
    s.number("zero_offset_rad", c.link_encoder.zero_offset_rad, -3.2, 3.2);
  });
  top.section("torque_sensor", [&](auto& s) {
    sim::TorqueSensorParams& t = c.torque_sensor;
    s.number("range_nm", t.range_nm, 1e-3, 1e5);
    s.integer("bits", t.bits, 8, 24);
    s.number("noise_std_nm", t.noise_std_nm, 0.0, 100.0);
    s.number("offset_nm", t.offset_nm, -1e3, 1e3);
    s.number("gain_error", t.gain_error, -0.5, 0.5);
    s.integer("delay_ticks", t.delay_ticks, 0, kMaxDelay);
    s.boolean("inverted", t.inverted);
  });
  top.section("drive", [&](auto& s) {
    s.number("max_torque_nm", c.drive.max_torque_nm, 1e-4, 100.0);
    s.integer("delay_ticks", c.drive.delay_ticks, 0, kMaxDelay);
    if (torque_constant != nullptr) {
      s.number("torque_constant_nm_per_a", *torque_constant, 1e-5, 10.0);
    }
  });
}

template <class Visitor>
void visit_fields(Visitor& top, SilConfig& c) {
  top.section("simulation", [&](auto& s) {
    s.number("period_s", c.period_s, 1e-5, 0.1);
    s.integer("substeps", c.substeps, 1, 1000);
    s.integer("seed", c.seed, 0, INT64_MAX);
  });
  TruePlant own{c.plant, c.motor_encoder, c.link_encoder, c.torque_sensor, c.drive};
  visit_plant(top, own, &c.torque_constant_nm_per_a);
  c.plant = own.plant;
  c.motor_encoder = own.motor_encoder;
  c.link_encoder = own.link_encoder;
  c.torque_sensor = own.torque_sensor;
  c.drive = own.drive;
  // The firmware's model and calibration (what commissioning measures: jointctl calibrate,
  // identify): the joint parameters of the same names.
  top.section("model", [&](auto& s) {
    app::JointModel& m = c.joint.model;
    s.number("joint_stiffness_nm_per_rad", m.stiffness_nm_per_rad, 1e-3, 1e6);
    s.number("joint_damping_nm_s_per_rad", m.damping_nm_s_per_rad, 0.0, 1e4);
    s.number("gear_ratio", m.gear_ratio, 1e-3, 1e4);
  });
  top.section("calibration", [&](auto& s) {
    s.integer("torque_sensor_offset_code", c.joint.torque_sensor.offset_code, -8388608, 8388607);
    s.number("torque_sensor_gain", c.torque_sensor_gain, 0.5, 2.0);
    s.boolean("torque_sensor_inverted", c.joint.torque_sensor.inverted);
    s.boolean("motor_encoder_inverted", c.joint.control.motor_encoder_inverted);
    s.boolean("link_encoder_inverted", c.joint.control.link_encoder_inverted);
    s.number("link_zero_offset_rad", c.joint.link.zero_offset_rad, -3.2, 3.2);
  });
  top.section("controller", [&](auto& s) {
    control::ControllerConfig& k = c.joint.control;
    s.number("max_motor_velocity_rad_s", k.max_motor_velocity_rad_s, 1.0, 1e5);
    s.number("motor_velocity_filter_s", k.motor_velocity_filter_s, 0.0, 1.0);
    s.number("link_velocity_filter_s", k.link_velocity_filter_s, 0.0, 1.0);
    s.number("torque_ref_limit_nm", k.torque_ref_limit_nm, 1e-3, 1e4);
    s.number("motor_torque_limit_nm", k.pi.output_max_nm, 1e-4, 100.0);
    s.boolean("gravity_feedforward", c.gravity_feedforward);
    s.section("dob", [&](auto& d) {
      d.number("nominal_inertia_kg_m2", k.dob.nominal_inertia_kg_m2, 1e-10, 1.0);
      d.number("nominal_damping_nm_s_per_rad", k.dob.nominal_damping_nm_s_per_rad, 0.0, 1.0);
      d.number("filter_time_constant_s", k.dob.filter_time_constant_s, 1e-5, 1.0);
      d.integer("q_order", k.dob.q_shape.order, 2, 6);
      d.integer("q_numerator_order", k.dob.q_shape.numerator_order, 0, 4);
      d.number("estimate_limit_nm", k.dob.estimate_limit_nm, 1e-6, 100.0);
    });
    s.section("friction", [&](auto& f) {
      f.number("coulomb_nm", k.friction.coulomb_nm, 0.0, 10.0);
      f.number("viscous_nm_s_per_rad", k.friction.viscous_nm_s_per_rad, 0.0, 1.0);
      f.number("tanh_sharpness_s_per_rad", k.friction.tanh_sharpness_s_per_rad, 1e-3, 1e4);
    });
    s.section("friction_ff", [&](auto& f) {
      f.boolean("enabled", k.friction_ff.enabled);
      f.number("velocity_band_rad_s", k.friction_ff.velocity_band_rad_s, 1e-3, 1e4);
    });
    s.section("reference_ff", [&](auto& f) {
      f.boolean("enabled", k.reference_ff.enabled);
      f.number("prefilter_time_constant_s", k.reference_ff.prefilter_time_constant_s, 1e-4, 1.0);
    });
  });
  top.section("gains", [&](auto& s) {
    s.section("dob", [&](auto& g) { visit_gains(g, c.dob_gains); });
    s.section("friction", [&](auto& g) { visit_gains(g, c.friction_gains); });
    s.section("none", [&](auto& g) { visit_gains(g, c.none_gains); });
  });
  top.section("safety", [&](auto& s) {
    app::SafetyConfig& f = c.joint.safety;
    const auto reactions = {"zero_torque", "damp", "hold_position"};
    s.number("command_timeout_s", f.command_timeout_s, 0.0, 60.0);
    s.choice("command_timeout_reaction", f.command_timeout_reaction, reactions);
    s.number("heartbeat_timeout_s", f.heartbeat_timeout_s, 0.0, 60.0);
    s.choice("heartbeat_reaction", f.heartbeat_reaction, reactions);
    s.choice("limit_fault_reaction", f.limit_fault_reaction, reactions);
    s.number("damping_nm_s_per_rad", f.damping_nm_s_per_rad, 0.0, 1e3);
    s.number("quick_stop_hold_velocity_rad_s", f.quick_stop_hold_velocity_rad_s, 1e-4, 10.0);
  });
  top.section("limits", [&](auto& s) {
    app::JointLimits& l = c.joint.limits;
    s.number("max_joint_torque_nm", l.max_joint_torque_nm, 1e-3, 1e4);
    s.number("max_link_velocity_rad_s", l.max_link_velocity_rad_s, 1e-3, 1e3);
    s.number("min_angle_rad", l.min_angle_rad, -1e4, 1e4);
    s.number("max_angle_rad", l.max_angle_rad, -1e4, 1e4);
    s.number("angle_margin_rad", l.angle_margin_rad, 0.0, 10.0);
  });
}

// Prints the fields as TOML (the visitor's other side).
class Writer {
 public:
  explicit Writer(std::ostringstream* out, std::string path = "")
      : out_(out), path_(std::move(path)) {}
  void number(const char* key, double& v, double, double) {
    // The shortest form that reads back as the same double.
    char buf[64];
    for (int precision = 15; precision <= 17; ++precision) {
      std::snprintf(buf, sizeof buf, "%.*g", precision, v);
      if (std::strtod(buf, nullptr) == v) break;
    }
    std::string text = buf;
    if (text.find_first_of(".eEn") == std::string::npos) text += ".0";  // keep it a TOML float
    *out_ << key << " = " << text << "\n";
  }
  template <typename Int>
  void integer(const char* key, Int& v, int64_t, int64_t) {
    *out_ << key << " = " << static_cast<int64_t>(v) << "\n";
  }
  void boolean(const char* key, bool& v) {
    *out_ << key << " = " << (v ? "true" : "false") << "\n";
  }
  template <typename Enum>
  void choice(const char* key, Enum& v, std::initializer_list<const char*> names) {
    *out_ << key << " = \"" << names.begin()[static_cast<size_t>(v)] << "\"\n";
  }
  template <class Body>
  void section(const char* key, Body&& body) {
    const std::string path = path_.empty() ? key : path_ + "." + key;
    *out_ << "\n[" << path << "]\n";
    Writer sub(out_, path);
    body(sub);
  }

 private:
  std::ostringstream* out_;
  std::string path_;
};

void bind_config(const toml::table& root, const std::string& file, SilConfig& c,
                 std::vector<ConfigIssue>* issues, std::map<std::string, int>* lines) {
  Section top(&root, "", file, issues, lines);
  visit_fields(top, c);
}

int line_of(const std::map<std::string, int>& lines, const std::string& field) {
  // Plant and controller validation name fields by their own paths; try the config's prefixes.
  const auto it = lines.find(field);
  return it == lines.end() ? 0 : it->second;
}

}  // namespace

std::string ConfigIssue::to_string() const {
  std::ostringstream s;
  s << (file.empty() ? "<config>" : file);
  if (line > 0) s << ":" << line;
  s << ": " << message;
  return s.str();
}

SilConfig default_config() {
  SilConfig c;
  using control::Compensation;
  c.dob_gains = app::paper_gains(Compensation::dob, c.torque_constant_nm_per_a, c.period_s);
  c.friction_gains =
      app::paper_gains(Compensation::friction, c.torque_constant_nm_per_a, c.period_s);
  c.none_gains = c.friction_gains;
  c.joint.control.pi.output_max_nm = c.drive.max_torque_nm;
  return c;
}

app::JointConfig joint_config_for(const SilConfig& c, control::Compensation compensation) {
  const GainSet& g = compensation == control::Compensation::dob        ? c.dob_gains
                     : compensation == control::Compensation::friction ? c.friction_gains
                                                                       : c.none_gains;
  const app::SensorResolution sensors{static_cast<double>(c.motor_encoder.counts_per_rev),
                                      c.link_encoder.bits, c.torque_sensor.range_nm,
                                      c.torque_sensor.bits};
  app::JointConfig j = app::joint_config_with(c.joint, compensation, g, sensors,
                                              c.joint.control.pi.output_max_nm, c.period_s);
  // joint_config_with leaves the sensor as built (nominal scale, no offset): [calibration]'s.
  j.torque_sensor.offset_code = c.joint.torque_sensor.offset_code;
  j.torque_sensor.nm_per_code *= c.torque_sensor_gain;
  j.control.pd.gravity_torque_nm =
      c.gravity_feedforward ? c.plant.link_mass_kg * c.plant.gravity_m_s2 * c.plant.link_com_m
                            : 0.0;
  return j;
}

const char* compensation_name(control::Compensation c) {
  switch (c) {
    case control::Compensation::dob:
      return "dob";
    case control::Compensation::friction:
      return "friction";
    case control::Compensation::none:
      return "none";
  }
  return "?";
}

namespace {

// Where a controller-side field lives in the SIL's TOML.
std::string config_path_of(const std::string& field, control::Compensation variant) {
  const std::string gains = std::string("gains.") + compensation_name(variant) + ".";
  if (field == "pi.kp") return gains + "torque_kp";
  if (field == "pi.ki") return gains + "torque_ki";
  if (field == "pd.kp_nm_per_rad") return gains + "position_kp";
  if (field == "pd.kd_nm_s_per_rad") return gains + "position_kd";
  if (field == "pi.output_max_nm" || field == "pi.output_min_nm") {
    return "controller.motor_torque_limit_nm";
  }
  if (field == "control.torque_ref_limit_nm") return "controller.torque_ref_limit_nm";
  if (field.rfind("limits.", 0) == 0 || field.rfind("safety.", 0) == 0) return field;
  if (field == "dob.q_order" || field == "dob.q_numerator_order") return "controller." + field;
  return "controller." + field;
}

void validate_plant(const TruePlant& p, const std::string& file,
                    const std::map<std::string, int>& lines, std::vector<ConfigIssue>& issues) {
  auto add_param_errors = [&](const sim::ParamErrors& errors, const std::string& prefix) {
    for (const sim::ParamError& e : errors) {
      const std::string path = prefix + e.field;
      std::ostringstream m;
      m << path << ": " << e.value << " is not allowed (allowed " << e.allowed << ")";
      issues.push_back({file, line_of(lines, path), m.str()});
    }
  };
  add_param_errors(sim::validate(p.plant), "plant.");
  add_param_errors(sim::validate(p.motor_encoder), "motor_encoder.");
  add_param_errors(sim::validate(p.link_encoder), "link_encoder.");
  add_param_errors(sim::validate(p.torque_sensor), "torque_sensor.");
  add_param_errors(sim::validate(p.drive), "drive.");
}

std::vector<ConfigIssue> validate_with_lines(const SilConfig& c, const std::string& file,
                                             const std::map<std::string, int>& lines) {
  std::vector<ConfigIssue> issues;
  validate_plant({c.plant, c.motor_encoder, c.link_encoder, c.torque_sensor, c.drive}, file, lines,
                 issues);
  for (const auto variant :
       {control::Compensation::dob, control::Compensation::friction, control::Compensation::none}) {
    const control::ConfigError e = app::validate(joint_config_for(c, variant));
    if (!e) continue;
    const std::string path = config_path_of(e.field, variant);
    std::ostringstream m;
    m << path << ": " << e.value << " is not allowed (allowed " << e.allowed << ")";
    ConfigIssue issue{file, line_of(lines, path), m.str()};
    const bool seen = std::any_of(issues.begin(), issues.end(),
                                  [&](const ConfigIssue& i) { return i.message == issue.message; });
    if (!seen) issues.push_back(issue);
  }
  return issues;
}

}  // namespace

std::vector<ConfigIssue> validate(const SilConfig& c, const std::string& file) {
  return validate_with_lines(c, file, {});
}

std::vector<ConfigIssue> parse_config(const std::string& text, const std::string& file,
                                      const SilConfig& base, SilConfig* out) {
  std::vector<ConfigIssue> issues;
  toml::table root;
  try {
    root = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    issues.push_back({file, static_cast<int>(e.source().begin.line), std::string(e.description())});
    return issues;
  }
  SilConfig c = base;
  std::map<std::string, int> lines;
  bind_config(root, file, c, &issues, &lines);
  std::stable_sort(issues.begin(), issues.end(),
                   [](const ConfigIssue& a, const ConfigIssue& b) { return a.line < b.line; });
  if (!issues.empty()) return issues;
  issues = validate_with_lines(c, file, lines);
  if (issues.empty()) *out = c;
  return issues;
}

std::string to_toml(const SilConfig& config) {
  std::ostringstream out;
  out << "# joint_sil configuration (every field; units in the names)\n";
  SilConfig copy = config;
  Writer w(&out);
  visit_fields(w, copy);
  return out.str();
}

TruePlant simulated_plant(const SilConfig& c) {
  if (c.true_plant) return *c.true_plant;
  return {c.plant, c.motor_encoder, c.link_encoder, c.torque_sensor, c.drive};
}

std::vector<ConfigIssue> parse_plant(const std::string& text, const std::string& file,
                                     const SilConfig& config, TruePlant* out) {
  std::vector<ConfigIssue> issues;
  toml::table root;
  try {
    root = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    issues.push_back({file, static_cast<int>(e.source().begin.line), std::string(e.description())});
    return issues;
  }
  TruePlant p = simulated_plant(config);
  std::map<std::string, int> lines;
  {
    // A firmware section ([controller], [model], ...) is an unknown key here: it belongs in
    // --config.
    Section top(&root, "", file, &issues, &lines);
    visit_plant(top, p, nullptr);
  }
  std::stable_sort(issues.begin(), issues.end(),
                   [](const ConfigIssue& a, const ConfigIssue& b) { return a.line < b.line; });
  if (!issues.empty()) return issues;
  validate_plant(p, file, lines, issues);
  if (issues.empty()) *out = p;
  return issues;
}

std::vector<ConfigIssue> load_plant_file(const std::string& path, SilConfig* config) {
  std::string text;
  if (std::string e = tools::read_regular_file(path, tools::kMaxConfigBytes, &text); !e.empty()) {
    return {{path, 0, e.substr(path.size() + 2)}};
  }
  TruePlant p;
  auto issues = parse_plant(text, path, *config, &p);
  if (issues.empty()) config->true_plant = p;
  return issues;
}

std::string to_toml(const TruePlant& plant) {
  std::ostringstream out;
  out << "# joint_sil plant (--plant: the simulated joint, every field)\n";
  TruePlant copy = plant;
  Writer w(&out);
  visit_plant(w, copy, nullptr);
  return out.str();
}

std::vector<ConfigIssue> load_config_file(const std::string& path, SilConfig* out) {
  // A bounded regular file: a directory, a FIFO or /dev/zero is refused, never read.
  std::string text;
  if (std::string e = tools::read_regular_file(path, tools::kMaxConfigBytes, &text); !e.empty()) {
    return {{path, 0, e.substr(path.size() + 2)}};
  }
  return parse_config(text, path, default_config(), out);
}

}  // namespace tjc::sil
