// Runs `foeground bench` on a few frames of the shipped Udacity clip: every stage and a
// frames/s figure are printed, and the JSON has the fields docs/bench.md documents.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include "cli_util.h"

namespace {
namespace fs = std::filesystem;

const std::string kSample = std::string(FOEGROUND_SOURCE_DIR) + "/data/udacity-highway";

using foeground::cli_test::CommandResult;
using foeground::cli_test::RunCli;
using foeground::cli_test::Slurp;

const char* const kStages[] = {"decode",        "gray",           "tracking",   "detection",
                               "ego-motion",    "classification", "dense flow", "dense",
                               "masks/objects", "frame"};

TEST(CliBench, PrintsEveryStageAndWritesJson) {
  const fs::path json =
      fs::temp_directory_path() / ("foeground_bench_" + std::to_string(getpid()) + ".json");
  const CommandResult r = RunCli("bench " + kSample + "/test_video.mp4 --calib " + kSample +
                                 "/calib.yaml --frames 6 --json " + json.string());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  for (const char* stage : kStages) {
    EXPECT_NE(r.stdout_text.find(std::string("\n") + stage + " "), std::string::npos)
        << stage << "\n"
        << r.stdout_text;
  }
  // The parts of tracking, indented under it.
  EXPECT_NE(r.stdout_text.find("\ntracking "), std::string::npos) << r.stdout_text;
  EXPECT_LT(r.stdout_text.find("\ntracking "), r.stdout_text.find("\n  pyramid ")) << r.stdout_text;
  EXPECT_LT(r.stdout_text.find("\n  pyramid "), r.stdout_text.find("\n  LK ")) << r.stdout_text;
  EXPECT_NE(r.stdout_text.find("\n  LK "), std::string::npos) << r.stdout_text;
  EXPECT_NE(r.stdout_text.find("frames/s"), std::string::npos) << r.stdout_text;
  EXPECT_NE(r.stdout_text.find("peak resident memory"), std::string::npos) << r.stdout_text;

  const nlohmann::json j = nlohmann::json::parse(Slurp(json));  // throws on invalid JSON
  fs::remove(json);
  ASSERT_TRUE(j.at("machine").is_object());
  EXPECT_GE(j["machine"].at("cpus").get<int>(), 1);
  EXPECT_EQ(j["machine"].at("load_average").size(), 3u);
  EXPECT_TRUE(j["machine"].at("date").is_string());
  EXPECT_TRUE(j.at("sweep").is_null());
  const nlohmann::json& run = j.at("run");
  EXPECT_EQ(run.at("mode"), "geometric");
  EXPECT_EQ(run.at("dense"), true);
  EXPECT_EQ(run.at("refine"), true);
  EXPECT_EQ(run.at("size"), nlohmann::json({1280, 720}));
  EXPECT_EQ(run.at("frames").get<int>(), 6);
  EXPECT_EQ(run.at("classified_frames").get<int>(), 5);
  EXPECT_EQ(run.at("passes").get<int>(), 1);
  EXPECT_GT(run.at("frames_per_s").get<double>(), 0.0);
  EXPECT_GT(run.at("wall_s").get<double>(), 0.0);
  EXPECT_GT(run.at("cpu_ms_per_frame").get<double>(), 0.0);
  EXPECT_GT(run.at("peak_rss_mb").get<double>(), 10.0);
  EXPECT_GT(run.at("mean_vectors").get<double>(), 50.0);
  EXPECT_TRUE(run.at("peak_rss_is_per_run").is_boolean());
  EXPECT_GE(run.at("opencv_threads").get<int>(), 1);
  EXPECT_EQ(run.at("max_features").get<int>(), 1500);
  for (const char* stage : kStages) {
    const nlohmann::json& s = run.at("stages").at(stage);
    EXPECT_GE(s.at("mean_ms").get<double>(), 0.0) << stage;
    EXPECT_GE(s.at("p95_ms").get<double>(), 0.0) << stage;
  }
  EXPECT_GT(run["stages"]["tracking"]["mean_ms"].get<double>(), 0.0);
  EXPECT_GT(run["stages"]["pyramid"]["mean_ms"].get<double>(), 0.0);
  EXPECT_GT(run["stages"]["LK"]["mean_ms"].get<double>(), 0.0);
  EXPECT_GT(run["stages"]["dense"]["mean_ms"].get<double>(), 0.0);
  EXPECT_GT(run["stages"]["dense flow"]["mean_ms"].get<double>(), 0.0);
  EXPECT_EQ(run.at("concurrent_dense"), true);
}

TEST(CliBench, PaperMode) {
  const CommandResult r = RunCli("bench " + kSample + "/test_video.mp4 --calib " + kSample +
                                 "/calib.yaml --mode paper --frames 4");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stdout_text.find(": paper, 1280x720"), std::string::npos) << r.stdout_text;
  EXPECT_NE(r.stdout_text.find("frames/s"), std::string::npos);
}

