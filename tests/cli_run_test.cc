// Runs the real `foeground` binary on the shipped Udacity clip and checks every output file
// against the documented schema (README "Output formats").
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include "cli_util.h"

namespace {
namespace fs = std::filesystem;

const std::string kSample = std::string(FOEGROUND_SOURCE_DIR) + "/data/udacity-highway";

using foeground::cli_test::CommandResult;
using foeground::cli_test::RunCli;

// ctest runs every test in its own process, so each gets its own run in its own directory.
class CliRunTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    out_ = fs::temp_directory_path() / ("foeground_cli_run_" + std::to_string(getpid()));
    fs::remove_all(out_);
    result_ = RunCli("run " + kSample + "/test_video.mp4 --calib " + kSample +
                     "/calib.yaml --ignore-mask " + kSample +
                     "/hood_mask.png --max-frames 12 --out " + out_.string());
  }
  static void TearDownTestSuite() { fs::remove_all(out_); }
  static fs::path out_;
  static CommandResult result_;
};
fs::path CliRunTest::out_;
CommandResult CliRunTest::result_;

TEST_F(CliRunTest, ExitsZeroAndWritesAllOutputs) {
  ASSERT_EQ(result_.exit_code, 0) << result_.stderr_text;
  EXPECT_TRUE(fs::exists(out_ / "frames.jsonl"));
  EXPECT_TRUE(fs::exists(out_ / "vectors.csv"));
  EXPECT_TRUE(fs::exists(out_ / "overlay.mp4"));
  EXPECT_TRUE(fs::is_directory(out_ / "masks"));
  // No temporary file survives a finished run.
  for (const auto& e : fs::recursive_directory_iterator(out_)) {
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  }
}

TEST_F(CliRunTest, FramesJsonlFollowsSchema) {
  ASSERT_EQ(result_.exit_code, 0);
  std::ifstream in(out_ / "frames.jsonl");
  std::string line;
  int expected = 1, with_foe = 0;
  while (std::getline(in, line)) {
    const nlohmann::json j = nlohmann::json::parse(line);  // throws on invalid JSON
    EXPECT_EQ(j.at("frame").get<int>(), expected++);
    const auto& foe = j.at("foe");
    if (!foe.is_null()) {
      ASSERT_TRUE(foe.is_array());
      ASSERT_EQ(foe.size(), 2u);
      EXPECT_TRUE(std::isfinite(foe[0].get<double>()));
      ++with_foe;
    }
    const auto& speed = j.at("speed_kmh");
    EXPECT_TRUE(speed.is_null() || speed.is_number());
    const int n = j.at("n_vectors").get<int>();
    EXPECT_EQ(n, j.at("n_static").get<int>() + j.at("n_moving").get<int>() +
                     j.at("n_outlier").get<int>());
    for (const auto& o : j.at("objects")) {
      ASSERT_EQ(o.at("box").size(), 4u);
      EXPECT_GT(o.at("box")[2].get<int>(), 0);
      EXPECT_GT(o.at("box")[3].get<int>(), 0);
    }
  }
  EXPECT_EQ(expected, 12);  // frames 1..11 of the 12 processed
  EXPECT_EQ(with_foe, 11);  // a forward-driving clip has an FOE on every frame
}

TEST_F(CliRunTest, VectorsCsvMatchesFramesAndKeepsTrackIds) {
  ASSERT_EQ(result_.exit_code, 0);
  std::ifstream in(out_ / "vectors.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "frame,track_id,x0,y0,x1,y1,label");
  std::map<int, int> per_frame;
  std::map<long long, std::pair<int, std::pair<double, double>>> last;  // id -> frame, (x1,y1)
  int continued = 0, rows = 0;
  const std::set<std::string> labels = {"static", "moving", "outlier"};
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f[7];
    for (auto& field : f) std::getline(ss, field, ',');
    const int frame = std::stoi(f[0]);
    const long long id = std::stoll(f[1]);
    const double x0 = std::stod(f[2]), y0 = std::stod(f[3]), x1 = std::stod(f[4]),
                 y1 = std::stod(f[5]);
    EXPECT_TRUE(labels.count(f[6])) << line;
    ++per_frame[frame];
    ++rows;
    auto it = last.find(id);
    if (it != last.end() && it->second.first == frame - 1) {
      // Same track: this vector starts where the previous one ended.
      EXPECT_NEAR(it->second.second.first, x0, 1e-3);
      EXPECT_NEAR(it->second.second.second, y0, 1e-3);
      ++continued;
    }
    last[id] = {frame, {x1, y1}};
  }
  EXPECT_GT(rows, 11 * 200);
  EXPECT_GT(continued, rows / 2);
  std::ifstream fj(out_ / "frames.jsonl");
  while (std::getline(fj, line)) {
    const nlohmann::json j = nlohmann::json::parse(line);
    EXPECT_EQ(per_frame[j["frame"].get<int>()], j["n_vectors"].get<int>());
  }
}

