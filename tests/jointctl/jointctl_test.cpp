// jointctl against simulated joints on the in-process bus (--sil): exit codes and output.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "run_command.hpp"

namespace {

// A file of this test process (ctest runs the tests in parallel, and other builds may too).
std::filesystem::path scratch(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("jointctl_test_" + std::to_string(::getpid()) + "_" + name);
}

using tjc::test::Outcome;

Outcome jointctl(const std::string& args) {
  return tjc::test::run_command(std::string(JOINTCTL) + " " + args);
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(Jointctl, ListFindsEverySimulatedJoint) {
  const Outcome r = jointctl("--sil 3 list");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(count(r.out, "disabled"), 3) << r.out;
  EXPECT_NE(r.out.find("   3  1.0"), std::string::npos) << r.out;
}

TEST(Jointctl, EnableTorqueAndStreamToCsv) {
  const auto csv = scratch("stream.csv");
  const Outcome r = jointctl("--sil 1 mode torque enable torque 2.0 --hold 0.3 stream -d 0.02 -o " +
                             csv.string());
  ASSERT_EQ(r.status, 0) << r.out;
  std::ifstream in(csv);
  std::string header, line, last;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("time_s,node,state,mode,joint_torque_nm", 0), 0u) << header;
  int rows = 0;
  while (std::getline(in, line)) {
    last = line;
    ++rows;
  }
  EXPECT_NEAR(rows, 20, 2) << "1 kHz telemetry for 20 ms";
  EXPECT_NE(last.find(",1,enabled,torque,"), std::string::npos) << last;
  std::filesystem::remove(csv);
}

TEST(Jointctl, ParametersReadWriteAndTheirErrors) {
  Outcome r = jointctl("--sil 1 param pi_kp");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("pi_kp"), std::string::npos);
  EXPECT_NE(r.out.find("Nm/Nm"), std::string::npos);
  r = jointctl("--sil 1 param pi_kp 0.02");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("0.0199999996"), std::string::npos) << r.out;
  r = jointctl("--sil 1 param pi_kp 500");
  EXPECT_EQ(r.status, 2) << "outside the spec's range: a usage error, nothing sent\n" << r.out;
  EXPECT_NE(r.out.find("outside 0..100"), std::string::npos) << r.out;
  r = jointctl("--sil 1 param no_such_thing");
  EXPECT_EQ(r.status, 2) << r.out;
  r = jointctl("--sil 1 enable param pi_kp 0.02");
  EXPECT_EQ(r.status, 4) << "refused while enabled\n" << r.out;
  r = jointctl("--sil 1 param firmware_version 3");
  EXPECT_EQ(r.status, 2) << "read-only\n" << r.out;
  r = jointctl("--sil 1 params");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_GE(count(r.out, "\n"), 40);
}

TEST(Jointctl, ExitStatusSaysWhatWentWrong) {
  EXPECT_EQ(jointctl("--sil 1 --node 5 enable").status, 3) << "no such joint: no answer";
  EXPECT_EQ(jointctl("--sil 1 quick-stop").status, 4) << "quick stop needs an enabled joint";
  EXPECT_EQ(jointctl("--sil 1 torque 1000").status, 2) << "beyond the protocol's range";
  EXPECT_EQ(jointctl("list").status, 2) << "neither --can nor --sil";
  EXPECT_EQ(jointctl("--sil 1 frobnicate").status, 2);
  EXPECT_EQ(jointctl("--sil 1 --can vcan0 list").status, 2) << "one target only";
  const Outcome faults = jointctl("--sil 1 enable stream -d 0.1 -o /dev/null faults");
  EXPECT_EQ(faults.status, 5) << faults.out;
  EXPECT_NE(faults.out.find("command_timeout"), std::string::npos) << faults.out;
  const Outcome healthy = jointctl("--sil 1 faults");
  EXPECT_EQ(healthy.status, 0) << healthy.out;
  EXPECT_EQ(jointctl("--sil 1 enable stream -d 0.1 -o /dev/null clear-faults enable").status, 0);
}

// One candump -L line: "(secs.usecs) iface id#data D".
struct LogLine {
  double time_s = 0;
  std::string iface, frame;
  char direction = '?';
};

