// "Never crash, never lie": runs the real `foeground run` on broken, degenerate and interrupted
// inputs (all generated here) and checks the exit code, the one-line message and that every
// output file parses back and agrees with the others (README "Failure behaviour").
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "foeground/io/file_size_limit.h"

namespace {
namespace fs = std::filesystem;

const std::string kSample = std::string(FOEGROUND_SOURCE_DIR) + "/data/udacity-highway";
const cv::Size kSmall(320, 240);

struct CommandResult {
  int exit_code = -1;
  std::string stderr_text;
};

std::string ReadText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int CountLines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

// ctest runs each test in its own process, so the pid keeps the folders of parallel tests apart.
class CliFailureTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("foeground_cli_failure_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    out_ = dir_ / "out";
  }
  void TearDown() override { fs::remove_all(dir_); }

  CommandResult Run(const std::string& args) const {
    const fs::path err = dir_ / "stderr.txt";
    const std::string cmd =
        std::string(FOEGROUND_CLI) + " " + args + " < /dev/null 2> '" + err.string() + "'";
    const int status = std::system(cmd.c_str());
    CommandResult r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.stderr_text = ReadText(err);
    return r;
  }

  // The last line of stderr is the error; warnings (no --calib, ...) may precede it.
  static std::string LastLine(const std::string& text) {
    std::string t = text;
    while (!t.empty() && t.back() == '\n') t.pop_back();
    const size_t nl = t.rfind('\n');
    return nl == std::string::npos ? t : t.substr(nl + 1);
  }

  // An error is exactly one line, and no line of stderr comes from FFmpeg or OpenCV.
  static void ExpectOneErrorLine(const CommandResult& r, const std::string& must_name) {
    EXPECT_EQ(CountLines(r.stderr_text), 1) << r.stderr_text;
    EXPECT_EQ(r.stderr_text.rfind("foeground: ", 0), 0u) << r.stderr_text;
    EXPECT_NE(r.stderr_text.find(must_name), std::string::npos) << r.stderr_text;
  }

  // Textured frames (blurred noise) of `size`, shifted by `step` pixels per frame, as PNG files
  // 000000.png ... in `folder`.
  static void WriteFrames(const fs::path& folder, int count, cv::Size size, int step = 2,
                          int first = 0) {
    fs::create_directories(folder);
    cv::Mat big(size.height + 8, size.width + 8 + step * (first + count), CV_8UC3);
    cv::RNG rng(7);
    rng.fill(big, cv::RNG::UNIFORM, 0, 256);
    cv::GaussianBlur(big, big, cv::Size(5, 5), 1.5);
    for (int i = first; i < first + count; ++i) {
      char name[32];
      std::snprintf(name, sizeof(name), "%06d.png", i);
      ASSERT_TRUE(cv::imwrite((folder / name).string(),
                              big(cv::Rect(step * i, 4, size.width, size.height))));
    }
  }

  static void WriteConstantFrames(const fs::path& folder, int count, cv::Scalar value) {
    fs::create_directories(folder);
    const cv::Mat frame(kSmall, CV_8UC3, value);
    for (int i = 0; i < count; ++i) {
      char name[32];
      std::snprintf(name, sizeof(name), "%06d.png", i);
      ASSERT_TRUE(cv::imwrite((folder / name).string(), frame));
    }
  }

  fs::path dir_, out_;
};

// Every JSON value, recursively, is finite (nlohmann would already refuse a NaN literal, but a
// writer could emit a huge exponent or a string "nan").
void ExpectFiniteJson(const nlohmann::json& j, const std::string& line) {
  if (j.is_number()) EXPECT_TRUE(std::isfinite(j.get<double>())) << line;
  if (j.is_string()) {
    const std::string s = j.get<std::string>();
    EXPECT_TRUE(s != "nan" && s != "inf" && s != "-inf") << line;
  }
  if (j.is_structured()) {
    for (const auto& e : j) ExpectFiniteJson(e, line);
  }
}

struct RunOutputs {
  int frames = 0;                     // masks written = frames processed
  std::vector<nlohmann::json> lines;  // frames.jsonl, parsed
  int vector_rows = 0;
};

