// Every subcommand's --help succeeds, shows examples and names its docs/ page (README
// "Usage"): the help is the first documentation a user reads, so it is tested like output.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace {

struct Help {
  int exit_code = -1;
  std::string text;
};

Help RunHelp(const std::string& args) {
  const std::string cmd = std::string(FOEGROUND_CLI) + " " + args + " 2>&1";
  Help help;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return help;
  char buffer[4096];
  for (size_t n; (n = fread(buffer, 1, sizeof(buffer), pipe)) > 0;) help.text.append(buffer, n);
  const int status = pclose(pipe);
  help.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return help;
}

class SubcommandHelp : public testing::TestWithParam<const char*> {};

TEST_P(SubcommandHelp, ExitsZeroWithExamplesAndItsDocsPage) {
  const std::string name = GetParam();
  const Help help = RunHelp(name + " --help");
  EXPECT_EQ(help.exit_code, 0) << help.text;
  EXPECT_NE(help.text.find("Example"), std::string::npos) << help.text;
  EXPECT_NE(help.text.find("foeground " + name + " "), std::string::npos) << help.text;
  const std::string page = "docs/" + name + ".md";
  EXPECT_NE(help.text.find(page), std::string::npos) << help.text;
  EXPECT_TRUE(std::filesystem::exists(std::string(FOEGROUND_SOURCE_DIR) + "/" + page)) << page;
}

INSTANTIATE_TEST_SUITE_P(AllSubcommands, SubcommandHelp,
                         testing::Values("run", "calibrate", "synth", "eval", "compare", "bench",
                                         "classify"));

TEST(TopLevelHelp, ListsEverySubcommandWithAnExample) {
  const Help help = RunHelp("--help");
  EXPECT_EQ(help.exit_code, 0) << help.text;
  for (const char* name : {"run", "calibrate", "synth", "eval", "compare", "bench", "classify"}) {
    EXPECT_NE(help.text.find(std::string("  ") + name), std::string::npos) << name;
  }
  EXPECT_NE(help.text.find("Example"), std::string::npos) << help.text;
}

}  // namespace
