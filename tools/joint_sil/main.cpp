// joint_sil: the joint firmware on a desktop, against a simulated flexible joint.
#include <unistd.h>
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#ifdef TJC_HAVE_SOCKETCAN
#include "can_boards.hpp"
#endif
#include "metrics.hpp"
#include "scenarios.hpp"
#include "sil_config.hpp"
#include "sil_runner.hpp"
#include "tool_common/exit_codes.hpp"
#include "tool_common/files.hpp"
#include "tool_common/numbers.hpp"
#include "tool_common/shipped_files.hpp"
#include "tool_common/spawn.hpp"

namespace {

using tjc::control::Compensation;
using namespace tjc::sil;
namespace tools = tjc::tools;

constexpr const char* kCsvHeader =
    "t,q,q_ref,dq,theta_m,tau,tau_true,tau_ref,tau_m,tau_e,mode,fault,status\n";

void write_csv_row(tjc::tools::OutputFile& out, const Sample& s) {
  out.printf("%.4f,%.7g,%.7g,%.7g,%.9g,%.7g,%.7g,%.7g,%.7g,%.7g,%u,%u,%u\n", s.t_s, s.q_rad,
             s.q_ref_rad, s.dq_rad_s, s.theta_m_rad, s.tau_nm, s.tau_true_nm, s.tau_ref_nm,
             s.tau_m_nm, s.tau_e_nm, s.mode, s.fault, s.status);
}

int output_error(const std::string& message) {
  std::cerr << "joint_sil: " << message << "\n";
  return tjc::tools::kOutput;
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s.precision(9);
  s << v;
  return s.str();
}

std::string with_suffix(const std::string& path, const std::string& suffix) {
  const std::filesystem::path p(path);
  return (p.parent_path() / (p.stem().string() + "-" + suffix + p.extension().string())).string();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{
      "joint_sil: the joint firmware (the same Joint application as on the MCU) running\n"
      "against a simulated flexible joint (paper Eq. 1-3), deterministic and as fast as\n"
      "possible unless --realtime. Exit status: 0 done, 2 usage, 6 no SocketCAN, 8 a\n"
      "configuration that cannot be used, 9 an output that cannot be written, 10 the plot\n"
      "failed (docs/JOINTCTL.md). Scenarios:\n" +
      [] {
        std::string s;
        for (const auto& sc : scenarios()) s += "  " + sc.name + ": " + sc.description + "\n";
        return s;
      }()};
  std::string config_path, scenario_name = "paper", controller = "dob", csv, plot, summary;
  std::string link = "free";
  double duration = 0;
  bool realtime = false, quiet = false;
  int64_t seed = -1;
  cli.add_option("--config", config_path,
                 "TOML configuration (default: the built-in defaults, "
                 "documented in tools/joint_sil/configs/default.toml)");
  std::string plant_path;
  cli.add_option("--plant", plant_path,
                 "TOML of the simulated joint ([plant], [motor_encoder], [link_encoder], "
                 "[torque_sensor], [drive]) apart from what --config tells the firmware "
                 "(default: the joint --config describes)");
  std::vector<std::string> names;
  for (const auto& sc : scenarios()) names.push_back(sc.name);
  cli.add_option("--scenario", scenario_name, "what the joint is asked to do")
      ->check(CLI::IsMember(names))
      ->capture_default_str();
  cli.add_option("--controller", controller,
                 "dob: PI + disturbance observer; friction: PI + friction compensator (the "
                 "paper's baseline); none: PI only; both: dob and friction, one after the other")
      ->check(CLI::IsMember({"dob", "friction", "none", "both"}))
      ->capture_default_str();
  cli.add_option("--duration", duration, "simulated seconds (default: the scenario's)")
      ->check(tjc::tools::finite_range(1e-3, 1e6));
  cli.add_option("--link", link, "free, or locked (contact: the link held at its angle)")
      ->check(CLI::IsMember({"free", "locked"}))
      ->capture_default_str();
  cli.add_option("--csv", csv, "per-tick log; with --controller both, -dob/-friction suffixes");
  cli.add_option("--plot", plot, "PNG: reference vs measured torque and the torque error");
  cli.add_option("--summary-json", summary, "metrics as JSON");
  std::string scalar = "float";
  cli.add_option("--scalar", scalar, "the firmware's control arithmetic: float or fixed (Q16.16)")
      ->check(CLI::IsMember({"float", "fixed"}))
      ->capture_default_str();
  cli.add_flag("--realtime", realtime, "pace the 1 kHz tick on the wall clock, report jitter");
  cli.add_option("--seed", seed, "random seed for sensor noise (overrides the config)")
      ->check(CLI::Range(int64_t{0}, INT64_MAX));
  cli.add_flag("--quiet", quiet, "no progress and no table");
  bool print_config = false;
  cli.add_flag("--print-config", print_config,
               "print the effective configuration (defaults + --config) as TOML and exit");
  std::string can_interface;
  std::vector<int> can_nodes{1};
  bool can_fd = false;
  auto* can_opt = cli.add_option("--can", can_interface,
                                 "run as joint board(s) on this SocketCAN interface, in real "
                                 "time, until --duration or Ctrl-C (host tools: jointctl)");
  cli.add_option("--node", can_nodes, "with --can: node id(s), e.g. --node 1,2,3")
      ->delimiter(',')
      ->check(CLI::Range(1, 63))
      ->needs(can_opt);
  cli.add_flag("--fd", can_fd, "with --can: send the CAN FD layouts")->needs(can_opt);
  std::vector<std::string> param_stores;
  cli.add_option("--param-store", param_stores,
                 "with --can: a file per --node holding that joint's parameter flash; the stored "
                 "parameters are loaded at start and store_parameters writes them (missing file: "
                 "no record, defaults)")
      ->delimiter(',')
      ->needs(can_opt);
  std::vector<std::string> boot_flashes;
  cli.add_option("--boot-flash", boot_flashes,
                 "with --can: a file per --node holding that joint's bootloader flash (application "
                 "slot); the joint then boots through the bootloader and takes jointctl update "
                 "(missing file: erased, no image: the bootloader stays)")
      ->delimiter(',')
      ->needs(can_opt);
  tools::check_stdout_at_exit("joint_sil");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return cli.exit(e) == 0 ? tools::kOk : tools::kUsage;  // --help is 0, usage errors 2
  }