std::vector<LogLine> read_log(const std::filesystem::path& path) {
  std::vector<LogLine> lines;
  std::ifstream in(path);
  std::string text;
  while (std::getline(in, text)) {
    LogLine l;
    std::istringstream fields(text);
    std::string time, dir;
    fields >> time >> l.iface >> l.frame >> dir;
    EXPECT_TRUE(time.size() == 19 && time.front() == '(' && time.back() == ')' && time[11] == '.')
        << "not candump's (%010lu.%06lu): " << text;
    EXPECT_TRUE(dir == "R" || dir == "T") << text;
    std::string extra;
    EXPECT_FALSE(fields >> extra) << text;
    l.time_s = std::stod(time.substr(1, time.size() - 2));
    l.direction = dir.empty() ? '?' : dir[0];
    lines.push_back(l);
  }
  return lines;
}

// can_replay's decode of a log (CSV on stdout), and its exit status (0: no error of any kind).
Outcome decode(const std::filesystem::path& log) {
  return tjc::test::run_command(std::string(CAN_REPLAY) + " decode --quiet " + log.string(), false);
}

std::vector<std::string> csv_cells(const std::string& row) {
  std::vector<std::string> cells(1);
  for (const char c : row) {
    if (c == ',') {
      cells.emplace_back();
    } else {
      cells.back().push_back(c);
    }
  }
  return cells;
}

// With CAN FD the telemetry CSV has the FD-only columns filled.
TEST(Jointctl, TelemetryCsvHasTheFdOnlySignalsOnlyWithFd) {
  const auto csv = scratch("telemetry_fd.csv");
  const Outcome r = jointctl("--sil 1 --fd --telemetry " + csv.string() + " record -d 0.02 -o " +
                             scratch("telemetry_fd.log").string());
  ASSERT_EQ(r.status, 0) << r.out;
  std::ifstream in(csv);
  std::string row;
  std::getline(in, row);
  int rows = 0;
  while (std::getline(in, row)) {
    ++rows;
    const std::vector<std::string> cells = csv_cells(row);
    ASSERT_EQ(cells.size(), 10u) << row;
    EXPECT_NE(cells[7], "") << row;
    EXPECT_NE(cells[8], "") << row;
  }
  EXPECT_GT(rows, 10);
}

TEST(Jointctl, RecordWritesEveryFrameSentAndReceivedAsACandumpLog) {
  const auto log = scratch("record.log");
  const auto csv = scratch("record.csv");
  const Outcome r = jointctl("--sil 2 --record " + log.string() + " --telemetry " + csv.string() +
                             " mode torque enable torque 1.5 --hold 0.2 --rate 200 disable");
  ASSERT_EQ(r.status, 0) << r.out;
  const std::vector<LogLine> lines = read_log(log);
  ASSERT_GT(lines.size(), 400u);
  int sent = 0, received = 0, setpoints = 0, fast_rx = 0;
  for (size_t i = 0; i < lines.size(); ++i) {
    EXPECT_EQ(lines[i].iface, "sil");
    if (i > 0) {
      EXPECT_GE(lines[i].time_s, lines[i - 1].time_s) << "line " << i + 1;
    }
    if (lines[i].direction == 'T') {
      ++sent;
      // torque_setpoint to node 1: function 3, id 0x0C1; nothing from jointctl to node 2.
      if (lines[i].frame.rfind("0C1#", 0) == 0) ++setpoints;
      EXPECT_NE(lines[i].frame.substr(0, 3), "0C2") << "jointctl commanded node 1 only";
    } else {
      ++received;
      if (lines[i].frame.rfind("18", 0) == 0) ++fast_rx;  // telemetry_fast: 0x181, 0x182
    }
  }
  // --sil runs on the virtual clock from 0: the whole run is well under 10 s of log time.
  EXPECT_LT(lines.back().time_s, 10.0);
  EXPECT_NEAR(setpoints, 40, 2) << "200/s for 0.2 s";
  EXPECT_GT(sent, setpoints) << "mode, state commands and host heartbeats are sent too";
  // Both joints' telemetry at 1 kHz for the whole run (> 0.2 s), every frame the host read.
  EXPECT_GT(fast_rx, 2 * 200);
  EXPECT_EQ(received + sent, static_cast<int>(lines.size()));

  // The --telemetry CSV saw exactly the telemetry_fast frames the log holds.
  // On classic CAN the FD-only motor torque and DOB estimate are empty cells, never 0.
  std::ifstream in(csv);
  std::string row;
  int rows = -1;  // the header
  while (std::getline(in, row)) {
    if (++rows == 0) continue;
    const std::vector<std::string> cells = csv_cells(row);
    ASSERT_EQ(cells.size(), 10u) << row;
    EXPECT_EQ(cells[7], "") << row;  // motor_torque_nm
    EXPECT_EQ(cells[8], "") << row;  // dob_estimate_nm
  }
  EXPECT_EQ(rows, fast_rx);

  // can_replay reads it without a single error (time order, grammar, every frame decodes) and
  // finds the setpoints with their value.
  const Outcome d = decode(log);
  EXPECT_EQ(d.status, 0) << d.out.substr(0, 2000);
  EXPECT_EQ(count(d.out, ",torque_setpoint,torque_nm,1.5,"), setpoints) << d.out.substr(0, 2000);
  EXPECT_GT(count(d.out, ",enabled\n"), 0) << "the torque hold's telemetry shows the state";
  std::filesystem::remove(log);
  std::filesystem::remove(csv);
}