// Parses every output in `out` back and checks each against the README's schema and against the
// others: frames.jsonl holds frames 1..n-1, vectors.csv rows belong to those frames and their
// count per frame is n_vectors, masks/ holds exactly 0..n-1 at input size, no temporary is left.
RunOutputs ReadOutputs(const fs::path& out, cv::Size size, bool video) {
  RunOutputs r;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  }
  std::set<std::string> masks;
  for (const auto& e : fs::directory_iterator(out / "masks")) {
    masks.insert(e.path().filename().string());
  }
  r.frames = static_cast<int>(masks.size());
  for (int i = 0; i < r.frames; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    EXPECT_TRUE(masks.count(name)) << "masks/ lacks " << name;
    const cv::Mat m = cv::imread((out / "masks" / name).string(), cv::IMREAD_UNCHANGED);
    if (m.empty()) {
      ADD_FAILURE() << name << " unreadable";
      continue;
    }
    EXPECT_EQ(m.type(), CV_8UC1);
    EXPECT_EQ(m.size(), size);
    EXPECT_EQ(cv::countNonZero(m == 0) + cv::countNonZero(m == 255), m.rows * m.cols);
  }

  std::map<int, int> n_vectors;
  {
    std::ifstream in(out / "frames.jsonl");
    EXPECT_TRUE(in.good()) << "no frames.jsonl";
    std::string line;
    int expected = 1;
    while (std::getline(in, line)) {
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(line);
      } catch (const std::exception& e) {
        ADD_FAILURE() << "invalid JSON: " << line << ": " << e.what();
        continue;
      }
      ExpectFiniteJson(j, line);
      EXPECT_EQ(j.at("frame").get<int>(), expected++) << line;
      const auto& foe = j.at("foe");
      EXPECT_TRUE(foe.is_null() || (foe.is_array() && foe.size() == 2)) << line;
      EXPECT_TRUE(j.at("speed_kmh").is_null() || j.at("speed_kmh").is_number()) << line;
      const int n = j.at("n_vectors").get<int>();
      EXPECT_EQ(n, j.at("n_static").get<int>() + j.at("n_moving").get<int>() +
                       j.at("n_outlier").get<int>())
          << line;
      n_vectors[j.at("frame").get<int>()] = n;
      r.lines.push_back(j);
    }
    EXPECT_EQ(static_cast<int>(r.lines.size()), std::max(0, r.frames - 1));
  }

  {
    std::ifstream in(out / "vectors.csv");
    std::string line;
    EXPECT_TRUE(std::getline(in, line));
    EXPECT_EQ(line, "frame,track_id,x0,y0,x1,y1,label");
    std::map<int, int> rows;
    const std::set<std::string> labels = {"static", "moving", "outlier"};
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      std::stringstream ss(line);
      std::string field;
      while (std::getline(ss, field, ',')) f.push_back(field);
      if (f.size() != 7u) {
        ADD_FAILURE() << "not 7 fields: " << line;
        continue;
      }
      for (int k = 0; k < 6; ++k) {
        char* end = nullptr;
        const double v = std::strtod(f[k].c_str(), &end);
        EXPECT_TRUE(!f[k].empty() && *end == '\0' && std::isfinite(v)) << line;
      }
      EXPECT_TRUE(labels.count(f[6])) << line;
      ++rows[std::stoi(f[0])];
      ++r.vector_rows;
    }
    for (const auto& [frame, count] : rows) {
      EXPECT_GE(frame, 1);
      EXPECT_LT(frame, r.frames);
      EXPECT_EQ(count, n_vectors[frame]) << "frame " << frame;
    }
  }

  if (video) {
    cv::VideoCapture capture((out / "overlay.mp4").string());
    EXPECT_TRUE(capture.isOpened());
    cv::Mat f;
    int n = 0;
    while (capture.read(f)) ++n;
    EXPECT_EQ(n, r.frames);
  } else {
    EXPECT_FALSE(fs::exists(out / "overlay.mp4"));
  }
  return r;
}

// "... frame N ..." in a message -> N, or -1.
int FrameNumberIn(const std::string& text) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex("frame ([0-9]+)"))) return -1;
  return std::stoi(m[1]);
}

// ---- Inputs that do not exist or hold nothing. --------------------------------------------

TEST_F(CliFailureTest, MissingInputExitsOneAndCreatesNothing) {
  for (const std::string input : {(dir_ / "nope.mp4").string(), (dir_ / "nope").string(),
                                  (dir_ / "frames_%06d.png").string()}) {
    SCOPED_TRACE(input);
    const CommandResult r = Run("run '" + input + "' --out " + out_.string());
    EXPECT_EQ(r.exit_code, 1);
    ExpectOneErrorLine(r, input);
    EXPECT_FALSE(fs::exists(out_));
  }
}