  SilConfig config = default_config();
  if (!config_path.empty()) {
    const auto issues = load_config_file(config_path, &config);
    if (!issues.empty()) {
      for (const auto& i : issues) std::cerr << "error: " << i.to_string() << "\n";
      return tools::kInput;
    }
  }
  if (!plant_path.empty()) {
    const auto issues = load_plant_file(plant_path, &config);
    if (!issues.empty()) {
      for (const auto& i : issues) std::cerr << "error: " << i.to_string() << "\n";
      return tools::kInput;
    }
  }
  // Nothing written may replace what is read.
  std::vector<std::string> inputs = param_stores;
  inputs.insert(inputs.end(), boot_flashes.begin(), boot_flashes.end());
  inputs.push_back(config_path);
  inputs.push_back(plant_path);
  for (const std::string* out : {&csv, &summary, &plot}) {
    if (std::string e = tools::check_not_an_input(*out, inputs, "--csv/--summary-json/--plot");
        !e.empty()) {
      return output_error(e);
    }
  }
  if (seed >= 0) config.seed = static_cast<uint64_t>(seed);
  if (print_config) {
    std::cout << to_toml(config);
    if (config.true_plant) std::cout << "\n# --plant\n" << to_toml(*config.true_plant);
    return tools::kOk;
  }