TEST_F(CliRunTest, MasksAndOverlayHaveInputSize) {
  ASSERT_EQ(result_.exit_code, 0);
  for (int i = 0; i < 12; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "masks/%06d.png", i);
    const cv::Mat m = cv::imread((out_ / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(m.empty()) << name;
    EXPECT_EQ(m.type(), CV_8UC1);
    EXPECT_EQ(m.size(), cv::Size(1280, 720));
    if (i == 0) EXPECT_EQ(cv::countNonZero(m), 0);
  }
  cv::VideoCapture video((out_ / "overlay.mp4").string());
  ASSERT_TRUE(video.isOpened());
  cv::Mat f;
  int n = 0;
  while (video.read(f)) {
    EXPECT_EQ(f.size(), cv::Size(1280, 720));
    ++n;
  }
  EXPECT_EQ(n, 12);
}

TEST(CliErrors, MissingInputIsOneLineAndNonZero) {
  const CommandResult r = RunCli("run /nonexistent/video.mp4 --out /tmp/foeground_never");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.stderr_text.find("/nonexistent/video.mp4"), std::string::npos);
  EXPECT_EQ(std::count(r.stderr_text.begin(), r.stderr_text.end(), '\n'), 1) << r.stderr_text;
  EXPECT_FALSE(fs::exists("/tmp/foeground_never"));
}

TEST_F(CliRunTest, ExistingResultsNeedOverwrite) {
  ASSERT_EQ(result_.exit_code, 0);
  const std::string base = "run " + kSample + "/test_video.mp4 --calib " + kSample +
                           "/calib.yaml --max-frames 3 --no-video --out " + out_.string();
  const CommandResult refused = RunCli(base);
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.stderr_text.find("--overwrite"), std::string::npos);
  ASSERT_EQ(RunCli(base + " --overwrite").exit_code, 0);
  // The old, longer run's masks are gone: only frames 0..2 remain.
  EXPECT_TRUE(fs::exists(out_ / "masks/000002.png"));
  EXPECT_FALSE(fs::exists(out_ / "masks/000003.png"));
  EXPECT_FALSE(fs::exists(out_ / "overlay.mp4"));
}

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Every file of one run directory (relative path -> bytes).
std::map<std::string, std::string> ReadTree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = ReadBytes(e.path());
  }
  return files;
}

// Pipelining (decode, process and write on three threads, the default) and the number of
// OpenCV threads change when the work is done, never what is written: byte-identical outputs,
// overlay video included, in both modes.
TEST(CliPipeline, OutputsAreByteIdenticalWithAndWithoutPipelining) {
  const fs::path base =
      fs::temp_directory_path() / ("foeground_cli_pipeline_" + std::to_string(getpid()));
  fs::remove_all(base);
  for (const std::string mode : {"geometric", "paper"}) {
    SCOPED_TRACE(mode);
    const std::string common = "run " + kSample + "/test_video.mp4 --calib " + kSample +
                               "/calib.yaml --max-frames 10 --mode " + mode + " --out ";
    const fs::path serial = base / (mode + "_serial"), piped = base / (mode + "_piped"),
                   one = base / (mode + "_one_thread");
    ASSERT_EQ(RunCli(common + serial.string() + " --no-pipeline").exit_code, 0);
    ASSERT_EQ(RunCli(common + piped.string()).exit_code, 0);
    ASSERT_EQ(RunCli(common + one.string() + " --threads 1").exit_code, 0);
    const std::map<std::string, std::string> a = ReadTree(serial);
    EXPECT_EQ(a.size(), 10u + 3u);  // 10 masks, frames.jsonl, vectors.csv, overlay.mp4
    for (const fs::path& other : {piped, one}) {
      const std::map<std::string, std::string> b = ReadTree(other);
      ASSERT_EQ(a.size(), b.size()) << other;
      for (const auto& [name, bytes] : a) {
        ASSERT_TRUE(b.count(name)) << name;
        EXPECT_TRUE(bytes == b.at(name)) << other / name << " differs";
      }
    }
  }
  fs::remove_all(base);
}

TEST(CliErrors, UsageErrorsExitTwo) {
  EXPECT_EQ(RunCli("run").exit_code, 2);
  EXPECT_EQ(RunCli("frobnicate").exit_code, 2);
  EXPECT_EQ(RunCli("run " + kSample + "/test_video.mp4 --out /tmp/x --mode nonsense").exit_code, 2);
  EXPECT_EQ(
      RunCli("run " + kSample + "/test_video.mp4 --out /tmp/x --mode paper --no-refine").exit_code,
      2);
  EXPECT_EQ(
      RunCli("run " + kSample + "/test_video.mp4 --out /tmp/x --no-dense --no-refine").exit_code,
      2);
  EXPECT_EQ(RunCli("--version").exit_code, 0);
}

}  // namespace
