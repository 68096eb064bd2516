#include "foeground/eval/compare.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "foeground/io/calibration.h"
#include "foeground/io/frame_source.h"
#include "foeground/synth/synth.h"

namespace foeground::eval {
namespace {
namespace fs = std::filesystem;

constexpr int kFrames = 8;

// A metric is either in [lo, hi] or NaN, and NaN only where its denominator is zero.
void ExpectRatioOrUndefined(double value, std::int64_t denominator, const std::string& what,
                            double hi = 1.0) {
  if (denominator == 0) {
    EXPECT_TRUE(std::isnan(value)) << what;
  } else {
    EXPECT_GE(value, 0.0) << what;
    EXPECT_LE(value, hi) << what;
  }
}

// One tiny `straight` sequence on disk, shared by the tests of this file.
class CompareTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("foeground_compare_test_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    synth::SynthOptions o;
    o.scenario = "straight";
    o.out_dir = dir_.string();
    o.frames = kFrames;
    o.width = 240;
    o.height = 135;
    const synth::SynthResult r = synth::WriteSynthSequence(o);
    ASSERT_TRUE(r.success) << r.error;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static CompareOptions Options() {
    CompareOptions o;
    o.gt_dir = dir_.string();
    o.camera = LoadCalibration((dir_ / "calib.yaml").string()).camera;
    return o;
  }
  static CompareReport Run(const CompareOptions& o) {
    std::unique_ptr<FrameSource> source = FrameSource::Open((dir_ / "frames").string());
    return Compare(o, *source);
  }

  static fs::path dir_;
};
fs::path CompareTest::dir_;

TEST_F(CompareTest, EveryMethodGetsAScoredTimedRow) {
  CompareOptions o = Options();
  int progress_calls = 0;
  o.progress = [&](int done) { EXPECT_EQ(done, ++progress_calls); };
  const CompareReport r = Run(o);
  ASSERT_TRUE(r.success) << r.error;
  EXPECT_EQ(progress_calls, kFrames);
  EXPECT_EQ(r.frames_processed, kFrames);
  EXPECT_EQ(r.frames_scored, kFrames);
  EXPECT_EQ(r.frames_without_gt, 0);
  EXPECT_EQ(r.gt_frames_not_processed, 0);
  EXPECT_FALSE(r.approximate_camera);
  EXPECT_EQ(r.frame_size, cv::Size(240, 135));
  ASSERT_EQ(r.rows.size(), CompareMethodNames().size());
  for (size_t i = 0; i < r.rows.size(); ++i) {
    const CompareRow& row = r.rows[i];
    EXPECT_EQ(row.method, CompareMethodNames()[i]);  // requested order
    // Every pixel that is not in the 170 band is counted, on every frame, for every method.
    EXPECT_EQ(row.counts.total(), r.rows[0].counts.total()) << row.method;
    EXPECT_GT(row.counts.total(), static_cast<std::int64_t>(kFrames) * 240 * 135 * 9 / 10);
    EXPECT_GT(row.counts.tp + row.counts.fn, 0) << "the scene has moving objects";
    const CdnetMetrics& m = row.metrics;
    ExpectRatioOrUndefined(m.recall, row.counts.tp + row.counts.fn, row.method + " recall");
    ExpectRatioOrUndefined(m.precision, row.counts.tp + row.counts.fp, row.method + " precision");
    ExpectRatioOrUndefined(m.pwc, row.counts.total(), row.method + " pwc", 100.0);
    if (row.counts.tp > 0) {
      EXPECT_GE(m.f_measure, 0.0);
      EXPECT_LE(m.f_measure, 1.0);
    } else {
      // F is 0 (precision defined, recall 0) or NaN (nothing predicted); never out of range.
      EXPECT_TRUE(std::isnan(m.f_measure) || m.f_measure == 0.0) << row.method;
    }
    EXPECT_GT(row.ms_per_frame, 0.0) << row.method;
    EXPECT_NEAR(row.ms_per_frame * kFrames, row.total_ms, 1e-9);
    ASSERT_EQ(row.frames.size(), static_cast<size_t>(kFrames));
    double sum = 0.0;
    for (const CompareFrame& f : row.frames) sum += f.ms;
    EXPECT_NEAR(sum, row.total_ms, 1e-6);
    // Frame 0 mask is all zero by every method's contract: no TP and no FP there.
    EXPECT_EQ(row.frames[0].counts.tp + row.frames[0].counts.fp, 0) << row.method;
    // FOE and speed errors exist exactly for our modes (the sequence has truth.jsonl).
    const bool ours = row.method == "geometric" || row.method == "paper";
    EXPECT_EQ(row.ego.has_value(), ours) << row.method;
    if (ours) {
      EXPECT_EQ(row.name, "foeground-" + row.method);
      EXPECT_GT(row.ego->foe_frames, 0) << row.method;
      EXPECT_GE(row.ego->foe_median_px, 0.0);
      EXPECT_GT(row.ego->speed_frames, 0) << "calib.yaml has height and fps";
    } else {
      EXPECT_EQ(row.name, row.method);
    }
  }
  const std::string table = FormatCompareReport(r);
  for (const std::string& name : CompareMethodNames()) {
    EXPECT_NE(table.find("\n" + name + " "), std::string::npos) << table;
  }
  const nlohmann::json j = CompareReportToJson(r);
  ASSERT_EQ(j.at("methods").size(), r.rows.size());
  EXPECT_EQ(j.at("methods")[0].at("per_frame").size(), static_cast<size_t>(kFrames));
  EXPECT_TRUE(j.at("methods")[0].contains("foe"));
  EXPECT_FALSE(j.at("methods")[2].contains("foe"));
}

TEST_F(CompareTest, CountsEqualEvalOfTheSameMethodsMasks) {
  // mog2 is deterministic: run it alone, write its masks as `foeground run` would, score them
  // with EvaluateMasks, and expect exactly compare's counts.
  CompareOptions o = Options();
  o.methods = {"mog2"};
  const CompareReport r = Run(o);
  ASSERT_TRUE(r.success) << r.error;
  ASSERT_EQ(r.rows.size(), 1u);
  const fs::path pred = dir_ / "pred-mog2";
  fs::create_directories(pred / "masks");
  std::unique_ptr<MaskMethod> mog2 = CreateMaskMethod("mog2");
  std::unique_ptr<FrameSource> source = FrameSource::Open((dir_ / "frames").string());
  cv::Mat frame;
  for (int i = 0; source->Read(&frame); ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "masks/%06d.png", i);
    ASSERT_TRUE(cv::imwrite((pred / name).string(), mog2->Apply(frame)));
  }
  const MaskEvaluation e = EvaluateMasks(FindPrediction(pred.string()), FindGroundTruth(o.gt_dir));
  ASSERT_TRUE(e.success);
  EXPECT_EQ(e.frames_missing_prediction, 0);
  EXPECT_EQ(r.rows[0].counts.tp, e.counts.tp);
  EXPECT_EQ(r.rows[0].counts.fp, e.counts.fp);
  EXPECT_EQ(r.rows[0].counts.tn, e.counts.tn);
  EXPECT_EQ(r.rows[0].counts.fn, e.counts.fn);
  EXPECT_GT(e.counts.fp, 0) << "mog2 on a moving camera flags static scenery";
}

TEST_F(CompareTest, KeepsTheRequestedOrderAndStopsAtMaxFrames) {
  // Rows follow the request; frames after the limit are reported as not processed rather
  // than scored as misses.
  CompareOptions o = Options();
  o.methods = {"homography-diff", "geometric"};
  o.max_frames = 5;
  const CompareReport r = Run(o);
  ASSERT_TRUE(r.success) << r.error;
  ASSERT_EQ(r.rows.size(), 2u);
  EXPECT_EQ(r.rows[0].method, "homography-diff");
  EXPECT_EQ(r.rows[1].method, "geometric");
  EXPECT_EQ(r.frames_processed, 5);
  EXPECT_EQ(r.frames_scored, 5);
  EXPECT_EQ(r.gt_frames_not_processed, kFrames - 5);
  for (const CompareRow& row : r.rows) {
    ASSERT_EQ(row.frames.size(), 5u);
    ConfusionCounts sum;
    for (const CompareFrame& f : row.frames) sum += f.counts;
    EXPECT_EQ(sum.tp, row.counts.tp);
    EXPECT_EQ(sum.fp, row.counts.fp);
    EXPECT_EQ(sum.tn, row.counts.tn);
    EXPECT_EQ(sum.fn, row.counts.fn);
  }
}

TEST_F(CompareTest, WithoutCalibrationUsesTheApproximateCamera) {
  CompareOptions o = Options();
  o.camera.reset();
  o.methods = {"paper"};
  o.max_frames = 3;
  const CompareReport r = Run(o);
  ASSERT_TRUE(r.success) << r.error;
  EXPECT_TRUE(r.approximate_camera);
  EXPECT_DOUBLE_EQ(r.camera.fx(), 240.0);  // Camera::Approximate: focal = width
  EXPECT_FALSE(r.camera_height_m.has_value());
  ASSERT_EQ(r.rows.size(), 1u);
  ASSERT_TRUE(r.rows[0].ego.has_value());
  EXPECT_EQ(r.rows[0].ego->speed_frames, 0);  // no speed without a real camera
}

TEST_F(CompareTest, UnknownMethodIsNamed) {
  CompareOptions o = Options();
  o.methods = {"mog2", "optical-magic"};
  try {
    Run(o);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("optical-magic"), std::string::npos) << e.what();
  }
  o.methods = {"mog2", "mog2"};
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o.methods = {};
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

TEST_F(CompareTest, MismatchedCalibrationAndMissingGroundTruthFail) {
  CompareOptions o = Options();
  o.methods = {"mog2"};
  o.camera = Camera::Approximate(960, 540);
  CompareReport r = Run(o);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.error.find("960x540"), std::string::npos) << r.error;
  EXPECT_TRUE(r.rows.empty());
  o = Options();
  o.gt_dir = (dir_ / "does-not-exist").string();
  r = Run(o);
  EXPECT_FALSE(r.success);
  EXPECT_FALSE(r.error.empty());
}

TEST(ParseMethodList, SplitsAndTrims) {
  EXPECT_EQ(ParseMethodList("mog2, paper ,geometric"),
            (std::vector<std::string>{"mog2", "paper", "geometric"}));
  EXPECT_EQ(ParseMethodList("gsoc-mc"), (std::vector<std::string>{"gsoc-mc"}));
  EXPECT_THROW(ParseMethodList(""), std::invalid_argument);
  EXPECT_THROW(ParseMethodList("mog2,,paper"), std::invalid_argument);
  EXPECT_THROW(ParseMethodList("mog2,"), std::invalid_argument);
  EXPECT_EQ(CompareMethodNames(),
            (std::vector<std::string>{"geometric", "paper", "mog2", "gsoc-mc", "homography-diff"}));
}

}  // namespace
}  // namespace foeground::eval
