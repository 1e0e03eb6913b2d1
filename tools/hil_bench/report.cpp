#include "report.hpp"

#include "tool_common/files.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "joint_client.hpp"

namespace tjc::bench {

namespace {

std::string xml_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        // XML 1.0 has no place for most control characters.
        if (static_cast<unsigned char>(c) < 0x20 && c != '\n' && c != '\t') {
          out += '?';
        } else {
          out += c;
        }
    }
  }
  return out;
}

std::string md_escape(const std::string& s) {
  std::string out;
  for (const char c : s) {
    if (c == '|') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

std::string slug(const std::string& name) {
  std::string s;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_';
    s += ok ? c : '_';
  }
  return s.empty() ? "scenario" : s;
}

std::string relative_to(const std::string& path, const std::string& base) {
  namespace fs = std::filesystem;
  if (base.empty() || path.empty()) return path;
  std::error_code ec;
  const fs::path a = fs::absolute(path, ec);
  if (ec) return path;
  const fs::path b = fs::absolute(base, ec);
  if (ec) return path;
  const fs::path r = a.lexically_normal().lexically_relative(b.lexically_normal());
  return r.empty() ? path : r.generic_string();
}

namespace {

std::string hex32(uint32_t v) {
  char s[16];
  std::snprintf(s, sizeof s, "0x%08X", static_cast<unsigned>(v));
  return s;
}

// The joint's versions, as the first scenario that reached it saw them.
const ScenarioResult* first_reached(const std::vector<ScenarioResult>& results) {
  for (const ScenarioResult& r : results) {
    if (!r.protocol_version.empty()) return &r;
  }
  return nullptr;
}

}  // namespace

std::string junit_xml(const std::vector<ScenarioResult>& results, const std::string& target) {
  RunInfo info;
  info.target = target;
  return junit_xml(results, info);
}

std::string junit_xml(const std::vector<ScenarioResult>& results, const RunInfo& info) {
  const std::string& target = info.target;
  int failures = 0, errors = 0, skipped = 0;
  double time = 0;
  for (const ScenarioResult& r : results) {
    if (!r.error.empty()) {
      ++errors;
    } else if (r.skipped) {
      ++skipped;
    } else if (!r.passed) {
      ++failures;
    }
    time += r.duration_s;
  }
  std::ostringstream o;
  o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  o << "<testsuites>\n";
  o << "  <testsuite name=\"hil_bench\" tests=\"" << results.size() << "\" failures=\"" << failures
    << "\" errors=\"" << errors << "\" skipped=\"" << skipped << "\" time=\"" << time << "\">\n";
  const auto property = [&](const char* name, const std::string& value) {
    o << "      <property name=\"" << name << "\" value=\"" << xml_escape(value) << "\"/>\n";
  };
  o << "    <properties>\n";
  property("target", target);
  property("commit", info.commit);
  property("time", info.simulated ? "simulated seconds (SIL)" : "seconds");
  if (const ScenarioResult* f = first_reached(results)) {
    property("firmware_version", f->firmware_version);
    property("protocol_version", f->protocol_version);
    property("spec_hash", hex32(f->spec_hash));
  }
  o << "    </properties>\n";
  for (const ScenarioResult& r : results) {
    o << "    <testcase classname=\"hil_bench\" name=\"" << xml_escape(r.scenario) << "\" file=\""
      << xml_escape(relative_to(r.file, info.base_dir)) << "\" time=\"" << r.duration_s << "\">\n";
    if (!r.parameters.empty()) {
      o << "      <properties>\n";
      for (const auto& [name, value] : r.parameters) {
        o << "        <property name=\"" << xml_escape(name) << "\" value=\"" << xml_escape(value)
          << "\"/>\n";
      }
      o << "      </properties>\n";
    }
    if (!r.error.empty()) {
      o << "      <error message=\"" << xml_escape(r.error) << "\"/>\n";
    } else if (r.skipped) {
      o << "      <skipped message=\"needs fault injection: run it with --target sil\"/>\n";
    } else if (!r.passed) {
      std::string first, all;
      for (const CheckResult& c : r.checks) {
        if (c.passed) continue;
        if (first.empty()) first = c.name + ": " + c.message;
        all += c.name + ": " + c.message + "\n";
      }
      o << "      <failure message=\"" << xml_escape(first) << "\">" << xml_escape(all)
        << "</failure>\n";
    }
    std::string out;
    for (const CheckResult& c : r.checks) {
      out += std::string(c.skipped  ? "SKIP "
                         : c.passed ? "PASS "
                                    : "FAIL ") +
             c.name + ": " + c.message + "\n";
    }
    o << "      <system-out>" << xml_escape(out) << "</system-out>\n";
    o << "    </testcase>\n";
  }
  o << "  </testsuite>\n</testsuites>\n";
  return o.str();
}

std::string write_samples_csv(const std::string& path, const RunRecord& r) {
  tools::OutputFile out;
  if (!out.open(path)) return out.error();
  out.write(
      "t_s,torque_nm,torque_cmd_nm,angle_rad,angle_cmd_rad,velocity_rad_s,motor_torque_nm,"
      "dob_nm,state,mode,step\n");
  char line[256];
  const auto num = [](double v) { return std::isnan(v) ? std::string() : std::to_string(v); };
  for (const Sample& s : r.fast) {
    std::snprintf(line, sizeof line, "%.6f,%.6g,%s,%.7g,%s,%.6g,%.6g,%.6g,%u,%u,%d\n", s.t_s,
                  static_cast<double>(s.torque_nm), num(s.torque_cmd_nm).c_str(),
                  static_cast<double>(s.angle_rad), num(s.angle_cmd_rad).c_str(),
                  static_cast<double>(s.velocity_rad_s), static_cast<double>(s.motor_torque_nm),
                  static_cast<double>(s.dob_nm), s.state, s.mode, s.step);
    out.write(line);
  }
  out.close();
  return out.error();
}

std::string write_events_csv(const std::string& path, const Scenario& sc, const RunRecord& r) {
  tools::OutputFile out;
  if (!out.open(path)) return out.error();
  out.write("t_s,kind,label\n");
  const auto row = [&](double t, const char* kind, const std::string& label) {
    char line[64];
    std::snprintf(line, sizeof line, "%.6f,%s,", t, kind);
    std::string text = line;
    for (const char c : label) text += (c == ',' || c == '\n' || c == '"') ? ' ' : c;
    out.write(text + "\n");
  };
  for (size_t i = 0; i < sc.steps.size() && i < r.spans.size(); ++i) {
    const Step& st = sc.steps[i];
    if (!r.spans[i].ran) continue;
    if (st.action == Action::inject) {
      char value[32];
      std::snprintf(value, sizeof value, " %g", st.value);
      row(r.spans[i].start_s, "inject",
          std::string(to_string(st.injection)) + (st.value == 0.0 ? "" : value));
    } else {
      row(r.spans[i].start_s, "step", st.label + " (" + to_string(st.action) + ")");
    }
  }
  uint16_t before = 0;
  for (const auto& [t, bits] : r.fault_reports) {
    const auto fresh = static_cast<uint16_t>(bits & ~before);
    if (fresh != 0) row(t, "fault", client::fault_names(fresh));
    before = bits;
  }
  out.close();
  return out.error();
}

std::string markdown_report(const std::vector<ScenarioResult>& results, const RunInfo& info,
                            const std::vector<std::string>& plots) {
  std::ostringstream o;
  int passed = 0, failed = 0, skipped = 0;
  for (const ScenarioResult& r : results) {
    if (r.skipped) {
      ++skipped;
    } else if (r.passed && r.error.empty()) {
      ++passed;
    } else {
      ++failed;
    }
  }
  const char* unit = info.simulated ? "simulated s" : "s";
  o << "# hil_bench report\n\n";
  o << "Target: " << info.target << ". " << passed << " passed, " << failed << " failed, "
    << skipped << " skipped.\n\n";
  o << "- hil_bench built from commit `" << info.commit << "`\n";
  if (const ScenarioResult* f = first_reached(results)) {
    o << "- joint: firmware version " << f->firmware_version << ", protocol " << f->protocol_version
      << ", spec hash " << hex32(f->spec_hash) << "\n";
  } else {
    o << "- joint: not reached\n";
  }
  o << "- times: " << (info.simulated ? "simulated seconds (the SIL's virtual clock)" : "seconds")
    << "; the candump log of the run: `run.log`\n\n";
  o << "| scenario | result | time (" << unit << ") |\n|---|---|---|\n";
  for (const ScenarioResult& r : results) {
    const char* verdict = !r.error.empty() ? "ERROR"
                          : r.skipped      ? "skipped"
                          : r.passed       ? "pass"
                                           : "FAIL";
    o << "| " << md_escape(r.scenario) << " | " << verdict << " | " << r.duration_s << " |\n";
  }
  for (size_t i = 0; i < results.size(); ++i) {
    const ScenarioResult& r = results[i];
    o << "\n## " << r.scenario << "\n\n`" << relative_to(r.file, info.base_dir) << "`\n\n";
    if (!r.error.empty()) {
      o << "Error: " << r.error << "\n";
      continue;
    }
    if (r.skipped) {
      o << "Skipped: needs fault injection (run with `--target sil`).\n";
      continue;
    }
    o << "| check | result | measured |\n|---|---|---|\n";
    for (const CheckResult& c : r.checks) {
      o << "| " << md_escape(c.name) << " | "
        << (c.skipped  ? "skip"
            : c.passed ? "pass"
                       : "FAIL")
        << " | " << md_escape(c.message) << " |\n";
    }
    if (i < plots.size() && !plots[i].empty())
      o << "\n![" << r.scenario << "](" << plots[i] << ")\n";
    if (!r.parameters.empty()) {
      o << "\n<details><summary>Parameters the joint ran with (" << r.parameters.size()
        << ")</summary>\n\n| parameter | value |\n|---|---|\n";
      for (const auto& [name, value] : r.parameters) {
        o << "| " << md_escape(name) << " | " << md_escape(value) << " |\n";
      }
      o << "\n</details>\n";
    }
  }
  return o.str();
}

}  // namespace tjc::bench