TEST_F(CliFailureTest, EmptyDirectoryExitsOneAndCreatesNothing) {
  fs::create_directories(dir_ / "empty");
  std::ofstream(dir_ / "empty" / "README.txt") << "not an image\n";
  const CommandResult r = Run("run " + (dir_ / "empty").string() + " --out " + out_.string());
  EXPECT_EQ(r.exit_code, 1);
  ExpectOneErrorLine(r, (dir_ / "empty").string());
  EXPECT_NE(r.stderr_text.find("no image files"), std::string::npos) << r.stderr_text;
  EXPECT_FALSE(fs::exists(out_));
}

// One frame has no flow: the run succeeds with a valid, empty frames.jsonl and one zero mask.
TEST_F(CliFailureTest, SingleFrameGivesEmptyFramesJsonl) {
  WriteFrames(dir_ / "one", 1, kSmall);
  for (const std::string input :
       {(dir_ / "one").string(), (dir_ / "one" / "000000.png").string()}) {
    SCOPED_TRACE(input);
    fs::remove_all(out_);
    const CommandResult r = Run("run " + input + " --out " + out_.string());
    ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
    const RunOutputs o = ReadOutputs(out_, kSmall, /*video=*/true);
    EXPECT_EQ(o.frames, 1);
    EXPECT_TRUE(o.lines.empty());
    EXPECT_EQ(o.vector_rows, 0);
    EXPECT_EQ(fs::file_size(out_ / "frames.jsonl"), 0u);
  }
}

// ---- Inputs that break part-way. ------------------------------------------------------------

// A video cut short (a copy interrupted, a full disk): the frames that decode are processed, the
// message says where decoding stopped, exit 1, and the outputs hold exactly those frames.
TEST_F(CliFailureTest, TruncatedVideoKeepsTheDecodedFrames) {
  const std::string full = ReadText(kSample + "/test_video.mp4");
  const fs::path cut = dir_ / "cut.mp4";
  std::ofstream(cut, std::ios::binary) << full.substr(0, full.size() * 2 / 5);
  const CommandResult r = Run("run " + cut.string() + " --mode paper --out " + out_.string());
  EXPECT_EQ(r.exit_code, 1) << r.stderr_text;
  const std::string error = LastLine(r.stderr_text);
  EXPECT_NE(error.find(cut.string()), std::string::npos) << r.stderr_text;
  const int stopped = FrameNumberIn(error);
  EXPECT_GT(stopped, 2) << error;
  EXPECT_LT(stopped, 38) << error;
  // Only the no-calibration warnings may precede the error; nothing from FFmpeg.
  std::istringstream lines(r.stderr_text);
  for (std::string line; std::getline(lines, line);) {
    EXPECT_EQ(line.rfind("foeground: ", 0), 0u) << line;
  }
  const RunOutputs o = ReadOutputs(out_, cv::Size(1280, 720), /*video=*/true);
  EXPECT_EQ(o.frames, stopped);
  EXPECT_GT(o.vector_rows, 0);
}

TEST_F(CliFailureTest, UndecodableVideoExitsOneAndCreatesNothing) {
  const fs::path junk = dir_ / "junk.mp4";
  std::string bytes(4096, '\0');
  cv::RNG rng(3);
  for (char& c : bytes) c = static_cast<char>(rng.uniform(0, 256));
  std::ofstream(junk, std::ios::binary) << bytes;
  const CommandResult r = Run("run " + junk.string() + " --out " + out_.string());
  EXPECT_EQ(r.exit_code, 1);
  ExpectOneErrorLine(r, junk.string());
  EXPECT_FALSE(fs::exists(out_));
}

TEST_F(CliFailureTest, FrameOfAnotherSizeStopsNamingIt) {
  WriteFrames(dir_ / "seq", 4, kSmall);
  WriteFrames(dir_ / "seq", 2, cv::Size(240, 160), 2, /*first=*/4);
  const CommandResult r =
      Run("run " + (dir_ / "seq").string() + " --no-video --out " + out_.string());
  EXPECT_EQ(r.exit_code, 1);
  const std::string error = LastLine(r.stderr_text);
  EXPECT_NE(error.find((dir_ / "seq" / "000004.png").string()), std::string::npos) << error;
  EXPECT_NE(error.find("frame 4 is 240x160, expected 320x240"), std::string::npos) << error;
  const RunOutputs o = ReadOutputs(out_, kSmall, /*video=*/false);
  EXPECT_EQ(o.frames, 4);
  EXPECT_EQ(o.lines.size(), 3u);
}

