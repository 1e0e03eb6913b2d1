// hil_bench: bench scenarios (TOML) against the in-process SIL, joint_sil over SocketCAN, or a
// joint on the bench. Exit status (the tools' convention, docs/JOINTCTL.md): 0 every scenario
// passed (or was skipped), 1 a scenario failed, 2 usage, 3 the target did not answer, 6 no
// SocketCAN, 8 an invalid scenario or configuration file, 9 an output that cannot be written,
// 10 a plot failed.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bench_target.hpp"
#include "checks.hpp"
#include "hil_bench_build_info.hpp"
#include "recording_bus.hpp"
#include "report.hpp"
#include "runner.hpp"
#include "scenario.hpp"
#include "sil_config.hpp"
#include "tool_common/exit_codes.hpp"
#include "tool_common/files.hpp"
#include "tool_common/shipped_files.hpp"
#include "tool_common/spawn.hpp"

namespace {

using namespace tjc;
namespace fs = std::filesystem;

int output_error(const std::string& message) {
  std::fprintf(stderr, "hil_bench: %s\n", message.c_str());
  return tools::kOutput;
}

// The SIL configuration for a scenario: --sil-config, or the scenario's own [sil] config (a path
// relative to the scenario file), then --plant over the joint that describes, then its seed.
bool sil_config_for(const bench::Scenario& sc, const std::string& cli_config,
                    const std::string& plant, sil::SilConfig& out) {
  out = sil::default_config();
  std::string path = cli_config;
  if (!sc.sil.config.empty()) path = (fs::path(sc.file).parent_path() / sc.sil.config).string();
  if (!path.empty()) {
    const auto issues = sil::load_config_file(path, &out);
    for (const auto& i : issues) std::fprintf(stderr, "hil_bench: %s\n", i.to_string().c_str());
    if (!issues.empty()) return false;
  }
  if (!plant.empty()) {
    const auto issues = sil::load_plant_file(plant, &out);
    for (const auto& i : issues) std::fprintf(stderr, "hil_bench: %s\n", i.to_string().c_str());
    if (!issues.empty()) return false;
  }
  if (sc.sil.seed) out.seed = *sc.sil.seed;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hil_bench: bench scenarios against the SIL or a joint on a CAN bus"};
  std::string target_name = "sil", iface, junit, report_dir, sil_config, sil_plant, log_path;
  int node = 1;
  bool quiet = false;
  std::vector<std::string> files;
  app.add_option("--target", target_name, "sil: in-process, deterministic; can: over SocketCAN")
      ->check(CLI::IsMember({"sil", "can"}))
      ->capture_default_str();
  app.add_option("--can", iface, "SocketCAN interface for --target can");
  app.add_option("--node", node, "joint node id for --target can")->check(CLI::Range(1, 63));
  app.add_option("--junit", junit, "JUnit XML results");
  app.add_option("--report", report_dir,
                 "folder for report.md, a PNG and CSV per scenario, run.log");
  app.add_option("--log", log_path, "candump log of the whole run (default: REPORT/run.log)");
  app.add_option("--sil-config", sil_config, "joint_sil TOML for --target sil");
  app.add_option("--plant", sil_plant,
                 "joint_sil plant TOML for --target sil: the simulated joint apart from what the "
                 "configuration tells the firmware");
  app.add_flag("-q,--quiet", quiet, "no progress");
  app.add_option("scenarios", files, "scenario files")->required()->check(CLI::ExistingFile);
  tools::check_stdout_at_exit("hil_bench");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? tools::kOk : tools::kUsage;
  }
  if (target_name == "can" && iface.empty()) {
    std::fprintf(stderr, "hil_bench: --target can needs --can IFACE\n");
    return tools::kUsage;
  }
  // No output may replace an input (a scenario or the SIL configuration).
  std::vector<std::string> inputs = files;
  inputs.push_back(sil_config);
  inputs.push_back(sil_plant);
  for (const auto& [option, path] : {std::pair<const char*, const std::string&>{"--junit", junit},
                                     {"--log", log_path},
                                     {"--report", report_dir}}) {
    if (std::string e = tools::check_not_an_input(path, inputs, option); !e.empty()) {
      return output_error(e);
    }
  }
  if (!sil_config.empty()) {  // checked once up front, not after the first scenario ran
    sil::SilConfig probe;
    const auto issues = sil::load_config_file(sil_config, &probe);
    for (const auto& i : issues) std::fprintf(stderr, "hil_bench: %s\n", i.to_string().c_str());
    if (!issues.empty()) return tools::kInput;
  }
  if (!sil_plant.empty()) {
    sil::SilConfig probe = sil::default_config();
    const auto issues = sil::load_plant_file(sil_plant, &probe);
    for (const auto& i : issues) std::fprintf(stderr, "hil_bench: %s\n", i.to_string().c_str());
    if (!issues.empty()) return tools::kInput;
  }