  if (!can_interface.empty()) {
    if (controller == "both") {
      std::cerr << "error: --can runs one controller per joint: dob, friction or none\n";
      return tools::kUsage;
    }
    const Compensation c = controller == "dob"        ? Compensation::dob
                           : controller == "friction" ? Compensation::friction
                                                      : Compensation::none;
#ifdef TJC_HAVE_SOCKETCAN
    CanBoardsOptions bo;
    bo.interface = can_interface;
    for (const int n : can_nodes) {
      for (const uint8_t seen : bo.nodes) {
        if (seen == n) {
          std::cerr << "error: --node " << n << " given twice\n";
          return tools::kUsage;
        }
      }
      bo.nodes.push_back(static_cast<uint8_t>(n));
    }
    if (!param_stores.empty() && param_stores.size() != can_nodes.size()) {
      std::cerr << "error: --param-store needs one file per --node (" << can_nodes.size()
                << " node(s), " << param_stores.size() << " file(s))\n";
      return tools::kUsage;
    }
    if (!boot_flashes.empty() && boot_flashes.size() != can_nodes.size()) {
      std::cerr << "error: --boot-flash needs one file per --node (" << can_nodes.size()
                << " node(s), " << boot_flashes.size() << " file(s))\n";
      return tools::kUsage;
    }
    bo.param_stores = param_stores;
    bo.boot_flashes = boot_flashes;
    bo.fd = can_fd;
    bo.duration_s = duration;
    bo.quiet = quiet;
    bo.link_locked = link == "locked";
    return run_boards_on_can(config, c, bo);
#else
    (void)c;
    std::cerr << "error: joint_sil was built without SocketCAN support (hal/socketcan)\n";
    return tools::kTransport;
#endif
  }

  const ScenarioInfo scenario = *find_scenario(scenario_name);
  std::vector<Compensation> variants;
  if (controller == "both") {
    variants = {Compensation::dob, Compensation::friction};
  } else {
    variants = {controller == "dob"        ? Compensation::dob
                : controller == "friction" ? Compensation::friction
                                           : Compensation::none};
  }

  RunOptions options;
  options.duration_s = duration;
  options.link_locked = link == "locked";
  options.realtime = realtime;
  options.scalar = scalar == "fixed" ? ControlScalar::fixed_q16 : ControlScalar::float32;
  const bool show_progress = !quiet && (realtime || isatty(STDERR_FILENO));

  // Every output is opened before the first tick, so a bad path fails at once, not after the run.
  tools::OutputFile summary_file;
  if (!summary.empty() && !summary_file.open(summary, inputs)) {
    return output_error(summary_file.error());
  }
  std::vector<std::string> csv_paths;
  for (const Compensation variant : variants) {
    const std::string name = compensation_name(variant);
    std::string path = csv;
    if (path.empty() && !plot.empty()) {
      path = (std::filesystem::temp_directory_path() /
              ("joint_sil-" + std::to_string(getpid()) + "-" + name + ".csv"))
                 .string();
    } else if (!path.empty() && variants.size() > 1) {
      path = with_suffix(path, name);
    }
    csv_paths.push_back(path);
  }
  const auto remove_temporary_csvs = [&] {
    if (!csv.empty()) return;
    for (const auto& p : csv_paths) {
      if (!p.empty()) std::filesystem::remove(p);
    }
  };

