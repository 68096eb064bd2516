// Runs the real `foeground` binary: `synth` renders a tiny sequence, `compare` must print one
// table row per method and write a JSON report atomically.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include "cli_util.h"

namespace {
namespace fs = std::filesystem;

using foeground::cli_test::CommandResult;
using foeground::cli_test::RunCli;
using foeground::cli_test::Slurp;

class CliCompareTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("foeground_cli_compare_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    const CommandResult synth = RunCli(
        "synth --scenario straight --frames 6 --size 240x135 --out " + (dir_ / "seq").string());
    ASSERT_EQ(synth.exit_code, 0) << synth.stderr_text;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string Seq() { return (dir_ / "seq").string(); }
  static fs::path dir_;
};
fs::path CliCompareTest::dir_;

TEST_F(CliCompareTest, PrintsOneRowPerMethodAndWritesJson) {
  const fs::path json = dir_ / "report.json";
  const CommandResult r = RunCli("compare " + Seq() + "/frames --calib " + Seq() +
                                 "/calib.yaml --gt " + Seq() + " --json " + json.string());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const std::vector<std::string> methods = {"geometric", "paper", "mog2", "gsoc-mc",
                                            "homography-diff"};
  std::istringstream lines(r.stdout_text);
  std::string line;
  bool header = false;
  std::vector<std::string> rows;
  while (std::getline(lines, line)) {
    if (line.rfind("method", 0) == 0) {
      header = true;
      for (const char* col : {"F-measure", "precision", "recall", "PWC", "ms/frame", "FOE"}) {
        EXPECT_NE(line.find(col), std::string::npos) << line;
      }
      continue;
    }
    if (!header) continue;
    if (line.empty()) break;
    rows.push_back(line.substr(0, line.find(' ')));
  }
  EXPECT_TRUE(header) << r.stdout_text;
  EXPECT_EQ(rows, methods) << r.stdout_text;
  ASSERT_TRUE(fs::exists(json));
  EXPECT_FALSE(fs::exists(json.string() + ".tmp"));
  const nlohmann::json j = nlohmann::json::parse(Slurp(json));
  EXPECT_TRUE(j.at("success").get<bool>());
  EXPECT_EQ(j.at("frames_processed").get<int>(), 6);
  ASSERT_EQ(j.at("methods").size(), methods.size());
  for (size_t i = 0; i < methods.size(); ++i) {
    EXPECT_EQ(j["methods"][i]["method"], methods[i]);
    EXPECT_GT(j["methods"][i]["ms_per_frame"].get<double>(), 0.0);
  }
}

TEST_F(CliCompareTest, WithoutCalibSaysSoOnStderr) {
  const CommandResult r =
      RunCli("compare " + Seq() + "/frames --gt " + Seq() + " --methods paper,mog2");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stderr_text.find("approximate camera"), std::string::npos) << r.stderr_text;
  EXPECT_NE(r.stdout_text.find("\npaper "), std::string::npos) << r.stdout_text;
  EXPECT_NE(r.stdout_text.find("\nmog2 "), std::string::npos) << r.stdout_text;
  EXPECT_EQ(r.stdout_text.find("\ngsoc-mc "), std::string::npos) << r.stdout_text;
}

TEST_F(CliCompareTest, ErrorsExitWithTheDocumentedCodes) {
  const CommandResult unknown =
      RunCli("compare " + Seq() + "/frames --gt " + Seq() + " --methods mog2,bogus-method");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.stderr_text.find("bogus-method"), std::string::npos) << unknown.stderr_text;
  EXPECT_EQ(RunCli("compare " + Seq() + "/frames").exit_code, 2);  // --gt missing
  const CommandResult missing = RunCli("compare /nonexistent/frames --gt " + Seq());
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.stderr_text.find("/nonexistent/frames"), std::string::npos);
  const CommandResult help = RunCli("compare --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.stdout_text.find("Examples"), std::string::npos);
}

}  // namespace