  // Every file is checked before anything runs: a typo in the fifth file should not cost a
  // bench session.
  std::vector<bench::Scenario> scenarios(files.size());
  bool invalid = false;
  for (size_t i = 0; i < files.size(); ++i) {
    for (const auto& issue : bench::load_scenario(files[i], &scenarios[i])) {
      std::fprintf(stderr, "%s\n", issue.to_string().c_str());
      invalid = true;
    }
  }
  if (invalid) return tools::kInput;

  if (!report_dir.empty()) {
    std::error_code ec;
    fs::create_directories(report_dir, ec);
    if (ec) {
      return output_error("--report " + report_dir + ": cannot create the folder: " + ec.message());
    }
    if (log_path.empty()) log_path = (fs::path(report_dir) / "run.log").string();
  }
  // The candump log of the run, written as jointctl --record writes it (sent frames marked T
  // and kept in time order with the kernel-stamped received ones).
  client::FrameLog log;
  const std::string log_iface = target_name == "can" ? iface : "sil0";
  if (!log_path.empty() && !log.open(log_path, log_iface)) return output_error(log.error());
  // Opened (and truncated) before the run: a path that cannot be written fails now, not after.
  tools::OutputFile junit_file;
  if (!junit.empty() && !junit_file.open(junit))
    return output_error("--junit " + junit_file.error());

  // One CAN target for the whole run (the same joint); a fresh SIL joint per scenario.
  bench::RunInfo info;
  info.commit = TJC_GIT_COMMIT;
  info.simulated = target_name == "sil";
  info.target = target_name == "sil" ? "sil (in-process)"
                                     : "can (" + iface + ", node " + std::to_string(node) + ")";
  // The reports, whatever happened: JUnit paths relative to its folder, the report's to its own.
  const auto write_reports = [&](const std::vector<bench::ScenarioResult>& results,
                                 const std::vector<std::string>& plots) -> int {
    if (junit_file.is_open()) {
      bench::RunInfo j = info;
      j.base_dir = fs::path(junit).parent_path().string();
      if (j.base_dir.empty()) j.base_dir = ".";
      junit_file.write(bench::junit_xml(results, j));
      if (!junit_file.close()) return output_error("--junit " + junit_file.error());
    }
    if (!report_dir.empty()) {
      bench::RunInfo m = info;
      m.base_dir = report_dir;
      const std::string e = tools::write_text_file((fs::path(report_dir) / "report.md").string(),
                                                   bench::markdown_report(results, m, plots));
      if (!e.empty()) return output_error(e);
    }
    return tools::kOk;
  };
  // A target that cannot be reached: every scenario an error in the reports (a CI sees failed
  // tests, not a missing file), one line on stderr.
  const auto unreachable = [&](const std::string& why, int status) -> int {
    std::fprintf(stderr, "hil_bench: %s\n", why.c_str());
    std::vector<bench::ScenarioResult> results;
    for (const bench::Scenario& sc : scenarios) {
      bench::ScenarioResult r;
      r.scenario = sc.name;
      r.file = sc.file;
      r.error = "target not reachable: " + why;
      results.push_back(r);
    }
    log.close();
    if (const int rc = write_reports(results, {}); rc != tools::kOk) return rc;
    std::fprintf(stderr, "hil_bench: %zu scenario(s) not run: the target cannot be reached\n",
                 results.size());
    return status;
  };

  std::unique_ptr<bench::Target> can_target;
  if (target_name == "can") {
#ifdef TJC_HAVE_SOCKETCAN
    auto opened = client::SocketCanTransport::open(iface, false);
    if (!opened) return unreachable(opened.error(), tools::kNoAnswer);
    can_target =
        std::make_unique<bench::CanTarget>(std::move(*opened), iface, static_cast<uint8_t>(node));
#else
    return unreachable("built without SocketCAN support (hal/socketcan)", tools::kTransport);
#endif
  }
  // The log's time: the target's clock (kernel time on SocketCAN, the virtual clock in the SIL,
  // offset per scenario so the SIL log stays monotonic).
  uint64_t log_offset_us = 0, log_last_us = 0;

  bench::RunnerOptions options;
  options.on_frame = [&](const hal::CanFrame& f, bool sent) {
    if (log_path.empty()) return;
    hal::CanFrame shifted = f;
    shifted.timestamp_us = f.timestamp_us + log_offset_us;
    log_last_us = std::max(log_last_us, shifted.timestamp_us);
    if (sent) {
      log.sent(shifted, shifted.timestamp_us);
    } else {
      log.received(shifted);
    }
  };
  const bool tty = isatty(STDERR_FILENO) != 0;
  if (!quiet && tty) {
    options.progress = [](const std::string& what) {
      std::fprintf(stderr, "\r\033[K%s", what.c_str());
      std::fflush(stderr);
    };
  }