  std::vector<std::pair<std::string, Metrics>> results;
  for (size_t v = 0; v < variants.size(); ++v) {
    const Compensation variant = variants[v];
    const std::string name = compensation_name(variant);
    if (show_progress) {
      // On a terminal, one line updated in place; in a log, a line every 10 %.
      const bool tty = isatty(STDERR_FILENO);
      options.progress = [&, tty, last_decile = -1](double f) mutable {
        const int decile = static_cast<int>(f * 10);
        if (!tty && decile == last_decile) return;
        last_decile = decile;
        std::fprintf(stderr,
                     tty ? "\r[joint_sil] %s %s: %3.0f %%" : "[joint_sil] %s %s: %3.0f %%\n",
                     scenario.name.c_str(), name.c_str(), f * 100);
        if (tty && f >= 1.0) std::fprintf(stderr, "\n");
      };
    }
    // The samples are streamed (CSV row, online metrics), never stored: memory does not grow
    // with --duration.
    tools::OutputFile csv_file;
    if (!csv_paths[v].empty()) {
      // The header is written out at once: a full device fails now, not after a long run.
      if (csv_file.open(csv_paths[v], inputs)) {
        csv_file.write(kCsvHeader);
        csv_file.flush();
      }
      if (!csv_file.ok()) {
        remove_temporary_csvs();
        return output_error(csv_file.error());
      }
    }
    // The run's length as the runner counts it (whole ticks): it places the metrics window.
    const double run_s = duration > 0 ? duration : scenario.default_duration_s;
    MetricsAccumulator metrics(
        scenario, config.period_s,
        static_cast<double>(std::llround(run_s / config.period_s)) * config.period_s);
    options.keep_samples = false;
    options.on_sample = [&](const Sample& s) {
      metrics.add(s);
      if (csv_file.is_open()) write_csv_row(csv_file, s);
    };
    const RunResult run = run_scenario(config, scenario, variant, options);
    if (!csv_file.close()) {
      remove_temporary_csvs();
      return output_error(csv_file.error());
    }
    results.emplace_back(name, metrics.finish());
    if (run.realtime.enabled) {
      std::printf("realtime %s: %s; jitter p50 %.1f us, p99 %.1f us, max %.1f us; overruns %llu\n",
                  name.c_str(), run.realtime.sched_message.c_str(), run.realtime.jitter_p50_us,
                  run.realtime.jitter_p99_us, run.realtime.jitter_max_us,
                  static_cast<unsigned long long>(run.realtime.overruns));
    }
  }

  if (!quiet) {
    std::printf("%-30s", ("scenario " + scenario.name).c_str());
    for (const auto& r : results) std::printf("%14s", r.first.c_str());
    std::printf("\n");
    const auto names_only = metric_fields(results.front().second);
    for (size_t i = 0; i < names_only.size(); ++i) {
      std::printf("%-30s", names_only[i].first.c_str());
      for (const auto& r : results) std::printf("%14.6g", metric_fields(r.second)[i].second);
      std::printf("\n");
    }
  }
  if (summary_file.is_open()) {
    std::ostringstream out;
    out << "{\n  \"scenario\": \"" << scenario.name << "\",\n  \"link\": \"" << link
        << "\",\n  \"seed\": " << config.seed << ",\n  \"controllers\": {";
    for (size_t r = 0; r < results.size(); ++r) {
      out << (r ? "," : "") << "\n    \"" << results[r].first << "\": {";
      const auto fields = metric_fields(results[r].second);
      for (size_t i = 0; i < fields.size(); ++i) {
        out << (i ? ", " : "") << "\n      \"" << fields[i].first
            << "\": " << json_number(fields[i].second);
      }
      out << "\n    }";
    }
    out << "\n  }\n}\n";
    summary_file.write(out.str());
    if (!summary_file.close()) {
      remove_temporary_csvs();
      return output_error(summary_file.error());
    }
  }
  if (!plot.empty()) {
    const double run_s = duration > 0 ? duration : scenario.default_duration_s;
    // An argv, no shell: the paths reach the plotter as they are, quotes and $(...) included.
    // -B: plot_sil.py imports plot_common.py, and no bytecode goes beside an installed script.
    std::vector<std::string> plot_argv{"/usr/bin/python3",
                                       "-B",
                                       tools::shipped_plot_script("plot_sil.py", TJC_PLOT_SCRIPT),
                                       "--title",
                                       scenario.name,
                                       "--metrics-from",
                                       std::to_string(metrics_start_s(scenario, run_s)),
                                       "--out",
                                       plot};
    for (size_t i = 0; i < csv_paths.size(); ++i) {
      plot_argv.push_back(results[i].first + "=" + csv_paths[i]);
    }
    const std::string error = tools::run_helper(plot_argv);
    remove_temporary_csvs();
    if (!error.empty()) {
      std::cerr << "joint_sil: plotting " << plot << " failed: " << error << "\n";
      return tools::kHelper;
    }
    if (!quiet) std::printf("plot: %s\n", plot.c_str());
  }
  return tools::kOk;
}