TEST_F(CliFailureTest, UnreadableImageMidStreamStopsNamingIt) {
  WriteFrames(dir_ / "seq", 5, kSmall);
  const fs::path bad = dir_ / "seq" / "000003.png";
  const std::string png = ReadText(bad);
  std::ofstream(bad, std::ios::binary | std::ios::trunc) << png.substr(0, 40);  // header only
  const CommandResult r =
      Run("run " + (dir_ / "seq").string() + " --no-video --out " + out_.string());
  EXPECT_EQ(r.exit_code, 1);
  const std::string error = LastLine(r.stderr_text);
  EXPECT_NE(error.find(bad.string()), std::string::npos) << r.stderr_text;
  EXPECT_EQ(FrameNumberIn(error), 3) << error;
  EXPECT_EQ(ReadOutputs(out_, kSmall, /*video=*/false).frames, 3);
}

// ---- Degenerate content. ---------------------------------------------------------------------

// Black, saturated and uniform grey frames have no features: no FOE, no moving objects, all-zero
// masks, and nothing NaN, in both detection modes.
TEST_F(CliFailureTest, FeaturelessFramesGiveNoFoeAndNoObjects) {
  const std::vector<std::pair<std::string, cv::Scalar>> kinds = {
      {"black", cv::Scalar(0, 0, 0)},
      {"white", cv::Scalar(255, 255, 255)},
      {"grey", cv::Scalar(128, 128, 128)}};
  for (const auto& [name, value] : kinds) {
    WriteConstantFrames(dir_ / name, 4, value);
    for (const char* mode : {"geometric", "paper"}) {
      SCOPED_TRACE(name + " " + mode);
      fs::remove_all(out_);
      const CommandResult r = Run("run " + (dir_ / name).string() + " --mode " + mode +
                                  " --camera-height 1.5 --fps 25 --out " + out_.string());
      ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
      const RunOutputs o = ReadOutputs(out_, kSmall, /*video=*/true);
      EXPECT_EQ(o.frames, 4);
      for (const nlohmann::json& j : o.lines) {
        EXPECT_TRUE(j.at("foe").is_null()) << j;
        EXPECT_TRUE(j.at("speed_kmh").is_null()) << j;
        EXPECT_EQ(j.at("n_moving").get<int>(), 0) << j;
        EXPECT_TRUE(j.at("objects").empty()) << j;
        EXPECT_TRUE(j.contains("note")) << j;  // says why there is no FOE
      }
      for (int i = 0; i < 4; ++i) {
        char mask[32];
        std::snprintf(mask, sizeof(mask), "masks/%06d.png", i);
        EXPECT_EQ(cv::countNonZero(cv::imread((out_ / mask).string(), cv::IMREAD_GRAYSCALE)), 0)
            << mask;
      }
    }
  }
}

// The same frame twice (a stalled camera driver, a duplicated frame in a video): zero flow, which
// defines no FOE and moves nothing.
TEST_F(CliFailureTest, RepeatedFrameGivesZeroFlowAndNoFoe) {
  WriteFrames(dir_ / "one", 1, kSmall);
  fs::create_directories(dir_ / "seq");
  for (const char* name : {"000000.png", "000001.png", "000002.png", "000003.png"}) {
    fs::copy_file(dir_ / "one" / "000000.png", dir_ / "seq" / name);
  }
  for (const char* mode : {"geometric", "paper"}) {
    SCOPED_TRACE(mode);
    fs::remove_all(out_);
    const CommandResult r = Run("run " + (dir_ / "seq").string() + " --mode " + mode +
                                " --camera-height 1.5 --fps 25 --no-video --out " + out_.string());
    ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
    const RunOutputs o = ReadOutputs(out_, kSmall, /*video=*/false);
    EXPECT_EQ(o.frames, 4);
    EXPECT_GT(o.vector_rows, 0);  // textured: features are tracked, they just do not move
    for (const nlohmann::json& j : o.lines) {
      EXPECT_TRUE(j.at("foe").is_null()) << j;
      EXPECT_EQ(j.at("n_moving").get<int>(), 0) << j;
      EXPECT_TRUE(j.at("objects").empty()) << j;
    }
    std::ifstream csv(out_ / "vectors.csv");
    std::string line;
    std::getline(csv, line);
    while (std::getline(csv, line)) {
      std::vector<std::string> f;
      std::stringstream ss(line);
      for (std::string field; std::getline(ss, field, ',');) f.push_back(field);
      ASSERT_EQ(f.size(), 7u);
      EXPECT_NEAR(std::stod(f[2]), std::stod(f[4]), 0.01) << line;
      EXPECT_NEAR(std::stod(f[3]), std::stod(f[5]), 0.01) << line;
    }
  }
}