  std::vector<bench::ScenarioResult> results;
  std::vector<std::string> plots;
  std::vector<std::string> plot_errors;
  // The plots are made at the end, all by one plotter process (starting Python and matplotlib
  // once instead of once per scenario): CSV, PNG, title and events of each.
  std::vector<std::string> plot_argv = {TJC_PYTHON, "-B",  // no bytecode beside the script
                                        tools::shipped_plot_script("plot_run.py", TJC_PLOT_SCRIPT)};
  if (info.simulated) plot_argv.emplace_back("--simulated");
  std::vector<std::pair<size_t, fs::path>> plot_jobs;  // scenario index, PNG
  bool target_silent = false;
  const char* time_unit = info.simulated ? "s simulated" : "s";
  for (size_t i = 0; i < scenarios.size(); ++i) {
    const bench::Scenario& sc = scenarios[i];
    std::unique_ptr<bench::Target> sil_target;
    bench::Target* target = can_target.get();
    if (!target) {
      sil::SilConfig config;
      if (!sil_config_for(sc, sil_config, sil_plant, config)) return tools::kInput;
      sil_target = std::make_unique<bench::SilTarget>(config, sc.sil);
      target = sil_target.get();
      log_offset_us = log_last_us + 1000;
    }
    if (target_name != "sil") info.target = target->describe();
    bench::ScenarioResult result;
    bench::RunRecord record;
    if (sc.needs_sil() && !target->can_inject()) {
      result.scenario = sc.name;
      result.file = sc.file;
      result.skipped = true;
    } else {
      options.seed = i + 1;
      record = bench::run_scenario(sc, *target, options);
      result = bench::evaluate(sc, record);
    }
    if (!result.error.empty()) target_silent = true;
    const char* verdict = !result.error.empty() ? "ERROR"
                          : result.skipped      ? "skip "
                          : result.passed       ? "pass "
                                                : "FAIL ";
    if (!quiet) {
      std::fprintf(stderr, "%s%s %s (%.2f %s)\n", tty ? "\r\033[K" : "", verdict, sc.name.c_str(),
                   result.duration_s, time_unit);
      if (!result.error.empty()) std::fprintf(stderr, "      %s\n", result.error.c_str());
      for (const auto& c : result.checks) {
        if (!c.passed) std::fprintf(stderr, "      %s: %s\n", c.name.c_str(), c.message.c_str());
      }
    }
    plots.emplace_back();
    if (!report_dir.empty() && !record.fast.empty()) {
      const std::string base = bench::slug(sc.name);
      const fs::path csv = fs::path(report_dir) / (base + ".csv");
      if (std::string e = bench::write_samples_csv(csv.string(), record); !e.empty()) {
        return output_error(e);
      }
      const fs::path events = fs::path(report_dir) / (base + ".events.csv");
      if (std::string e = bench::write_events_csv(events.string(), sc, record); !e.empty()) {
        return output_error(e);
      }
      const fs::path png = fs::path(report_dir) / (base + ".png");
      std::error_code ec;
      fs::remove(png, ec);  // made again below: a PNG left from an earlier run is no plot of this
      plot_argv.insert(plot_argv.end(),
                       {"--job", csv.string(), png.string(), sc.name, events.string()});
      plot_jobs.emplace_back(i, png);
    }
    results.push_back(std::move(result));
  }
  if (!log.close()) return output_error(log_path + ": " + log.error());
  if (!plot_jobs.empty()) {
    // An argv, no shell: a scenario name or folder with quotes is passed as it is.
    const std::string e = tools::run_helper(plot_argv, tools::SpawnOptions{.quiet = true});
    for (const auto& [index, png] : plot_jobs) {
      std::error_code ec;
      if (fs::is_regular_file(png, ec)) {
        plots[index] = png.filename().string();
      } else {
        plot_errors.push_back(png.string() + ": " + (e.empty() ? "not written" : e));
      }
    }
  }

  if (const int rc = write_reports(results, plots); rc != tools::kOk) return rc;
  int failed = 0;
  for (const auto& r : results) failed += (!r.skipped && (!r.passed || !r.error.empty())) ? 1 : 0;
  int skipped = 0;
  double total_s = 0;
  for (const auto& r : results) {
    skipped += r.skipped ? 1 : 0;
    total_s += r.duration_s;
  }
  // The one line also -q prints.
  std::fprintf(stderr,
               "hil_bench: %zu scenario(s), %zu passed, %d failed, %d skipped (%.2f %s, %s)\n",
               results.size(), results.size() - static_cast<size_t>(failed + skipped), failed,
               skipped, total_s, time_unit, info.target.c_str());
  if (target_silent) return tools::kNoAnswer;
  if (failed > 0) return tools::kNegative;
  for (const std::string& e : plot_errors) std::fprintf(stderr, "hil_bench: plot %s\n", e.c_str());
  return plot_errors.empty() ? tools::kOk : tools::kHelper;
}