TEST(Jointctl, RecordSubcommandRecordsOnlyWhileItRuns) {
  const auto log = scratch("record_sub.log");
  const Outcome r = jointctl("--sil 2 list record -d 0.05 -o " + log.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const std::vector<LogLine> lines = read_log(log);
  int fast = 0;
  for (const LogLine& l : lines) {
    EXPECT_EQ(l.direction, 'R') << "record only listens; list's request came before: " << l.frame;
    if (l.frame.rfind("18", 0) == 0) ++fast;
  }
  EXPECT_NEAR(fast, 100, 4) << "2 joints at 1 kHz for 50 ms";
  EXPECT_EQ(decode(log).status, 0);
  std::filesystem::remove(log);

  const Outcome bad = jointctl("--sil 1 --record /nonexistent/dir/x.log list");
  EXPECT_EQ(bad.status, 9) << bad.out;
  EXPECT_NE(bad.out.find("cannot create /nonexistent/dir/x.log"), std::string::npos) << bad.out;
  EXPECT_EQ(jointctl("--sil 1 record -d 0.01").status, 2) << "-o is required";
}

TEST(Jointctl, LatencyReportsTheRoundTrip) {
  const Outcome r = jointctl("--sil 1 latency -c 10");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("10 of 10 answered"), std::string::npos) << r.out;
}

}  // namespace

