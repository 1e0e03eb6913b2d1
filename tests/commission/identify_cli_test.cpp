// jointctl identify / commission through the protocol (--sil --over-bus: the flow that runs over
// CAN, on the in-process bus) and identify --from-log: the real binary, its files and its exit
// status. The VM test (tests/commission/vm_commission.sh) runs the same flow over vcan.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "run_command.hpp"

namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("identify_cli_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p;
}

fs::path dir(const std::string& name) {
  const fs::path p = scratch(name);
  fs::create_directories(p);
  return p;
}

fs::path write(const std::string& name, const std::string& text) {
  const fs::path p = scratch(name);
  std::ofstream(p) << text;
  return p;
}

using tjc::test::Outcome;

Outcome jointctl(const std::string& args) {
  return tjc::test::run_command(std::string(JOINTCTL) + " " + args);
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// model.toml's values by key ("gear_ratio" -> 99.7).
std::map<std::string, double> model_values(const fs::path& p) {
  std::map<std::string, double> v;
  std::ifstream in(p);
  std::string line, key;
  while (std::getline(in, line)) {
    if (line.rfind("[model.", 0) == 0) key = line.substr(7, line.size() - 8);
    if (line.rfind("value = ", 0) == 0) v[key] = std::stod(line.substr(8));
  }
  return v;
}

// The parameters a file carries, as `params --format toml` prints them (the part from the first
// table on: jointctl's own lines come before).
std::string params_part(const std::string& out) {
  const size_t at = out.find("\n[board]");
  return at == std::string::npos ? std::string() : out.substr(at);
}

bool is_png(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  char magic[8] = {};
  in.read(magic, 8);
  return in && std::string(magic + 1, 3) == "PNG" && fs::file_size(p) > 2000;
}

// A joint unlike the paper's, its link in the fixture, a sensor offset.
const char* kLockedJoint =
    "[plant]\nlink_locked = true\ngear_ratio = 80\nmotor_inertia_kg_m2 = 4.33e-6\n"
    "joint_stiffness_nm_per_rad = 37.0\n[torque_sensor]\noffset_nm = 0.4\n";

// What a fresh joint carries (the same for every --sil 1 run: the firmware's defaults).
const std::string& fresh_params() {
  static const std::string p = params_part(jointctl("--sil 1 params --format toml").out);
  return p;
}

TEST(IdentifyOverBus, FitsALockedJointAndRestoresItsParameters) {
  const fs::path plant = write("locked.toml", kLockedJoint);
  const fs::path report = dir("report");
  const fs::path log = scratch("id.log");
  const Outcome r =
      jointctl("--sil 1 --plant " + plant.string() + " --record " + log.string() +
               " identify --over-bus --report " + report.string() + " params --format toml");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("the joint is left disabled, its parameters as before (read back)"),
            std::string::npos)
      << r.out;
  // Left as found: the identification controller and the raw stream were temporary.
  ASSERT_FALSE(fresh_params().empty());
  EXPECT_EQ(params_part(r.out), fresh_params());
  const auto m = model_values(report / "model.toml");
  // The locked record alone: n from the motor equation with the sensor gain taken as 1.
  EXPECT_NEAR(m.at("gear_ratio") / 80, 1, 0.03);
  EXPECT_NEAR(m.at("motor_inertia_kg_m2") / 4.33e-6, 1, 0.03);
  EXPECT_NEAR(m.at("joint_stiffness_nm_per_rad") / 37.0, 1, 0.05);
  EXPECT_NEAR(m.at("torque_offset_nm"), 0.4, 0.02);
  EXPECT_NEAR(m.at("delay_s"), 1.5e-3, 0.1e-3);
  // The report links its plots, relative to itself, and they are PNGs.
  const std::string md = read(report / "report.md");
  for (const char* png : {"bode.png", "time_fit.png", "residuals.png"}) {
    EXPECT_NE(md.find(std::string("](") + png + ")"), std::string::npos) << png;
    EXPECT_TRUE(is_png(report / png)) << png;
  }

  // The same record read back from jointctl's log: the same fit (the live run fits its whole
  // record the way --from-log fits the log).
  const fs::path offline = dir("offline");
  Outcome o =
      jointctl("identify --from-log " + log.string() + " --no-plots --report " + offline.string());
  ASSERT_EQ(o.status, 0) << o.out;
  EXPECT_NE(o.out.find("0 lines rejected"), std::string::npos) << o.out;
  const auto mo = model_values(offline / "model.toml");
  for (const auto& [key, value] : m) {
    EXPECT_NEAR(mo.at(key), value, 1e-7 * std::fabs(value)) << key;
  }
  EXPECT_FALSE(fs::exists(offline / "bode.png"));

  // A corrupt line and a lost tick: the line is rejected with its number, the tick filled, the
  // fit still made.
  std::ifstream in(log);
  std::string text, line;
  bool dropped = false;
  for (int n = 1; std::getline(in, line); ++n) {
    if (n == 4000) text += "(0000000000.983011) sil 281#zz R\n";
    // One raw_tick_torque (0x2C1): half a tick lost.
    if (n >= 8000 && !dropped && line.find(" 2C1#") != std::string::npos) {
      dropped = true;
      continue;
    }
    text += line + "\n";
  }
  const fs::path bad = write("bad.log", text);
  const fs::path again = dir("again");
  o = jointctl("identify --from-log " + bad.string() + " --no-plots --report " + again.string());
  EXPECT_EQ(o.status, 0) << o.out;
  EXPECT_NE(o.out.find("bad.log:4000:"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("1 lines rejected"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("(1 lost and interpolated)"), std::string::npos) << o.out;
  EXPECT_TRUE(fs::exists(again / "model.toml"));
  fs::remove_all(report);
  fs::remove_all(offline);
  fs::remove_all(again);
  fs::remove(log);
  fs::remove(bad);
}

// What cannot be fitted says why, writes no model and leaves the joint as it was, disabled.
TEST(IdentifyOverBus, RefusesWhatCannotBeFitted) {
  struct Case {
    const char* name;
    const char* plant;
    const char* why;
  };
  for (const Case& c : {
           Case{"free", "[plant]\nlink_locked = false\n", "it is not locked (fixture?)"},
           Case{"saturated", "[plant]\nlink_locked = true\n[drive]\nmax_torque_nm = 0.004\n",
                "the drive saturated"},
           Case{"noisy", "[plant]\nlink_locked = true\n[torque_sensor]\nnoise_std_nm = 0.6\n",
                "noisy"},
       }) {
    const fs::path plant = write(std::string(c.name) + ".toml", c.plant);
    const fs::path report = dir(std::string(c.name) + "_report");
    const Outcome r = jointctl("--sil 1 --plant " + plant.string() +
                               " identify --over-bus --no-plots --report " + report.string());
    EXPECT_EQ(r.status, 1) << c.name << "\n" << r.out;
    EXPECT_NE(r.out.find(c.why), std::string::npos) << c.name << "\n" << r.out;
    EXPECT_NE(r.out.find("nothing written but report.md"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(report / "model.toml")) << c.name;
    EXPECT_TRUE(fs::exists(report / "report.md")) << c.name;
    // Left as found, read back: the drive off (in fault for the noisy sensor, which trips the
    // firmware's noise check), the parameters as before.
    EXPECT_NE(r.out.find(", its parameters as before (read back)"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("the joint is left enabled"), std::string::npos) << r.out;
    // The aborted free-link run leaves the link swinging: restored only at rest, no fault after.
    if (std::string(c.name) == "free") {
      EXPECT_NE(r.out.find("the joint is left disabled"), std::string::npos) << r.out;
    }
    fs::remove_all(report);
    fs::remove(plant);
  }
}

// Without Coulomb friction the linear model the report plots is the joint: the measured response
// at every line within 5 % of it (with the paper's friction: 38 % at 3 Hz), and the fitted Coulomb
// friction, near zero of either sign, is taken as zero instead of refused.
TEST(IdentifyOverBus, AFrictionlessJointIsTheLinearModel) {
  const fs::path plant =
      write("nofric.toml",
            "[plant]\nlink_locked = true\n[plant.friction]\ncoulomb_nm = 0\nstribeck_nm = 0\n");
  const fs::path report = dir("nofric_report");
  const Outcome r = jointctl("--sil 1 --plant " + plant.string() +
                             " identify --over-bus --report " + report.string());
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_LT(model_values(report / "model.toml").at("coulomb_nm"), 2e-4);
  std::ifstream bode(report / "identify_bode.csv");
  std::string line;
  std::getline(bode, line);
  int lines = 0;
  while (std::getline(bode, line)) {
    ++lines;
    EXPECT_LT(std::stod(line.substr(line.rfind(',') + 1)), 5.0) << line;
  }
  EXPECT_GE(lines, 25);
  fs::remove_all(report);
  fs::remove(plant);
}

// CAN FD: the whole tick in one raw_tick frame.
TEST(IdentifyOverBus, FitsOverCanFdToo) {
  const fs::path plant = write("fd.toml", kLockedJoint);
  const fs::path report = dir("fd_report");
  const Outcome r = jointctl("--sil 1 --fd --plant " + plant.string() +
                             " identify --over-bus --no-plots --report " + report.string());
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NEAR(model_values(report / "model.toml").at("gear_ratio") / 80, 1, 0.03);
  fs::remove_all(report);
  fs::remove(plant);
}

TEST(IdentifyOverBus, RefusesAJointWithItsDriveEnabled) {
  const fs::path plant = write("enabled.toml", "[plant]\nlink_locked = true\n");
  const fs::path report = dir("enabled_report");
  const Outcome r = jointctl("--sil 1 --plant " + plant.string() +
                             " mode torque enable identify --over-bus --report " + report.string());
  EXPECT_EQ(r.status, 4) << r.out;
  EXPECT_NE(r.out.find("drive enabled: disable it first"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::is_empty(report));
  fs::remove_all(report);
  fs::remove(plant);
}

// The free-link experiment over the bus, its own run (the fixture removed), then the locked run
// with its free.toml: the gear ratio from the encoders and the sensor's 4 % gain error from the
// motor equation. Without it, n and ks absorb the gain (n 3.3 %, ks 7 % off here).
TEST(IdentifyOverBus, TakesTheGearRatioFromAFreeLinkRun) {
  const std::string joint =
      "gear_ratio = 80\nmotor_inertia_kg_m2 = 4.33e-6\njoint_stiffness_nm_per_rad = 37.0\n"
      "[torque_sensor]\noffset_nm = 0.4\ngain_error = 0.04\n";
  const fs::path free_plant = write("free.toml", "[plant]\nlink_locked = false\n" + joint);
  const fs::path locked_plant = write("locked2.toml", "[plant]\nlink_locked = true\n" + joint);
  const fs::path free_dir = dir("free_run");
  Outcome r = jointctl("--sil 1 --plant " + free_plant.string() +
                       " identify --over-bus --link free --report " + free_dir.string() +
                       " params --format toml");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("free multisine 2-20 Hz, peak 0.80 Nm"), std::string::npos) << r.out;
  EXPECT_EQ(params_part(r.out), fresh_params());
  EXPECT_TRUE(fs::exists(free_dir / "free.toml"));
  EXPECT_FALSE(fs::exists(free_dir / "model.toml"));

  const fs::path with = dir("with_free"), without = dir("without_free");
  const fs::path log = scratch("locked2.log");
  r = jointctl("--sil 1 --plant " + locked_plant.string() + " --record " + log.string() +
               " identify --over-bus --no-plots --free " + (free_dir / "free.toml").string() +
               " --report " + with.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto m = model_values(with / "model.toml");
  EXPECT_NEAR(m.at("gear_ratio") / 80, 1, 0.005);
  EXPECT_NEAR(m.at("torque_gain"), 1.04, 0.01);
  EXPECT_NEAR(m.at("joint_stiffness_nm_per_rad") / 37, 1, 0.02);
  EXPECT_NE(read(with / "model.toml").find("gear_ratio_from_encoders = true"), std::string::npos);
  r = jointctl("--sil 1 --plant " + locked_plant.string() +
               " identify --over-bus --no-plots --report " + without.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto g1 = model_values(without / "model.toml");
  EXPECT_NEAR(g1.at("gear_ratio") / 80, 1.04, 0.01);
  EXPECT_EQ(g1.at("torque_gain"), 1.0);
  // The log of the locked run with the same free.toml: the same model.
  const fs::path offline = dir("free_offline");
  r = jointctl("identify --from-log " + log.string() + " --no-plots --free " +
               (free_dir / "free.toml").string() + " --report " + offline.string());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto mo = model_values(offline / "model.toml");
  for (const auto& [key, value] : m) EXPECT_NEAR(mo.at(key), value, 1e-7 * std::fabs(value)) << key;

  // Another joint's free.toml (ks 52.8, not 37) is refused, nothing but report.md written.
  const fs::path other = write("other.toml", "[plant]\nlink_locked = true\ngear_ratio = 80\n");
  const fs::path mixed = dir("mixed");
  r = jointctl("--sil 1 --plant " + other.string() + " identify --over-bus --no-plots --free " +
               (free_dir / "free.toml").string() + " --report " + mixed.string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("are they of one joint?"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(mixed / "model.toml"));
  for (const fs::path& p : {free_dir, with, without, offline, mixed}) fs::remove_all(p);
  for (const fs::path& p : {free_plant, locked_plant, log, other}) fs::remove(p);
}

// The free run's abort rules: a light link leaves the speed limit, then the window; the amplitude
// is halved until it stays inside (each attempt from rest). A link in its fixture is refused,
// and neither run leaves the joint other than it was.
TEST(IdentifyOverBus, FreeRunKeepsTheLinkInItsBoundsAndRefusesALockedOne) {
  const fs::path light = write("light.toml",
                               "[plant]\nlink_locked = false\nlink_inertia_kg_m2 = 0.0002\n"
                               "link_mass_kg = 0.01\n");
  const fs::path report = dir("light_report");
  Outcome r =
      jointctl("--sil 1 --plant " + light.string() + " identify --over-bus --link free --report " +
               report.string() + " faults params --format toml");
  ASSERT_EQ(r.status, 0) << r.out;
  const size_t speed = r.out.find("peak 0.80 Nm, ");
  const size_t window = r.out.find("peak 0.40 Nm, ");
  ASSERT_NE(speed, std::string::npos) << r.out;
  ASSERT_NE(window, std::string::npos) << r.out;
  EXPECT_NE(r.out.find("the link exceeded 3 rad/s", speed), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("the link left its window (+-0.5 rad)", window), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("peak 0.20 Nm, 4051 ticks enabled: fitted"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("node 1: disabled, faults: none"), std::string::npos) << r.out;
  EXPECT_EQ(params_part(r.out), fresh_params());
  fs::remove_all(report);

  const fs::path locked = write("fixture.toml", "[plant]\nlink_locked = true\n");
  const fs::path refused = dir("fixture_report");
  r = jointctl("--sil 1 --plant " + locked.string() + " identify --over-bus --link free --report " +
               refused.string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("is it locked?"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("its parameters as before (read back)"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::is_empty(refused));
  // In-process, --sil runs the free experiment itself.
  r = jointctl("--sil 1 identify --link free --report " + refused.string());
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("are for the bus"), std::string::npos) << r.out;
  fs::remove_all(refused);
  fs::remove(light);
  fs::remove(locked);
}

TEST(IdentifyFromLog, SaysWhatALogLacks) {
  // A log without the raw stream (telemetry only).
  const fs::path log = scratch("telemetry.log");
  ASSERT_EQ(jointctl("--sil 1 record -d 0.2 -o " + log.string()).status, 0);
  const fs::path report = dir("lacks");
  Outcome r = jointctl("identify --from-log " + log.string() + " --report " + report.string());
  EXPECT_EQ(r.status, 8) << r.out;
  EXPECT_NE(r.out.find("has no raw ticks of node 1"), std::string::npos) << r.out;
  r = jointctl("identify --from-log " + scratch("missing.log").string() + " --report " +
               report.string());
  EXPECT_EQ(r.status, 8) << r.out;
  fs::remove(log);
  fs::remove_all(report);
}

// commission through the protocol: identify, tune on the identified model, the tuned
// parameters written to the joint (--dry-run: none).
TEST(CommissionOverBus, WritesTheTunedParametersUnlessDryRun) {
  const fs::path plant = write("commission.toml", kLockedJoint);
  const fs::path report = dir("commission");
  Outcome r = jointctl("--sil 1 --plant " + plant.string() +
                       " commission --over-bus --coarse --dry-run --no-plots --report " +
                       report.string() + " params --format toml");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("dry run: nothing written to the joint"), std::string::npos) << r.out;
  EXPECT_EQ(params_part(r.out), fresh_params());
  for (const char* f : {"model.toml", "tuned.toml", "report.md", "summary.json"}) {
    EXPECT_TRUE(fs::exists(report / f)) << f;
  }
  r = jointctl("--sil 1 --plant " + plant.string() +
               " commission --over-bus --coarse --no-plots --report " + report.string() +
               " faults params --format toml");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("parameters written"), std::string::npos) << r.out;
  // calibrate ran first, the link in the fixture (its encoder not judged), and did not store.
  const size_t cal = r.out.find(
      "directions: motor encoder and torque sensor agree with the drive "
      "(the link is locked");
  ASSERT_NE(cal, std::string::npos) << r.out;
  EXPECT_LT(cal, r.out.find("locked multisine 3-100 Hz")) << r.out;
  EXPECT_NE(r.out.find("calibrate: written (not stored)"), std::string::npos) << r.out;
  // Kept only after a locked step on the joint with them: within 30 % (the SIL's joint: ~8 %).
  const size_t os = r.out.find("on the joint: 2 Nm locked step, overshoot ");
  ASSERT_NE(os, std::string::npos) << r.out;
  EXPECT_LT(std::stod(r.out.substr(os + 42)), 30.0) << r.out;
  EXPECT_NE(r.out.find("node 1: disabled"), std::string::npos) << r.out;
  const std::string after = params_part(r.out);
  EXPECT_NE(after, fresh_params());
  // The fault model follows the identified joint (n = 80, not the paper's 100).
  const size_t at = after.find("gear_ratio = ");
  ASSERT_NE(at, std::string::npos) << after;
  EXPECT_NEAR(std::stod(after.substr(at + 13)), 80, 2.5) << after;
  fs::remove_all(report);
  fs::remove(plant);
}

// The rollback: a joint on which the tuned set fails its 2 Nm locked step gets its previous
// parameters back. A load grabs the motor (0.2 Nm, a step at 8.5 s of the joint's time: after the
// identification, which ends at ~8.1 s, and within the step check, 8.15-9.05 s): the tuned DOB's
// bound trips. The parameters read back after the rollback are a fresh joint's but for the
// offset calibrate wrote (calibrate is its own step and stays).
TEST(CommissionOverBus, RestoresThePreviousParametersWhenTheStepFails) {
  const fs::path plant =
      write("grab.toml",
            std::string(kLockedJoint) + "[plant.disturbance]\nstep_nm = 0.2\nstep_time_s = 8.5\n");
  const fs::path report = dir("grab_report");
  const Outcome r =
      jointctl("--sil 1 --plant " + plant.string() +
               " commission --over-bus --coarse --no-plots --report " + report.string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("the tuned parameters fail on the joint (the joint faulted (dob_bound))"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("tuned parameters rolled back; read back, 0 differ from before"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("parameters written"), std::string::npos) << r.out;
  const size_t code = r.out.find("offset code 0 -> ");
  ASSERT_NE(code, std::string::npos) << r.out;
  const int calibrated = std::stoi(r.out.substr(code + 17));
  EXPECT_NEAR(calibrated * 50.0 / 32768, 0.4, 0.02);
  std::string expected = fresh_params();
  const std::string key = "torque_sensor_offset_code = ";
  const size_t at = expected.find(key + "0 ");
  ASSERT_NE(at, std::string::npos) << expected;
  expected.replace(at + key.size(), 1, std::to_string(calibrated));
  EXPECT_EQ(params_part(r.out), expected);
  fs::remove_all(report);
  fs::remove(plant);
}

// commission's calibrate step refuses a torque sensor that reads against the drive: nothing is
// identified, nothing written.
TEST(CommissionOverBus, StopsAtCalibrateWhenTheSensorsDisagree) {
  const fs::path plant = write("inverted.toml", std::string(kLockedJoint) + "inverted = true\n");
  const fs::path report = dir("inverted_report");
  const Outcome r = jointctl("--sil 1 --plant " + plant.string() +
                             " commission --over-bus --coarse --no-plots --report " +
                             report.string() + " params --format toml");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("the torque sensor runs against the drive's torque: set "
                       "torque_sensor_inverted = true"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("calibrate failed; nothing identified"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("locked multisine 3-100 Hz"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("directions disagree"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::is_empty(report));
  fs::remove_all(report);
  fs::remove(plant);
}

// calibrate's pulse leaves the free link swinging; the joint must still be disabled and free of
// faults a second later (the parameters are restored with the link at rest: a spring-model zero
// taken while it swings tripped the drift rule's deflection_mismatch after 0.5 s).
TEST(Calibrate, LeavesTheJointDisabledWithoutAFault) {
  const Outcome r = jointctl("--sil 1 calibrate --no-store stream -d 1 -o /dev/null faults");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("node 1: disabled, faults: none"), std::string::npos) << r.out;
}

}  // namespace