// ---- Outputs that cannot be written. ---------------------------------------------------------

TEST_F(CliFailureTest, UnwritableOutputDirectoryExitsOne) {
  WriteFrames(dir_ / "seq", 2, kSmall);
  // A path under a regular file can never be created, even by root (CI runs as root, so a
  // chmod'ed folder would not test anything there).
  std::ofstream(dir_ / "file") << "x";
  const std::string under_file = (dir_ / "file" / "out").string();
  const CommandResult r = Run("run " + (dir_ / "seq").string() + " --out " + under_file);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(LastLine(r.stderr_text).rfind("foeground: " + under_file + ": ", 0), 0u)
      << r.stderr_text;
  std::istringstream lines(r.stderr_text);  // warnings (no --calib, ...) and the error only
  for (std::string line; std::getline(lines, line);) {
    EXPECT_EQ(line.rfind("foeground: ", 0), 0u) << line;
  }
  // An existing file given as --out is an argument error.
  const CommandResult file =
      Run("run " + (dir_ / "seq").string() + " --out " + (dir_ / "file").string());
  EXPECT_EQ(file.exit_code, 2);
  ExpectOneErrorLine(file, (dir_ / "file").string() + ": exists and is not a directory");
}

// ---- A full disk. -----------------------------------------------------------------------------

// Making a full filesystem needs root (a tmpfs or loop mount), which CI must not rely on. A
// file-size limit fails the same write(2) calls with EFBIG instead of ENOSPC (file_size_limit.h),
// and the child process inherits it: the run must stop with exit 1 and one line naming the file,
// rename no result into place, leave no temporary, and keep only complete masks.
TEST_F(CliFailureTest, WriteFailureDuringTheRunExitsOneAndLeavesNoResult) {
  WriteFrames(dir_ / "seq", 12, kSmall);
  struct Case {
    std::string args;
    rlim_t limit;
    std::string message;  // after "foeground: <out>/"
    cv::Size size;
  };
  const std::vector<Case> cases = {
      // 3 frames of the sample: vectors.csv ~110 kB passes, the video (~350 kB) does not; the
      // encoder reports nothing, the read-back check catches it.
      {kSample + "/test_video.mp4 --calib " + kSample + "/calib.yaml --max-frames 3", 192 << 10,
       "overlay.mp4: write failed (the encoder wrote ", cv::Size(1280, 720)},
      // Without video, vectors.csv is the largest output.
      {(dir_ / "seq").string() + " --no-video", 32 << 10,
       "vectors.csv: write failed (File too large)", kSmall},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    fs::remove_all(out_);
    CommandResult r;
    {
      foeground::test_limits::FileSizeLimit limit(c.limit);
      if (!limit.ok()) GTEST_SKIP() << "cannot lower RLIMIT_FSIZE";
      r = Run("run " + c.args + " --out " + out_.string());
    }
    EXPECT_EQ(r.exit_code, 1) << r.stderr_text;
    EXPECT_EQ(LastLine(r.stderr_text).rfind("foeground: " + (out_ / c.message).string(), 0), 0u)
        << r.stderr_text;
    std::istringstream lines(r.stderr_text);  // warnings (no --calib, ...) and the error only
    for (std::string l; std::getline(lines, l);) EXPECT_EQ(l.rfind("foeground: ", 0), 0u) << l;
    for (const char* result : {"frames.jsonl", "vectors.csv", "overlay.mp4"}) {
      EXPECT_FALSE(fs::exists(out_ / result)) << result;
    }
    std::set<std::string> masks;
    for (const auto& e : fs::recursive_directory_iterator(out_)) {
      EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
      if (e.path().parent_path().filename() == "masks") masks.insert(e.path().filename());
    }
    EXPECT_FALSE(masks.empty());
    int i = 0;
    for (const std::string& name : masks) {  // 000000.png ... in order, each complete
      char expected_name[32];
      std::snprintf(expected_name, sizeof(expected_name), "%06d.png", i++);
      EXPECT_EQ(name, expected_name);
      EXPECT_EQ(cv::imread((out_ / "masks" / name).string(), cv::IMREAD_UNCHANGED).size(), c.size)
          << name;
    }
  }
}

