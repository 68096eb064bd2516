#include "foeground/io/run_writer.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "foeground/io/file_size_limit.h"

namespace foeground {
namespace {

namespace fs = std::filesystem;

const cv::Size kSize(320, 240);

// Frame `index` with `n_vectors` labelled vectors; `noisy_mask` makes its PNG large (random
// pixels do not compress), an empty mask gives a PNG of a few hundred bytes.
FrameResult MakeResult(int index, int n_vectors, bool noisy_mask) {
  FrameResult r;
  r.frame_index = index;
  cv::RNG rng(index + 1);
  for (int i = 0; i < n_vectors; ++i) {
    FlowVector v;
    v.track_id = 1000 * index + i;
    v.p0 = Eigen::Vector2d(rng.uniform(0.0, 320.0), rng.uniform(0.0, 240.0));
    v.p1 = v.p0 + Eigen::Vector2d(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
    r.vectors.push_back(v);
    r.labels.push_back(i % 3 == 0 ? VectorLabel::kMoving : VectorLabel::kStatic);
    r.p_moving.push_back(i % 3 == 0 ? 1.0 : 0.0);
  }
  r.mask = cv::Mat::zeros(kSize, CV_8UC1);
  if (noisy_mask) {
    rng.fill(r.mask, cv::RNG::UNIFORM, 0, 2);
    r.mask *= 255;
  }
  return r;
}

cv::Mat NoiseFrame(int index) {
  cv::Mat frame(kSize, CV_8UC3);
  cv::RNG(index + 7).fill(frame, cv::RNG::UNIFORM, 0, 256);
  return frame;
}

class RunWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("foeground_run_writer_" + std::to_string(getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  // Every file under the output folder, relative to it.
  std::vector<std::string> Files() const {
    std::vector<std::string> names;
    for (const auto& e : fs::recursive_directory_iterator(dir_)) {
      if (e.is_regular_file()) names.push_back(fs::relative(e.path(), dir_).string());
    }
    std::sort(names.begin(), names.end());
    return names;
  }

  // Writes frames 0..n-1 made by `make`, then finishes, under a file-size limit; returns the
  // first error. The writer is destroyed before returning, as when the error reaches main().
  std::string FailureOf(const RunWriterOptions& options, rlim_t limit, int n,
                        const std::function<FrameResult(int)>& make) {
    test_limits::FileSizeLimit guard(limit);
    if (!guard.ok()) return "cannot lower RLIMIT_FSIZE";
    try {
      RunWriter writer(dir_.string(), kSize, options);
      for (int i = 0; i < n; ++i) writer.Write(NoiseFrame(i), make(i));
      writer.Finish();
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "no error";
  }

  fs::path dir_;
};

RunWriterOptions Options(bool video, bool masks) {
  RunWriterOptions o;
  o.write_video = video;
  o.write_masks = masks;
  o.mode = "geometric";
  return o;
}

TEST_F(RunWriterTest, WritesEveryOutputAndLeavesNoTemporary) {
  {
    RunWriter writer(dir_.string(), kSize, Options(true, true));
    for (int i = 0; i < 5; ++i) writer.Write(NoiseFrame(i), MakeResult(i, 20, i == 3));
    writer.Finish();
  }
  EXPECT_EQ(Files(), (std::vector<std::string>{
                         "frames.jsonl", "masks/000000.png", "masks/000001.png", "masks/000002.png",
                         "masks/000003.png", "masks/000004.png", "overlay.mp4", "vectors.csv"}));
  cv::VideoCapture video(Path("overlay.mp4"), cv::CAP_FFMPEG);
  EXPECT_EQ(video.get(cv::CAP_PROP_FRAME_COUNT), 5);
  EXPECT_EQ(cv::countNonZero(cv::imread(Path("masks/000003.png"), cv::IMREAD_GRAYSCALE) !=
                             MakeResult(3, 20, true).mask),
            0);
}

// The disk fills while the video is written. cv::VideoWriter says nothing (its file is cut
// short, without an index); Finish() reads the video back, finds it incomplete and renames
// nothing.
TEST_F(RunWriterTest, VideoCutShortByAFullDiskGivesNoResult) {
  const std::string error =
      FailureOf(Options(true, false), 64 << 10, 12, [](int i) { return MakeResult(i, 5, false); });
  if (error == "cannot lower RLIMIT_FSIZE") GTEST_SKIP() << error;
  EXPECT_EQ(error.rfind(Path("overlay.mp4") + ": write failed (the encoder wrote ", 0), 0u)
      << error;
  EXPECT_EQ(Files(), std::vector<std::string>{}) << "no result file, no temporary";
}

// The disk fills at a mask: the masks written before it stay (each is complete), nothing else.
TEST_F(RunWriterTest, MaskWriteFailureKeepsTheMasksWrittenBefore) {
  const std::string error =
      FailureOf(Options(false, true), 4096, 6, [](int i) { return MakeResult(i, 5, i == 3); });
  if (error == "cannot lower RLIMIT_FSIZE") GTEST_SKIP() << error;
  EXPECT_EQ(error, Path("masks/000003.png") + ": write failed (File too large)");
  EXPECT_EQ(Files(),
            (std::vector<std::string>{"masks/000000.png", "masks/000001.png", "masks/000002.png"}));
}

// The disk fills while vectors.csv grows: the stream's failure is caught (in Write() or at
// Finish()), with the reason, and no result file is left.
TEST_F(RunWriterTest, VectorsWriteFailureGivesNoResult) {
  const std::string error = FailureOf(Options(false, false), 16 << 10, 10,
                                      [](int i) { return MakeResult(i, 500, false); });
  if (error == "cannot lower RLIMIT_FSIZE") GTEST_SKIP() << error;
  EXPECT_EQ(error, Path("vectors.csv") + ": write failed (File too large)");
  EXPECT_EQ(Files(), std::vector<std::string>{});
}

}  // namespace
}  // namespace foeground