namespace {

// A setpoint the joint does not apply (41 Nm: above torque_ref_limit_nm, inside the protocol's
// range) is answered with an error_report: jointctl names the refused message and the reason and
// exits 4, never "faulted (none)".
TEST(Jointctl, NamesTheRefusalOfARefusedSetpoint) {
  const Outcome r = jointctl("--sil 1 mode torque enable torque 41 --hold 0.1");
  EXPECT_EQ(r.out.find("(none)"), std::string::npos) << r.out;
  EXPECT_EQ(r.status, 4) << r.out;
  EXPECT_NE(r.out.find("rejected torque_setpoint"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("refused"), std::string::npos) << r.out;
}

// Setpoints too far apart for the command timeout: the fault is named, exit 5.
TEST(Jointctl, NamesTheFaultWhenTheJointFaultsDuringHold) {
  const Outcome r = jointctl("--sil 1 mode torque enable torque 1 --hold 2 --rate 1");
  EXPECT_EQ(r.status, 5) << r.out;
  EXPECT_NE(r.out.find("node 1 faulted (command_timeout)"), std::string::npos) << r.out;
}

// Exit codes of the tools' convention (docs/JOINTCTL.md): 8 input file, 9 output file.
TEST(Jointctl, InputAndOutputFileErrorsHaveTheirOwnExitCodes) {
  EXPECT_EQ(jointctl("--sil 1 --sil-config /dev/zero list").status, 8);
  EXPECT_EQ(jointctl("--sil 1 stream -d 0.05 -o /dev/full").status, 9);
  EXPECT_EQ(jointctl("--sil 1 record -d nan -o /dev/null").status, 2);
}

// --plant: the simulated joint apart from what its firmware is told. One invocation keeps one
// simulated joint through its subcommands: the parameter written first is what the torque step
// after it runs with.
TEST(Jointctl, APlantUnlikeTheFirmwaresModelTripsUntilTheModelIsWritten) {
  const auto plant = scratch("soft.toml");
  {
    std::ofstream f(plant);
    f << "# 30 % softer than the defaults\n[plant]\njoint_stiffness_nm_per_rad = 36.99\n";
  }
  Outcome r =
      jointctl("--sil 1 --plant " + plant.string() + " mode torque enable torque 8 --hold 0.5");
  EXPECT_EQ(r.status, 5) << r.out;
  EXPECT_NE(r.out.find("faulted (deflection_mismatch)"), std::string::npos) << r.out;
  r = jointctl("--sil 1 --plant " + plant.string() +
               " param joint_stiffness_nm_per_rad 36.99 mode torque enable torque 8 --hold 0.5");
  EXPECT_EQ(r.status, 0) << r.out;
  // Without --plant the firmware's defaults are the joint's: no trip.
  EXPECT_EQ(jointctl("--sil 1 mode torque enable torque 8 --hold 0.5").status, 0);
  {
    std::ofstream f(plant);
    f << "[plant]\njoint_stiffness_nm_per_rad = 36.99\n\n[gains.dob]\ntorque_kp = 1\n";
  }
  r = jointctl("--sil 1 --plant " + plant.string() + " list");
  EXPECT_EQ(r.status, 8) << r.out;
  EXPECT_NE(r.out.find(plant.string() + ":4: unknown key 'gains'"), std::string::npos) << r.out;
  EXPECT_EQ(jointctl("--can vcan0 --plant " + plant.string() + " list").status, 2)
      << "--plant needs --sil";
  std::filesystem::remove(plant);
}

// calibrate against a simulated joint whose sensors differ from what its firmware believes.
TEST(Jointctl, CalibrateMeasuresTheOffsetAndTheLinkZeroAndWritesThem) {
  const auto plant = scratch("offset.toml");
  {
    std::ofstream f(plant);
    f << "[torque_sensor]\noffset_nm = 0.5\n[link_encoder]\nzero_offset_rad = 0.1\n";
  }
  const std::string sil = "--sil 1 --plant " + plant.string();
  // Written: the torque at rest then reads 0 (0.5 Nm = 327.7 codes of 50/32768 Nm).
  Outcome r = jointctl(sil + " calibrate --no-store params stream -d 0.1 -o -");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("written (not stored)"), std::string::npos) << r.out;
  const auto at = r.out.find("torque_sensor_offset_code ");
  ASSERT_NE(at, std::string::npos) << r.out;
  EXPECT_NEAR(std::stoi(r.out.substr(at + 26)), 328, 2) << r.out;
  EXPECT_NE(r.out.find("link_zero_offset_rad               0.1"), std::string::npos) << r.out;
  // The joint is left disabled.
  EXPECT_NE(r.out.find(",1,disabled,"), std::string::npos) << r.out;
  // A dry run measures the same and writes nothing.
  r = jointctl(sil + " calibrate --dry-run param torque_sensor_offset_code");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("dry run: nothing written"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("torque_sensor_offset_code          0 code"), std::string::npos) << r.out;
  // Stored only where the joint can: the SIL's cannot, and calibrate says so.
  r = jointctl(sil + " calibrate");
  EXPECT_EQ(r.status, 4) << r.out;
  EXPECT_NE(r.out.find("written but not stored"), std::string::npos) << r.out;
  std::filesystem::remove(plant);
}

TEST(Jointctl, CalibrateRefusesSensorsThatDisagreeAndAnEnabledDrive) {
  const auto plant = scratch("flipped.toml");
  {
    std::ofstream f(plant);
    f << "[link_encoder]\ninverted = true\n";
  }
  const std::string sil = "--sil 1 --plant " + plant.string();
  Outcome r = jointctl(sil + " calibrate --no-store");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("the link encoder runs against the drive's torque: set "
                       "link_encoder_inverted = true; nothing written"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("motor encoder runs"), std::string::npos) << r.out;
  // Told, calibrate agrees, and the pulse's temporary settings are back.
  r = jointctl(sil + " param link_encoder_inverted 1 calibrate --no-store params");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("pi_output_min_nm                   -0.3"), std::string::npos) << r.out;

  r = jointctl("--sil 1 mode torque enable calibrate");
  EXPECT_EQ(r.status, 4) << r.out;
  EXPECT_NE(r.out.find("drive enabled: disable it first"), std::string::npos) << r.out;
  std::filesystem::remove(plant);
}

}  // namespace