// ---- Calibration files: the library tests every message; here, the exit code and one line. ----

TEST_F(CliFailureTest, BadCalibrationFilesExitOneNamingFileAndKey) {
  WriteFrames(dir_ / "seq", 2, cv::Size(1280, 720));
  const std::string good = ReadText(kSample + "/calib.yaml");
  auto replace = [&](const std::string& from, const std::string& to) {
    const size_t at = good.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    std::string s = good;
    return at == std::string::npos ? s : s.replace(at, from.size(), to);
  };
  const std::string fx = "1.1618988234599478e+03";  // the first value of camera_matrix
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"missing_key.yaml", replace("image_height: 720\n", ""), "missing key image_height"},
      {"wrong_type.yaml", replace("image_width: 1280", "image_width: wide"), "image_width"},
      {"nan.yaml", replace(fx, ".nan"), "camera_matrix"},
      {"negative_focal.yaml", replace(fx, "-" + fx), "fx must be > 0"},
      {"absurd_height.yaml",
       replace("camera_height: 1.3999999999999999e+00", "camera_height: 1400."),
       "camera_height: absurd"},
      {"other_size.yaml", replace("image_width: 1280", "image_width: 640"),
       "calibration is for 640x720"},
      {"empty.yaml", "", "file is empty"},
  };
  for (const auto& [name, content, expected] : cases) {
    SCOPED_TRACE(name);
    const fs::path calib = dir_ / name;
    std::ofstream(calib, std::ios::binary) << content;
    const CommandResult r = Run("run " + (dir_ / "seq").string() + " --calib " + calib.string() +
                                " --out " + out_.string());
    EXPECT_EQ(r.exit_code, 1);
    ExpectOneErrorLine(r, calib.string() + ": ");
    EXPECT_NE(r.stderr_text.find(expected), std::string::npos) << r.stderr_text;
    EXPECT_FALSE(fs::exists(out_));
  }
  // The same impossible values given on the command line are argument errors.
  for (const std::string flags :
       {"--camera-height -1", "--camera-height 1000", "--fps 0", "--fps nan", "--kitti-camera x"}) {
    SCOPED_TRACE(flags);
    const CommandResult r = Run("run " + (dir_ / "seq").string() + " --calib " + kSample +
                                "/calib.yaml " + flags + " --out " + out_.string());
    EXPECT_EQ(r.exit_code, 2) << r.stderr_text;
    EXPECT_EQ(CountLines(r.stderr_text), 1) << r.stderr_text;
    EXPECT_FALSE(fs::exists(out_));
  }
}

// ---- SIGINT. ---------------------------------------------------------------------------------

// Ctrl-C part-way: the run stops at a frame boundary, finishes the outputs of the frames done
// (all parse and agree), says where it stopped, exits 130.
TEST_F(CliFailureTest, SigintStopsCleanlyAtAFrameBoundary) {
  // A long input that costs nothing to store: 8 textured frames, linked 600 times over.
  WriteFrames(dir_ / "src", 8, cv::Size(640, 480), 3);
  fs::create_directories(dir_ / "seq");
  for (int i = 0; i < 600; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    char from[32];
    std::snprintf(from, sizeof(from), "%06d.png", i % 8);
    fs::create_symlink(dir_ / "src" / from, dir_ / "seq" / name);
  }
  const fs::path err = dir_ / "stderr.txt";
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    // Only async-signal-safe calls between fork and exec: OpenCV may have started threads.
    const int err_fd = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int null_fd = open("/dev/null", O_RDONLY);
    if (err_fd < 0 || null_fd < 0 || dup2(err_fd, 2) < 0 || dup2(null_fd, 0) < 0) _exit(126);
    execl(FOEGROUND_CLI, FOEGROUND_CLI, "run", (dir_ / "seq").c_str(), "--out", out_.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Signal once a few frames are done rather than after a fixed delay, so a slow machine (or a
  // sanitizer build) still interrupts mid-run.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!fs::exists(out_ / "masks" / "000005.png") &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 130);
  const std::string text = ReadText(err);
  const std::string line = LastLine(text);
  EXPECT_NE(line.find("interrupted at frame "), std::string::npos) << text;
  const int stopped = FrameNumberIn(line);
  EXPECT_GE(stopped, 6) << line;
  EXPECT_LT(stopped, 600) << line;
  const RunOutputs o = ReadOutputs(out_, cv::Size(640, 480), /*video=*/true);
  EXPECT_EQ(o.frames, stopped);
}

}  // namespace
