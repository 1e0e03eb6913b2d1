// jointctl against simulated joints on the in-process bus (--sil): exit codes and output.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

struct Outcome {
  int status;
  std::string out;  // stdout and stderr
};

Outcome jointctl(const std::string& args) {
  const std::string cmd = std::string(JOINTCTL) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  EXPECT_NE(pipe, nullptr);
  std::string out;
  char buf[4096];
  size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, n);
  const int raw = pclose(pipe);
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, out};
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
  const auto csv = std::filesystem::temp_directory_path() / "jointctl_test_stream.csv";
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

TEST(Jointctl, LatencyReportsTheRoundTrip) {
  const Outcome r = jointctl("--sil 1 latency -c 10");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("10 of 10 answered"), std::string::npos) << r.out;
}

}  // namespace
