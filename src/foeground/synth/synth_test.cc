#include "foeground/synth/synth.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

namespace foeground::synth {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const fs::path p = fs::path(FOEGROUND_BINARY_DIR) / "synth_test_out" / name;
  fs::remove_all(p);
  return p.string();
}

std::string ReadBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(SynthSequence, SameSeedGivesIdenticalBytesOtherSeedDiffers) {
  SynthOptions o;
  o.scenario = "oncoming";
  o.frames = 2;
  o.width = 192;
  o.height = 108;
  o.out_dir = TempDir("seed_a");
  ASSERT_TRUE(WriteSynthSequence(o).success);
  const std::string a = o.out_dir;
  o.out_dir = TempDir("seed_b");
  ASSERT_TRUE(WriteSynthSequence(o).success);
  const std::string b = o.out_dir;
  o.seed = 2;
  o.out_dir = TempDir("seed_c");
  ASSERT_TRUE(WriteSynthSequence(o).success);
  const std::string c = o.out_dir;
  for (const std::string f :
       {"frames/000001.png", "groundtruth/gt000001.png", "truth.jsonl", "calib.yaml"}) {
    const std::string bytes = ReadBytes(fs::path(a) / f);
    EXPECT_FALSE(bytes.empty()) << f;
    EXPECT_EQ(bytes, ReadBytes(fs::path(b) / f)) << f;
  }
  EXPECT_NE(ReadBytes(fs::path(a) / "frames/000001.png"),
            ReadBytes(fs::path(c) / "frames/000001.png"));
}

// Every scenario renders, and its files are consistent with each other: truth.jsonl parses,
// calib.yaml holds the intrinsics, the FOE equals the projection of the translation between
// the recorded poses and the boxes bound the ground-truth mask.
TEST(SynthSequence, EveryScenarioWritesConsistentFiles) {
  for (const std::string& name : ScenarioNames()) {
    SynthOptions o;
    o.scenario = name;
    o.frames = 3;
    o.width = 160;
    o.height = 90;
    o.out_dir = TempDir("all_" + name);
    const SynthResult r = WriteSynthSequence(o);
    ASSERT_TRUE(r.success) << name << ": " << r.error;
    EXPECT_EQ(r.frames_written, 3);
    const std::vector<FrameTruth> truth = ReadTruthJsonl(o.out_dir + "/truth.jsonl");
    ASSERT_EQ(truth.size(), 3u) << name;

    cv::FileStorage fs(o.out_dir + "/calib.yaml", cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened()) << name;
    EXPECT_EQ(static_cast<int>(fs["image_width"]), 160);
    EXPECT_EQ(static_cast<int>(fs["image_height"]), 90);
    EXPECT_DOUBLE_EQ(static_cast<double>(fs["camera_height"]), 1.5);
    EXPECT_DOUBLE_EQ(static_cast<double>(fs["fps"]), 20.0);
    cv::Mat k, dist;
    fs["camera_matrix"] >> k;
    fs["distortion_coefficients"] >> dist;
    ASSERT_EQ(k.rows, 3);
    EXPECT_DOUBLE_EQ(k.at<double>(0, 0), 128.0);
    EXPECT_DOUBLE_EQ(k.at<double>(0, 2), 79.5);
    EXPECT_EQ(dist.total(), 5u);
    EXPECT_EQ(cv::countNonZero(dist), 0);
    Camera cam;
    cam.width = 160;
    cam.height = 90;
    for (int rr = 0; rr < 3; ++rr) {
      for (int cc = 0; cc < 3; ++cc) cam.K(rr, cc) = k.at<double>(rr, cc);
    }

    EXPECT_FALSE(truth[0].foe.has_value()) << name;
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(truth[i].frame, i);
      ASSERT_TRUE(truth[i].has_camera);
      const cv::Mat gt = cv::imread(o.out_dir + "/groundtruth/gt00000" + std::to_string(i) + ".png",
                                    cv::IMREAD_UNCHANGED);
      ASSERT_EQ(gt.type(), CV_8U) << name;
      const cv::Mat frame = cv::imread(o.out_dir + "/frames/00000" + std::to_string(i) + ".png",
                                       cv::IMREAD_UNCHANGED);
      ASSERT_EQ(frame.type(), CV_8UC3) << name;
      EXPECT_EQ(frame.cols, 160);
      for (const ObjectTruth& ob : truth[i].objects) {
        const cv::Rect box(ob.x, ob.y, ob.w, ob.h);
        EXPECT_GT(cv::countNonZero(gt(box) == 255), 0) << name;
      }
      if (i == 0) continue;
      const Eigen::Vector3d t =
          truth[i - 1].camera.R_wc.transpose() * (truth[i].camera.t_wc - truth[i - 1].camera.t_wc);
      if (t.norm() < kMinFoeTranslationM) {
        EXPECT_FALSE(truth[i].foe.has_value()) << name;
        continue;
      }
      ASSERT_TRUE(truth[i].foe.has_value()) << name;
      EXPECT_EQ(truth[i].reverse, t.z() < 0) << name;
      EXPECT_NEAR((cam.Project(t) - *truth[i].foe).norm(), 0.0, 1e-6) << name;
      EXPECT_NEAR(*truth[i].speed_kmh, t.norm() * 20.0 * 3.6, 1e-9) << name;
    }
    EXPECT_EQ(truth[1].reverse, name == "reverse") << name;
  }
}

// Each scenario keeps at least one moving object in view for most of a default-length
// sequence (checked on the object-id images only, which are cheap).
TEST(SynthSequence, MovingObjectsAreVisibleInMostFrames) {
  for (const std::string& name : ScenarioNames()) {
    SynthOptions o;
    o.scenario = name;
    o.width = 160;
    o.height = 90;
    const SynthSequence seq(o);
    int visible = 0, total = 0;
    for (int i = 0; i < seq.size(); i += 3, ++total) {
      visible += cv::countNonZero(seq.Renderer(i).RenderObjectIds()) > 20;
    }
    EXPECT_GE(visible, total * 7 / 10) << name << ": " << visible << "/" << total;
  }
}

TEST(SynthOptions, CheckRejectsBadValues) {
  SynthOptions o;
  o.scenario = "nope";
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = SynthOptions();
  o.frames = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = SynthOptions();
  o.fps = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = SynthOptions();
  EXPECT_THROW(WriteSynthSequence(o), std::invalid_argument);  // no out_dir
}

TEST(SynthSequence, ReportsUnwritableOutput) {
  SynthOptions o;
  o.frames = 1;
  o.width = 32;
  o.height = 18;
  o.out_dir = "/proc/foeground_cannot_write_here";
  const SynthResult r = WriteSynthSequence(o);
  EXPECT_FALSE(r.success);
  EXPECT_FALSE(r.error.empty());
}

}  // namespace
}  // namespace foeground::synth
