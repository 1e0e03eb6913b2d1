#include "report.hpp"

#include "tool_common/files.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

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

std::string junit_xml(const std::vector<ScenarioResult>& results, const std::string& target) {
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
  o << "    <properties><property name=\"target\" value=\"" << xml_escape(target)
    << "\"/></properties>\n";
  for (const ScenarioResult& r : results) {
    o << "    <testcase classname=\"hil_bench\" name=\"" << xml_escape(r.scenario) << "\" file=\""
      << xml_escape(r.file) << "\" time=\"" << r.duration_s << "\">\n";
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

std::string markdown_report(const std::vector<ScenarioResult>& results, const std::string& target,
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
  o << "# hil_bench report\n\n";
  o << "Target: " << target << ". " << passed << " passed, " << failed << " failed, " << skipped
    << " skipped.\n\n";
  o << "| scenario | result | time (s) |\n|---|---|---|\n";
  for (const ScenarioResult& r : results) {
    const char* verdict = !r.error.empty() ? "ERROR"
                          : r.skipped      ? "skipped"
                          : r.passed       ? "pass"
                                           : "FAIL";
    o << "| " << md_escape(r.scenario) << " | " << verdict << " | " << r.duration_s << " |\n";
  }
  for (size_t i = 0; i < results.size(); ++i) {
    const ScenarioResult& r = results[i];
    o << "\n## " << r.scenario << "\n\n`" << r.file << "`\n\n";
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
  }
  return o.str();
}

}  // namespace tjc::bench