TEST(CliBench, NoRefine) {
  const CommandResult r = RunCli("bench " + kSample + "/test_video.mp4 --calib " + kSample +
                                 "/calib.yaml --no-refine --frames 3");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stdout_text.find(": geometric (dense, no refinement), 1280x720"), std::string::npos)
      << r.stdout_text;
}

// --write: run's outputs written and timed (the stage "write"); a directory that already holds
// results needs --overwrite, as for `run --out`; --overwrite and --no-video need --write, and
// --write excludes --sweep (exit 2 each).
TEST(CliBench, WritesRunsOutputsWhenAsked) {
  const fs::path out =
      fs::temp_directory_path() / ("foeground_bench_write_" + std::to_string(getpid()));
  fs::remove_all(out);
  const std::string base =
      "bench " + kSample + "/test_video.mp4 --calib " + kSample + "/calib.yaml --frames 4 ";
  CommandResult r = RunCli(base + "--no-video --write " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_NE(r.stdout_text.find("\nwrite "), std::string::npos) << r.stdout_text;
  EXPECT_NE(r.stdout_text.find("outputs written to " + out.string()), std::string::npos)
      << r.stdout_text;
  EXPECT_TRUE(fs::exists(out / "frames.jsonl"));
  EXPECT_TRUE(fs::exists(out / "vectors.csv"));
  EXPECT_TRUE(fs::exists(out / "masks" / "000003.png"));
  EXPECT_FALSE(fs::exists(out / "overlay.mp4"));
  r = RunCli(base + "--write " + out.string());
  EXPECT_EQ(r.exit_code, 2) << r.stderr_text;  // results there, no --overwrite
  EXPECT_NE(r.stderr_text.find("--overwrite"), std::string::npos) << r.stderr_text;
  r = RunCli(base + "--write " + out.string() + " --overwrite");
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_TRUE(fs::exists(out / "overlay.mp4"));
  fs::remove_all(out);
  EXPECT_EQ(RunCli(base + "--overwrite").exit_code, 2);
  EXPECT_EQ(RunCli(base + "--no-video").exit_code, 2);
  EXPECT_EQ(RunCli(base + "--sweep --write " + out.string()).exit_code, 2);
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliBench, ExitCodes) {
  EXPECT_EQ(RunCli("bench " + kSample + "/test_video.mp4 --mode bogus").exit_code, 2);
  EXPECT_EQ(RunCli("bench " + kSample + "/test_video.mp4 --mode paper --no-dense").exit_code, 2);
  EXPECT_EQ(RunCli("bench " + kSample + "/test_video.mp4 --mode paper --no-refine").exit_code, 2);
  EXPECT_EQ(RunCli("bench " + kSample + "/test_video.mp4 --no-dense --no-refine").exit_code, 2);
  EXPECT_EQ(RunCli("bench " + kSample + "/test_video.mp4 --resize 12y4").exit_code, 2);
  EXPECT_EQ(RunCli("bench " + kSample + "/test_video.mp4 --frames 1").exit_code, 2);
  EXPECT_EQ(RunCli("bench " + kSample + "/missing.mp4").exit_code, 1);
}

}  // namespace
