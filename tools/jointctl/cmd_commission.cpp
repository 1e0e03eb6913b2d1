#include "cmd_commission.hpp"

#include <sys/stat.h>

#include <cstdio>

#include "cmd_identify.hpp"
#include "commission/commission.hpp"
#include "commission/report.hpp"
#include "sil_config.hpp"
#include "tool_common/exit_codes.hpp"
#include "tool_common/files.hpp"
#include "tool_common/numbers.hpp"

namespace tjc::jointctl {

namespace {

using commission::CommissionResult;

void print_design(const commission::TuneResult& t) {
  const auto& d = t.design;
  std::printf(
      "design: %s, kp %.4g, ki %.4g 1/s, DOB Jm^ %.4g, fc %.4g s, Q%d%d\n"
      "predicted: bandwidth %.1f Hz, overshoot %.1f %%, phase margin %.1f deg, gain margin "
      "%.1f dB, sensitivity peak %.2f dB (worst over the robust range: PM %.1f, GM %.1f, S %.2f)\n",
      d.controller.dob ? "PI + DOB" : "PI + friction compensator", d.controller.kp, d.controller.ki,
      d.controller.nominal_inertia_kg_m2, d.controller.filter_time_constant_s,
      d.controller.q_shape.order, d.controller.q_shape.numerator_order, d.nominal.bandwidth_hz,
      d.nominal.overshoot_pct, d.nominal.phase_margin_deg, d.nominal.gain_margin_db,
      d.nominal.sensitivity_peak_db, d.worst.phase_margin_deg, d.worst.gain_margin_db,
      d.worst.sensitivity_peak_db);
  if (!t.note.empty()) std::printf("note: %s\n", t.note.c_str());
}

void print_verification(const commission::Verification& v) {
  std::printf(
      "SIL: overshoot %.1f / %.1f / %.1f %% (0.2 / 2 / 5 Nm), peak %.2f dB, bandwidth %.1f / %.1f "
      "/ %.1f Hz (0.5 / 0.2 / 2 Nm), paper-sine RMS %.4f Nm, %d scenarios faulted, Jm/ks +-30 %% "
      "overshoot %.1f %%%s\n",
      v.overshoot_pct[0], v.overshoot_pct[1], v.overshoot_pct[2], v.peak_db, v.bandwidth_hz[0],
      v.bandwidth_hz[1], v.bandwidth_hz[2], v.paper_rms_nm, v.scenario_faults,
      v.robust_overshoot_pct, v.robust_stable ? "" : " (unstable)");
}

bool is_directory(const std::string& p) {
  struct stat st {};
  return stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

int load_sil(const std::string& path, const std::string& plant, sil::SilConfig* c) {
  *c = sil::default_config();
  std::vector<sil::ConfigIssue> issues;
  if (!path.empty()) issues = sil::load_config_file(path, c);
  if (issues.empty() && !plant.empty()) issues = sil::load_plant_file(plant, c);
  for (const auto& i : issues) std::fprintf(stderr, "jointctl: %s\n", i.to_string().c_str());
  return issues.empty() ? tools::kOk : tools::kInput;
}

}  // namespace

void add_commission_commands(CLI::App& app, CommissionArgs& a) {
  a.identify = app.add_subcommand(
      "identify",
      "identify the joint's model: --sil (rest, locked and free multisines), over CAN or "
      "--over-bus (rest and locked: the link in its fixture), or --from-log FILE");
  a.identify->add_option("--report", a.report_dir, "write DIR/model.toml and DIR/report.md")
      ->required();
  a.identify->add_option("--from-log", a.from_log,
                         "fit a candump log of an earlier identify run (its raw-tick stream)");
  a.tune = app.add_subcommand("tune", "design the torque loop from a model TOML");
  a.tune->add_option("--model", a.model_path, "model TOML (identify's model.toml)")->required();
  a.tune->add_option("-o,--output", a.tuned_out, "tuned joint_sil configuration to write");
  a.tune->add_option("--bandwidth", a.bandwidth_hz, "target bandwidth, Hz (default: robust)")
      ->check(tools::finite_range(1.0, 200.0));
  a.tune->add_flag("--dry-run", a.dry_run, "design and check, write nothing");
  a.commission = app.add_subcommand(
      "commission", "calibrate -> identify -> tune -> verify in one run (--sil, CAN, --over-bus)");
  a.commission->add_option("--report", a.report_dir, "output directory (must exist)")->required();
  a.commission->add_option("--bandwidth", a.bandwidth_hz, "target bandwidth, Hz")
      ->check(tools::finite_range(1.0, 200.0));
  a.commission->add_flag("--dry-run", a.dry_run,
                         "run everything, write nothing to the joint (--sil: only report.md)");
  a.commission->add_flag("--coarse", a.coarse, "tune on a ~30x smaller grid (a slow host)");
  a.commission->add_flag("--store", a.store, "over the bus: store the tuned parameters");
  a.identify
      ->add_option("--link", a.link,
                   "over the bus: locked (the fixture on; the default) or free (the fixture "
                   "removed: DIR/free.toml, the gear ratio from the encoders, for --free)")
      ->check(CLI::IsMember({"locked", "free"}));
  for (CLI::App* sub : {a.identify, a.commission}) {
    sub->add_option("--free", a.free_path,
                    "over the bus or --from-log: an earlier `identify --link free` run's "
                    "free.toml (n from the encoders, the sensor's gain from the motor equation)");
    sub->add_flag("--no-plots", a.no_plots, "report.md without its PNG plots");
    sub->add_flag("--over-bus", a.over_bus,
                  "with --sil: through the protocol as over CAN (rest and locked only)");
  }
}

std::optional<int> run_commission_commands(const CommissionArgs& a, int sil,
                                           const std::string& sil_config, const std::string& plant,
                                           int node) {
  const bool identify = a.identify->parsed(), tune = a.tune->parsed(),
             commission = a.commission->parsed();
  if (!identify && !tune && !commission) return std::nullopt;
  if (static_cast<int>(identify) + static_cast<int>(tune) + static_cast<int>(commission) > 1) {
    std::fprintf(stderr, "jointctl: identify, tune and commission each run alone\n");
    return tools::kUsage;
  }
  if ((identify || commission) && !is_directory(a.report_dir)) {
    std::fprintf(stderr, "jointctl: --report %s: not a directory\n", a.report_dir.c_str());
    return tools::kOutput;
  }
  if (identify || commission) {
    // No output replaces an input (a log or configuration kept in the report folder).
    for (const char* name :
         {"report.md", "model.toml", "tuned.toml", "summary.json", "free.toml", "identify_bode.csv",
          "identify_time.csv", "bode.png", "time_fit.png", "residuals.png"}) {
      if (std::string e = tools::check_not_an_input(
              a.report_dir + "/" + name, {a.from_log, sil_config, plant, a.free_path}, "--report");
          !e.empty()) {
        std::fprintf(stderr, "jointctl: %s\n", e.c_str());
        return tools::kOutput;
      }
    }
  }
  if (identify && !a.from_log.empty() && a.link == "free") {
    std::fprintf(stderr,
                 "jointctl: identify: --from-log fits a locked run's log; --link free runs on the "
                 "joint\n");
    return tools::kUsage;
  }
  if (identify && !a.from_log.empty()) {
    return run_identify_from_log(a, static_cast<uint8_t>(node), sil_config);
  }
  // Through the protocol: run in main's subcommand loop on its transport (run_commission_on_bus).
  if ((identify || commission) && (sil == 0 || a.over_bus)) return std::nullopt;
  if ((identify || commission) && (a.link == "free" || !a.free_path.empty())) {
    std::fprintf(stderr,
                 "jointctl: --link free and --free are for the bus (CAN, or --sil with "
                 "--over-bus): --sil runs the free experiment itself\n");
    return tools::kUsage;
  }
  if ((identify || commission) && (sil != 1 || node != 1)) {
    std::fprintf(stderr, "jointctl: commissioning takes one joint: --sil 1 (node 1)\n");
    return tools::kUsage;
  }
  commission::TuneOptions topts;
  topts.bandwidth_hz = a.bandwidth_hz;
  sil::SilConfig truth;
  if (const int rc = load_sil(sil_config, plant, &truth); rc != tools::kOk) return rc;
  // The firmware as configured (--sil-config; the paper's defaults without one), whatever the
  // simulated joint (--plant) is.
  const app::JointConfig firmware = sil::joint_config_for(truth, control::Compensation::dob);

  if (identify) {
    std::fprintf(stderr, "identify: rest, locked and free experiments ...\n");
    CommissionResult c;
    c.identify = commission::identify_on_sil(truth, firmware, commission::scales_of(truth), true);
    c.problems = c.identify.id.problems;
    for (const auto& l : c.identify.log) std::printf("%s\n", l.c_str());
    return write_identification(a, c);
  }

  if (tune) {
    std::string text;
    if (std::string e = tools::read_regular_file(a.model_path, tools::kMaxConfigBytes, &text);
        !e.empty()) {
      std::fprintf(stderr, "jointctl: %s\n", e.c_str());
      return tools::kInput;
    }
    commission::IdentifiedModel m;
    if (std::string e = commission::model_from_toml(text, a.model_path, &m); !e.empty()) {
      std::fprintf(stderr, "jointctl: %s\n", e.c_str());
      return tools::kInput;
    }
    commission::SensorScales scales = commission::scales_of(truth);
    commission::TuneResult t = commission::tune(m, scales, topts);
    if (!t.ok) {
      std::fprintf(stderr, "jointctl: tune: %s; nothing written\n", t.failure.c_str());
      return tools::kNegative;
    }
    // Checked in the SIL on the identified joint: what the model predicts for the design.
    const sil::SilConfig identified = commission::identified_joint(truth, m);
    commission::choose_on_sil(identified, firmware, m, scales, &t);
    print_design(t);
    const app::JointConfig fw = commission::tuned_joint_config(firmware, m, scales, t.design);
    print_verification(commission::verify(identified, fw, {true, false, false}));
    if (a.dry_run || a.tuned_out.empty()) return tools::kOk;
    if (std::string e =
            tools::check_not_an_input(a.tuned_out, {a.model_path, sil_config, plant}, "-o");
        !e.empty()) {
      std::fprintf(stderr, "jointctl: %s\n", e.c_str());
      return tools::kOutput;
    }
    tools::OutputFile out;
    if (!out.open(a.tuned_out)) {
      std::fprintf(stderr, "jointctl: %s\n", out.error().c_str());
      return tools::kOutput;
    }
    out.write(commission::tuned_to_toml(truth, m, t.design));
    if (!out.close()) {
      std::fprintf(stderr, "jointctl: %s\n", out.error().c_str());
      return tools::kOutput;
    }
    return tools::kOk;
  }

  std::fprintf(stderr, "commission: identify, tune, verify ...\n");
  const CommissionResult c = commission::commission_on_sil(truth, firmware, topts, {});
  for (const auto& l : c.identify.log) std::printf("%s\n", l.c_str());
  if (c.tune.ok) {
    print_design(c.tune);
    print_verification(c.verification);
  }
  for (const auto& p : c.problems) std::fprintf(stderr, "jointctl: commission: %s\n", p.c_str());
  if (a.dry_run) {
    CommissionResult report_only = c;
    tools::OutputFile md;
    if (!md.open(a.report_dir + "/report.md")) {
      std::fprintf(stderr, "jointctl: %s\n", md.error().c_str());
      return tools::kOutput;
    }
    md.write(commission::report_markdown(report_only));
    if (!md.close()) return tools::kOutput;
  } else if (std::string e = commission::write_report(a.report_dir, truth, c); !e.empty()) {
    std::fprintf(stderr, "jointctl: %s\n", e.c_str());
    return tools::kOutput;
  } else if (const int rc = add_plots(a, c); rc != tools::kOk) {
    return rc;
  }
  return c.ok() ? tools::kOk : tools::kNegative;
}

}  // namespace tjc::jointctl
