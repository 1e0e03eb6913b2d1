// tools/common: the checks every host tool relies on for hostile input (issue 19).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "tool_common/files.hpp"
#include "tool_common/numbers.hpp"
#include "tool_common/spawn.hpp"

namespace {

namespace fs = std::filesystem;
using namespace tjc::tools;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("tool_common_test_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(CheckNumber, RefusesWhatRangeChecksLetThrough) {
  EXPECT_EQ(check_number("0.5", 0, 1), "");
  EXPECT_EQ(check_number("1", 0, 1), "") << "the bounds are inside";
  EXPECT_EQ(check_number("-0", 0, 1), "");
  EXPECT_NE(check_number("nan", 0, 1).find("not a finite number"), std::string::npos);
  EXPECT_NE(check_number("NaN", -1e9, 1e9).find("not a finite number"), std::string::npos);
  EXPECT_NE(check_number("inf", 0, 1e300).find("not a finite number"), std::string::npos);
  EXPECT_NE(check_number("-inf", -1e300, 0).find("not a finite number"), std::string::npos);
  EXPECT_NE(check_number("1e999", 0, 1e300).find("not a finite number"), std::string::npos)
      << "overflow to inf";
  EXPECT_NE(check_number("1.5", 0, 1).find("outside [0, 1]"), std::string::npos);
  EXPECT_NE(check_number("-1e-9", 0, 1).find("outside"), std::string::npos);
  EXPECT_NE(check_number("", 0, 1).find("not a number"), std::string::npos);
  EXPECT_NE(check_number("1x", 0, 1).find("not a number"), std::string::npos);
  EXPECT_NE(check_number("0x", 0, 1).find("not a number"), std::string::npos);
}

TEST(CheckNumber, CliValidatorNamesTheOption) {
  CLI::App app;
  double hold = 0;
  app.add_option("--hold", hold)->check(finite_range(0, 3600));
  EXPECT_NO_THROW(app.parse(std::vector<std::string>{"12.5", "--hold"}));
  EXPECT_EQ(hold, 12.5);
  for (const char* bad : {"nan", "inf", "-1", "4000"}) {
    app.clear();
    try {
      app.parse(std::vector<std::string>{bad, "--hold"});
      ADD_FAILURE() << bad << " accepted";
    } catch (const CLI::ValidationError& e) {
      EXPECT_NE(std::string(e.what()).find("--hold"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("[0, 3600]"), std::string::npos) << e.what();
    }
  }
}

TEST(ReadRegularFile, RefusesDirectoriesFifosDevicesAndLargeFiles) {
  std::string text;
  const fs::path ok = scratch("ok.toml");
  std::ofstream(ok) << "seed = 3\n";
  EXPECT_EQ(read_regular_file(ok, 100, &text), "");
  EXPECT_EQ(text, "seed = 3\n");
  EXPECT_NE(read_regular_file(ok, 4, &text).find("larger than 4 bytes"), std::string::npos);

  const fs::path dir = scratch("dir");
  fs::create_directories(dir);
  EXPECT_EQ(read_regular_file(dir, 100, &text), dir.string() + ": is a directory");
  const fs::path fifo = scratch("fifo");
  fs::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  // No writer: this returns at once instead of blocking in open().
  EXPECT_NE(read_regular_file(fifo, 100, &text).find("FIFO"), std::string::npos);
  EXPECT_NE(read_regular_file("/dev/zero", 100, &text).find("character device"), std::string::npos);
  EXPECT_NE(read_regular_file(scratch("missing").string(), 100, &text).find("cannot open"),
            std::string::npos);
}

TEST(CheckStreamInput, AcceptsFilesFifosAndStdinOnly) {
  const fs::path ok = scratch("log");
  std::ofstream(ok) << "x\n";
  EXPECT_EQ(check_stream_input(ok), "");
  EXPECT_EQ(check_stream_input("-"), "");
  const fs::path fifo = scratch("fifo2");
  fs::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(check_stream_input(fifo), "");
  EXPECT_NE(check_stream_input("/dev/zero").find("/dev/zero: is a character device"),
            std::string::npos);
  EXPECT_NE(check_stream_input(fs::temp_directory_path()).find("is a directory"),
            std::string::npos);
}

TEST(SameFile, ComparesInodesNotSpellings) {
  const fs::path a = scratch("a.log");
  std::ofstream(a) << "a\n";
  const fs::path link = scratch("link.log");
  fs::remove(link);
  fs::create_hard_link(a, link);
  EXPECT_TRUE(same_file(a, a.parent_path() / "." / "a.log"));
  EXPECT_TRUE(same_file(a, link));
  EXPECT_FALSE(same_file(a, scratch("other.log")));
  EXPECT_FALSE(same_file("-", "-"));
  EXPECT_EQ(check_not_an_input(scratch("new.csv"), {a}), "");
  EXPECT_NE(check_not_an_input(link, {"", a}, "-o").find("-o " + link.string() + " is the input"),
            std::string::npos);
}

TEST(OutputFile, ReportsEveryKindOfWriteFailureWithThePath) {
  OutputFile out;
  ASSERT_TRUE(out.open(scratch("out.csv")));
  out.printf("%d,%s\n", 1, "x");
  out.write("2,y\n");
  EXPECT_TRUE(out.close());
  EXPECT_EQ(slurp(scratch("out.csv")), "1,x\n2,y\n");

  // /dev/full opens fine and fails when the buffer is written out.
  ASSERT_TRUE(out.open("/dev/full"));
  out.write("data\n");
  EXPECT_FALSE(out.close());
  EXPECT_EQ(out.error().rfind("/dev/full: write failed: ", 0), 0u) << out.error();

  EXPECT_FALSE(out.open(scratch("no_folder") / "x.csv"));
  EXPECT_NE(out.error().find("no_folder/x.csv: cannot create"), std::string::npos);
  EXPECT_FALSE(out.open(fs::temp_directory_path()));
  EXPECT_NE(out.error().find("cannot create"), std::string::npos);

  // An input is refused before it is truncated.
  const fs::path in = scratch("in.log");
  std::ofstream(in) << "keep me\n";
  EXPECT_FALSE(out.open(in.parent_path() / "." / "in.log", {in}));
  EXPECT_NE(out.error().find("refusing to overwrite"), std::string::npos);
  EXPECT_EQ(slurp(in), "keep me\n");
  EXPECT_NE(write_text_file("/dev/full", "x"), "");
}

TEST(RunHelper, PassesArgumentsLiterallyWithoutAShell) {
  const fs::path marker = scratch("INJECTED");
  fs::remove(marker);
  const fs::path out = scratch("b'$(touch INJECTED)'");
  // sh -c is the helper here only to see what it received: $1 is written, not run.
  // The helper runs in our working folder: go where an injected `touch INJECTED` would land.
  const fs::path cwd = fs::current_path();
  fs::current_path(marker.parent_path());
  EXPECT_EQ(run_helper({"/bin/sh", "-c", "printf %s \"$1\" > \"$2\"", "sh", "$(touch INJECTED)'\"",
                        out.string()}),
            "");
  fs::current_path(cwd);
  EXPECT_EQ(slurp(out), "$(touch INJECTED)'\"");
  EXPECT_FALSE(fs::exists(marker));
  EXPECT_EQ(run_helper({"/bin/sh", "-c", "exit 3"}), "/bin/sh exited with status 3");
  EXPECT_NE(run_helper({"/nonexistent/helper"}), "");
  EXPECT_NE(run_helper({}), "");
}

}  // namespace
