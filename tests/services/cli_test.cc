// The command line every executable reads (services/cli.h): a mistake is
// exit 1 with the nearest option or subcommand named, help is exit 0.

#include "services/cli.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "process.h"

namespace armtwin::services {
namespace {

// A tool shaped like twinctl: subcommands with options of their own.
struct Tool {
  CLI::App app{"tool"};
  int domain = 0;
  std::string twin = "arm0";
  double timeout = 5.0;
  Tool() {
    app.require_subcommand(1);
    auto* list = app.add_subcommand("list", "list");
    list->add_option("--domain", domain, "DDS domain id")->capture_default_str();
    list->add_option("--timeout", timeout, "seconds")->capture_default_str();
    auto* wait = app.add_subcommand("wait", "wait");
    wait->add_option("--twin", twin, "twin id")->required();
    wait->add_flag("--quiet", "say less");
  }
};

struct Parsed {
  std::optional<int> code;
  std::string err, out;
};

Parsed Parse(Tool& tool, std::vector<const char*> args) {
  args.insert(args.begin(), "/usr/bin/tool");
  ::testing::internal::CaptureStderr();
  ::testing::internal::CaptureStdout();
  Parsed p;
  p.code = ParseCommandLine(tool.app, static_cast<int>(args.size()), args.data());
  p.err = ::testing::internal::GetCapturedStderr();
  p.out = ::testing::internal::GetCapturedStdout();
  return p;
}

TEST(CliTest, NearestIsWithinAThirdOfTheWord) {
  const std::vector<std::string> names = {"--domain", "--timeout", "--twin"};
  EXPECT_EQ(Nearest("--domian", names), "--domain");  // a swap is one edit
  EXPECT_EQ(Nearest("--timeot", names), "--timeout");
  EXPECT_EQ(Nearest("--twins", names), "--twin");
  EXPECT_EQ(Nearest("--colour", names), "");
  EXPECT_EQ(Nearest("lst", {"list", "wait"}), "list");
  EXPECT_EQ(Nearest("xyz", {"list", "wait"}), "");
}

TEST(CliTest, AValidLineRuns) {
  Tool tool;
  const Parsed p = Parse(tool, {"list", "--domain", "7"});
  EXPECT_FALSE(p.code.has_value());
  EXPECT_EQ(tool.domain, 7);
  EXPECT_EQ(p.err, "");
}

TEST(CliTest, AMisspeltOptionIsNamedWithTheNearest) {
  Tool tool;
  const Parsed p = Parse(tool, {"list", "--domian", "231"});
  EXPECT_EQ(p.code, kExitUsage);
  EXPECT_NE(p.err.find("unknown option '--domian' for 'tool list' (did you mean '--domain'?)"), std::string::npos)
      << p.err;
  // An option of another subcommand is not offered.
  Tool other;
  const Parsed q = Parse(other, {"list", "--twinn", "a"});
  EXPECT_EQ(q.code, kExitUsage);
  EXPECT_EQ(q.err.find("did you mean"), std::string::npos) << q.err;
}

TEST(CliTest, AMisspeltSubcommandIsNamedWithTheNearest) {
  Tool tool;
  const Parsed p = Parse(tool, {"lst"});
  EXPECT_EQ(p.code, kExitUsage);
  EXPECT_NE(p.err.find("'lst' is not a subcommand of tool (did you mean 'list'?); its subcommands: list, wait"),
            std::string::npos)
      << p.err;
  Tool none;
  const Parsed q = Parse(none, {});
  EXPECT_EQ(q.code, kExitUsage);
  EXPECT_NE(q.err.find("tool needs a subcommand: list, wait"), std::string::npos) << q.err;
}

TEST(CliTest, NegativeValuesAreValuesNotOptions) {
  Tool tool;
  const Parsed p = Parse(tool, {"list", "--timeout", "-1", "--domain", "2"});
  EXPECT_FALSE(p.code.has_value()) << p.err;
  EXPECT_EQ(tool.timeout, -1.0);
}

TEST(CliTest, OtherMistakesKeepCli11sReason) {
  Tool tool;
  const Parsed p = Parse(tool, {"wait"});
  EXPECT_EQ(p.code, kExitUsage);
  EXPECT_NE(p.err.find("--twin is required"), std::string::npos) << p.err;
  EXPECT_NE(p.err.find("Run 'tool wait --help'"), std::string::npos) << p.err;
}

TEST(CliTest, HelpIsExitZeroAndHasAMarkdownForm) {
  Tool tool;
  const Parsed p = Parse(tool, {"list", "--help"});
  EXPECT_EQ(p.code, 0);
  EXPECT_NE(p.out.find("--domain"), std::string::npos);
  ASSERT_EQ(::setenv("ARMTWIN_HELP_FORMAT", "markdown", 1), 0);
  Tool again;
  const Parsed md = Parse(again, {"wait", "--help"});
  ::unsetenv("ARMTWIN_HELP_FORMAT");
  EXPECT_EQ(md.code, 0);
  EXPECT_EQ(md.out,
            "| option | default | what |\n| --- | --- | --- |\n"
            "| `--twin TEXT` | required | twin id |\n"
            "| `--quiet` |  | say less |\n");
}

// Each built tool: an unknown option is exit 1, before any DDS participant.
TEST(CliTest, EveryToolExitsOneOnAMistake) {
  const std::string dir = testing::TestDir();
  const std::vector<std::vector<std::string>> lines = {
      {"arm_sim", "--torqes", "x"},           {"twin_service", "--domian", "1"},
      {"disturbance_service", "--scenaro", "x"}, {"twinctl", "lst"},
      {"twin_view", "--prot", "1"},           {"agent_service", "evaluate", "--in-proces"}};
  for (const auto& line : lines) {
    std::string output;
    const int code = testing::RunTool(line[0], {line.begin() + 1, line.end()}, dir + "/" + line[0] + ".log", &output);
    EXPECT_EQ(code, kExitUsage) << line[0] << ": " << output;
    EXPECT_NE(output.find("did you mean"), std::string::npos) << line[0] << ": " << output;
  }
}

}  // namespace
}  // namespace armtwin::services
