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
#include "recording_bus.hpp"
#include "report.hpp"
#include "runner.hpp"
#include "scenario.hpp"
#include "sil_config.hpp"
#include "tool_common/exit_codes.hpp"
#include "tool_common/files.hpp"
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
  jointctl::FrameLog log;
  const std::string log_iface = target_name == "can" ? iface : "sil0";
  if (!log_path.empty() && !log.open(log_path, log_iface)) return output_error(log.error());
  // Opened (and truncated) before the run: a path that cannot be written fails now, not after.
  tools::OutputFile junit_file;
  if (!junit.empty() && !junit_file.open(junit))
    return output_error("--junit " + junit_file.error());

  // One CAN target for the whole run (the same joint); a fresh SIL joint per scenario.
  std::unique_ptr<bench::Target> can_target;
  if (target_name == "can") {
#ifdef TJC_HAVE_SOCKETCAN
    auto opened = jointctl::SocketCanTransport::open(iface, false);
    if (!opened) {
      std::fprintf(stderr, "hil_bench: %s\n", opened.error().c_str());
      return tools::kNoAnswer;
    }
    can_target =
        std::make_unique<bench::CanTarget>(std::move(*opened), iface, static_cast<uint8_t>(node));
#else
    std::fprintf(stderr, "hil_bench: built without SocketCAN support (hal/socketcan)\n");
    return tools::kTransport;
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
  std::string target_description;
  bool target_silent = false;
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
    target_description = target_name == "sil" ? "sil (in-process)" : target->describe();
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
      std::fprintf(stderr, "%s%s %s (%.2f s)\n", tty ? "\r\033[K" : "", verdict, sc.name.c_str(),
                   result.duration_s);
      if (!result.error.empty()) std::fprintf(stderr, "      %s\n", result.error.c_str());
      for (const auto& c : result.checks) {
        if (!c.passed) std::fprintf(stderr, "      %s: %s\n", c.name.c_str(), c.message.c_str());
      }
    }
    std::string plot;
    if (!report_dir.empty() && !record.fast.empty()) {
      const std::string base = bench::slug(sc.name);
      const fs::path csv = fs::path(report_dir) / (base + ".csv");
      if (std::string e = bench::write_samples_csv(csv.string(), record); !e.empty()) {
        return output_error(e);
      }
      const fs::path png = fs::path(report_dir) / (base + ".png");
      // An argv, no shell: a scenario name or folder with quotes is passed as it is.
      const std::string e = tools::run_helper(
          {TJC_PYTHON, TJC_PLOT_SCRIPT, csv.string(), png.string(), "--title", sc.name},
          tools::SpawnOptions{.quiet = true});
      if (e.empty()) {
        plot = base + ".png";
      } else {
        plot_errors.push_back(png.string() + ": " + e);
      }
    }
    plots.push_back(plot);
    results.push_back(std::move(result));
  }
  if (!log.close()) return output_error(log_path + ": " + log.error());

  if (junit_file.is_open()) {
    junit_file.write(bench::junit_xml(results, target_description));
    if (!junit_file.close()) return output_error("--junit " + junit_file.error());
  }
  if (!report_dir.empty()) {
    const std::string e =
        tools::write_text_file((fs::path(report_dir) / "report.md").string(),
                               bench::markdown_report(results, target_description, plots));
    if (!e.empty()) return output_error(e);
  }
  int failed = 0;
  for (const auto& r : results) failed += (!r.skipped && (!r.passed || !r.error.empty())) ? 1 : 0;
  if (!quiet) {
    std::fprintf(stderr, "%zu scenario(s), %d failed\n", results.size(), failed);
  }
  if (target_silent) return tools::kNoAnswer;
  if (failed > 0) return tools::kNegative;
  for (const std::string& e : plot_errors) std::fprintf(stderr, "hil_bench: plot %s\n", e.c_str());
  return plot_errors.empty() ? tools::kOk : tools::kHelper;
}
