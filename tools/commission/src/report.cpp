#include "commission/report.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "tool_common/files.hpp"

namespace tjc::commission {

namespace {

struct Field {
  const char* key;
  Estimate IdentifiedModel::*member;
  const char* unit;
};
constexpr Field kFields[] = {
    {"motor_inertia_kg_m2", &IdentifiedModel::motor_inertia_kg_m2, "kg m^2"},
    {"motor_damping_nm_s_per_rad", &IdentifiedModel::motor_damping_nm_s_per_rad, "Nm s/rad"},
    {"joint_stiffness_nm_per_rad", &IdentifiedModel::joint_stiffness_nm_per_rad, "Nm/rad"},
    {"joint_damping_nm_s_per_rad", &IdentifiedModel::joint_damping_nm_s_per_rad, "Nm s/rad"},
    {"gear_ratio", &IdentifiedModel::gear_ratio, ""},
    {"coulomb_nm", &IdentifiedModel::coulomb_nm, "Nm"},
    {"delay_s", &IdentifiedModel::delay_s, "s"},
    {"torque_offset_nm", &IdentifiedModel::torque_offset_nm, "Nm"},
    {"torque_gain", &IdentifiedModel::torque_gain, ""},
};

std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

}  // namespace

std::string model_to_toml(const IdentifiedModel& m) {
  std::ostringstream o;
  o << "# The joint as identified (jointctl identify / commission): value and one standard\n"
       "# deviation of each estimate.\n[model]\n";
  o << "period_s = " << num(m.period_s) << "\n";
  o << "max_motor_torque_nm = " << num(m.max_motor_torque_nm) << "\n";
  o << "torque_noise_nm = " << num(m.torque_noise_nm) << "\n";
  o << "gear_ratio_from_encoders = " << (m.gear_ratio_from_encoders ? "true" : "false") << "\n";
  for (const Field& f : kFields) {
    const Estimate& e = m.*f.member;
    o << "\n[model." << f.key << "]\nvalue = " << num(e.value) << "\nsigma = " << num(e.sigma)
      << (f.unit[0] ? std::string("  # ") + f.unit : std::string()) << "\n";
  }
  return o.str();
}

namespace {
struct FreeField {
  const char* key;
  Estimate FreeFit::*member;
  const char* unit;
};
constexpr FreeField kFreeFields[] = {
    {"gear_ratio", &FreeFit::gear_ratio, ""},
    {"spring", &FreeFit::spring, "Nm/rad motor: g ks / n"},
    {"stiffness", &FreeFit::stiffness, "Nm/rad: g ks"},
    {"damping", &FreeFit::damping, "Nm s/rad: g kd"},
};
}  // namespace

std::string free_to_toml(const FreeFit& f) {
  std::ostringstream o;
  o << "# The free-link fit (jointctl identify --link free): the gear ratio from the encoders and\n"
       "# the spring with the sensor's gain g in it. Give it to the locked run: --free FILE.\n"
       "[free]\nlink_range_rad = "
    << num(f.link_range_rad) << "\n";
  for (const FreeField& k : kFreeFields) {
    const Estimate& e = f.*k.member;
    o << "\n[free." << k.key << "]\nvalue = " << num(e.value) << "\nsigma = " << num(e.sigma)
      << (k.unit[0] ? std::string("  # ") + k.unit : std::string()) << "\n";
  }
  return o.str();
}

std::string free_from_toml(const std::string& text, const std::string& file, FreeFit* out) {
  toml::table t;
  try {
    t = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    return file + ": " + std::string(e.description());
  }
  const auto* table = t["free"].as_table();
  if (table == nullptr) return file + ": no [free] table (identify --link free's free.toml)";
  const toml::node_view<const toml::node> fv{table};
  FreeFit f;
  const auto number = [&](const toml::node_view<const toml::node>& n, const std::string& key,
                          double lo, double hi, double* v) -> std::string {
    const auto x = n.value<double>();
    if (!x || !std::isfinite(*x) || *x < lo || *x > hi) {
      return file + ": free." + key + " must be a number in [" + num(lo) + ", " + num(hi) + "]";
    }
    *v = *x;
    return {};
  };
  if (auto e = number(fv["link_range_rad"], "link_range_rad", 0, 10, &f.link_range_rad); !e.empty())
    return e;
  for (const FreeField& k : kFreeFields) {
    Estimate& e = f.*k.member;
    const std::string key = k.key;
    // The gear ratio and both stiffnesses are positive (fit_free refuses the record otherwise).
    const double lo = key == "damping" ? -1e6 : 1e-9;
    if (auto err = number(fv[key]["value"], key + ".value", lo, 1e6, &e.value); !err.empty())
      return err;
    if (auto err = number(fv[key]["sigma"], key + ".sigma", 0, 1e6, &e.sigma); !err.empty())
      return err;
  }
  *out = f;
  return {};
}

std::string model_from_toml(const std::string& text, const std::string& file,
                            IdentifiedModel* out) {
  toml::table t;
  try {
    t = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    return file + ": " + std::string(e.description());
  }
  IdentifiedModel m;
  const auto* model = t["model"].as_table();
  if (model == nullptr) return file + ": no [model] table";
  const auto number = [&](const toml::node_view<const toml::node>& n, const std::string& key,
                          double lo, double hi, double* v) -> std::string {
    const auto x = n.value<double>();
    if (!x || !std::isfinite(*x) || *x < lo || *x > hi) {
      return file + ": model." + key + " must be a number in [" + num(lo) + ", " + num(hi) + "]";
    }
    *v = *x;
    return {};
  };
  const toml::node_view<const toml::node> mv{model};
  if (auto e = number(mv["period_s"], "period_s", 1e-5, 1, &m.period_s); !e.empty()) return e;
  if (auto e = number(mv["max_motor_torque_nm"], "max_motor_torque_nm", 1e-3, 100,
                      &m.max_motor_torque_nm);
      !e.empty())
    return e;
  if (auto e = number(mv["torque_noise_nm"], "torque_noise_nm", 0, 10, &m.torque_noise_nm);
      !e.empty())
    return e;
  m.gear_ratio_from_encoders = mv["gear_ratio_from_encoders"].value_or(false);
  for (const Field& f : kFields) {
    Estimate& e = m.*f.member;
    const std::string key = f.key;
    if (auto err = number(mv[key]["value"], key + ".value", -1e6, 1e6, &e.value); !err.empty())
      return err;
    if (auto err = number(mv[key]["sigma"], key + ".sigma", 0, 1e6, &e.sigma); !err.empty())
      return err;
  }
  const auto positive = [&](double v, const char* key) {
    return v > 0 ? std::string() : file + ": model." + key + ".value must be > 0";
  };
  for (const auto& [v, key] : {std::pair{m.motor_inertia_kg_m2.value, "motor_inertia_kg_m2"},
                               {m.joint_stiffness_nm_per_rad.value, "joint_stiffness_nm_per_rad"},
                               {m.joint_damping_nm_s_per_rad.value, "joint_damping_nm_s_per_rad"},
                               {m.gear_ratio.value, "gear_ratio"},
                               {m.torque_gain.value, "torque_gain"}}) {
    if (auto e = positive(v, key); !e.empty()) return e;
  }
  if (m.delay_s.value < 0 || m.delay_s.value > 20 * m.period_s) {
    return file + ": model.delay_s.value must be in [0, 20 periods]";
  }
  *out = m;
  return {};
}

std::string tuned_to_toml(const sil::SilConfig& like, const IdentifiedModel& m, const Design& d) {
  sil::SilConfig c = identified_joint(like, m);
  c.joint.control.dob.nominal_inertia_kg_m2 = d.controller.nominal_inertia_kg_m2;
  c.joint.control.dob.nominal_damping_nm_s_per_rad = d.controller.nominal_damping_nm_s_per_rad;
  c.joint.control.dob.filter_time_constant_s = d.controller.filter_time_constant_s;
  c.joint.control.dob.q_shape = d.controller.q_shape;
  // The firmware's calibration undoes the sensor's identified offset and gain.
  c.joint.torque_sensor.offset_code = static_cast<int32_t>(
      std::lround(m.torque_offset_nm.value /
                  (c.torque_sensor.range_nm / std::ldexp(1.0, c.torque_sensor.bits - 1))));
  c.torque_sensor_gain = 1.0 / m.torque_gain.value;
  c.joint.detection.torque_noise_limit_nm =
      std::max(c.joint.detection.torque_noise_limit_nm, 3.0 * 1.13 * m.torque_noise_nm);
  sil::GainSet& g = d.controller.dob ? c.dob_gains : c.friction_gains;
  g.torque_kp = d.controller.kp;
  g.torque_ki = d.controller.ki;
  if (!d.controller.dob) {
    c.joint.control.friction.coulomb_nm = 0.8 * std::max(0.0, m.coulomb_nm.value);
    c.joint.control.friction.viscous_nm_s_per_rad = 0.0;
  }
  c.joint.model.stiffness_nm_per_rad = m.joint_stiffness_nm_per_rad.value;
  c.joint.model.damping_nm_s_per_rad = m.joint_damping_nm_s_per_rad.value;
  c.joint.model.gear_ratio = m.gear_ratio.value;
  return std::string(
             "# Tuned by jointctl commission. The plant is the identified joint as the\n"
             "# calibrated firmware sees it. Run it with joint_sil --controller ") +
         (d.controller.dob ? "dob" : "friction") + ".\n" + sil::to_toml(c);
}

std::string report_markdown(const CommissionResult& c) {
  std::ostringstream o;
  o << "# Commissioning report\n\n";
  if (!c.problems.empty()) {
    o << "**Not commissioned; nothing was written to the joint.**\n\n";
    for (const auto& p : c.problems) o << "- " << p << "\n";
    o << "\n";
  }
  o << "## Experiments\n\n";
  for (const auto& l : c.identify.log) o << "- " << l << "\n";
  const IdentifiedModel& m = c.identify.id.model;
  o << "\n## Identified model\n\n| quantity | value | sigma |\n|---|---|---|\n";
  for (const Field& f : kFields) {
    const Estimate& e = m.*f.member;
    o << "| " << f.key << " | " << num(e.value) << " | " << num(e.sigma) << " |\n";
  }
  o << "| torque_noise_nm | " << num(m.torque_noise_nm) << " | |\n";
  const LockedFit& lf = c.identify.id.locked;
  o << "\nMotor-equation fit: R^2 " << num(lf.motor_fit_r2) << ", residual RMS "
    << num(lf.motor_residual_rms_nm) << " Nm; spring fit residual "
    << num(lf.spring_residual_rms_nm) << " Nm.\n";
  if (!lf.lines_hz.empty()) {
    o << "\n### Measured vs model, locked (tau / u)\n\n| f Hz | measured dB | model dB | measured "
         "deg | model deg |\n|---|---|---|---|---|\n";
    const LoopPlant lp = loop_plant_of(m, SensorScales{});
    for (size_t i = 0; i < lf.lines_hz.size(); i += 3) {
      const std::complex<double> meas = lf.tau[i] / m.torque_gain.value / lf.u[i];
      const std::complex<double> model =
          plant_response(lp, lf.lines_hz[i]) *
          std::polar(1.0, -2 * 3.14159265358979323846 * lf.lines_hz[i] * m.delay_s.value);
      char b[200];
      std::snprintf(b, sizeof b, "| %.0f | %.2f | %.2f | %.1f | %.1f |\n", lf.lines_hz[i],
                    20 * std::log10(std::abs(meas)), 20 * std::log10(std::abs(model)),
                    std::arg(meas) * 57.29578, std::arg(model) * 57.29578);
      o << b;
    }
  }
  if (c.tune.ok) {
    const Design& d = c.tune.design;
    char b[600];
    std::snprintf(
        b, sizeof b,
        "\n## Design\n\nPI kp %.4g, ki %.4g 1/s; DOB Jm^ %.4g kg m^2, bm^ %.4g, Q%d%d, "
        "fc %.4g s. Predicted (linear, identified model): bandwidth %.1f Hz, overshoot "
        "%.1f %%, phase margin %.1f deg, gain margin %.1f dB, sensitivity peak %.2f dB; "
        "worst over Jm +-50 %% / ks +-30 %%: PM %.1f deg, GM %.1f dB, S %.2f dB. SIL "
        "steps on the identified joint: worst overshoot %.1f %% (%d designs evaluated).\n",
        d.controller.kp, d.controller.ki, d.controller.nominal_inertia_kg_m2,
        d.controller.nominal_damping_nm_s_per_rad, d.controller.q_shape.order,
        d.controller.q_shape.numerator_order, d.controller.filter_time_constant_s,
        d.nominal.bandwidth_hz, d.nominal.overshoot_pct, d.nominal.phase_margin_deg,
        d.nominal.gain_margin_db, d.nominal.sensitivity_peak_db, d.worst.phase_margin_deg,
        d.worst.gain_margin_db, d.worst.sensitivity_peak_db, c.tune.sil_overshoot_pct,
        c.tune.evaluated);
    o << b;
    if (!c.tune.note.empty()) o << "\n" << c.tune.note << "\n";
    const Verification& v = c.verification;
    std::snprintf(
        b, sizeof b,
        "\n## Verification (SIL)\n\n| check | value |\n|---|---|\n| overshoot 0.2 / 2 / 5 "
        "Nm | %.1f / %.1f / %.1f %% |\n| closed-loop peak | %.2f dB |\n| bandwidth 0.5 / "
        "0.2 / 2 Nm | %.1f / %.1f / %.1f Hz |\n| paper-sine RMS | %.4f Nm |\n| scenarios "
        "faulted | %d %s |\n| Jm, ks +-30 %%: worst 2 Nm overshoot | %.1f %% %s |\n",
        v.overshoot_pct[0], v.overshoot_pct[1], v.overshoot_pct[2], v.peak_db, v.bandwidth_hz[0],
        v.bandwidth_hz[1], v.bandwidth_hz[2], v.paper_rms_nm, v.scenario_faults, v.faulted.c_str(),
        v.robust_overshoot_pct, v.robust_stable ? "" : "(unstable)");
    o << b;
  }
  return o.str();
}

std::string summary_json(const CommissionResult& c) {
  std::ostringstream o;
  const IdentifiedModel& m = c.identify.id.model;
  o << "{\n  \"commissioned\": " << (c.ok() ? "true" : "false") << ",\n  \"problems\": [";
  for (size_t i = 0; i < c.problems.size(); ++i) {
    std::string p = c.problems[i];
    for (char& ch : p)
      if (ch == '"' || ch == '\\') ch = '\'';
    o << (i ? ", " : "") << "\"" << p << "\"";
  }
  o << "],\n  \"model\": {";
  bool first = true;
  for (const Field& f : kFields) {
    const Estimate& e = m.*f.member;
    o << (first ? "" : ",") << "\n    \"" << f.key << "\": {\"value\": " << num(e.value)
      << ", \"sigma\": " << num(e.sigma) << "}";
    first = false;
  }
  o << "\n  }";
  if (c.tune.ok) {
    const Design& d = c.tune.design;
    const Verification& v = c.verification;
    o << ",\n  \"design\": {\"kp\": " << num(d.controller.kp)
      << ", \"ki\": " << num(d.controller.ki)
      << ", \"dob_inertia\": " << num(d.controller.nominal_inertia_kg_m2)
      << ", \"fc_s\": " << num(d.controller.filter_time_constant_s)
      << ", \"phase_margin_deg\": " << num(d.worst.phase_margin_deg)
      << ", \"gain_margin_db\": " << num(d.worst.gain_margin_db)
      << ", \"sensitivity_peak_db\": " << num(d.worst.sensitivity_peak_db)
      << ", \"bandwidth_hz\": " << num(d.nominal.bandwidth_hz) << "}";
    o << ",\n  \"verification\": {\"overshoot_pct\": [" << num(v.overshoot_pct[0]) << ", "
      << num(v.overshoot_pct[1]) << ", " << num(v.overshoot_pct[2])
      << "], \"peak_db\": " << num(v.peak_db) << ", \"bandwidth_hz\": [" << num(v.bandwidth_hz[0])
      << ", " << num(v.bandwidth_hz[1]) << ", " << num(v.bandwidth_hz[2])
      << "], \"paper_rms_nm\": " << num(v.paper_rms_nm)
      << ", \"scenario_faults\": " << v.scenario_faults
      << ", \"robust_overshoot_pct\": " << num(v.robust_overshoot_pct) << "}";
  }
  o << "\n}\n";
  return o.str();
}

std::string write_report(const std::string& dir, const sil::SilConfig& like,
                         const CommissionResult& c) {
  const auto write = [&](const std::string& name, const std::string& text) -> std::string {
    tools::OutputFile f;
    if (!f.open(dir + "/" + name)) return f.error();
    f.write(text);
    if (!f.close()) return f.error();
    return {};
  };
  if (auto e = write("report.md", report_markdown(c)); !e.empty()) return e;
  if (auto e = write("summary.json", summary_json(c)); !e.empty()) return e;
  if (!c.ok()) return {};  // nothing to load: no model.toml, no tuned.toml
  if (auto e = write("model.toml", model_to_toml(c.identify.id.model)); !e.empty()) return e;
  return write("tuned.toml", tuned_to_toml(like, c.identify.id.model, c.tune.design));
}

}  // namespace tjc::commission
