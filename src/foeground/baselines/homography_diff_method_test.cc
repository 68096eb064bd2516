#include "foeground/baselines/homography_diff_method.h"

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "foeground/baselines/test_scene.h"

namespace foeground {
namespace {

using test_scene::Coverage;
using test_scene::Measure;
using test_scene::MovingSquareScene;
using test_scene::MovingSquareSceneOptions;
using test_scene::SquareRegion;

class HomographyDiffEstimatorTest
    : public ::testing::TestWithParam<HomographyDiffOptions::Estimator> {};

TEST_P(HomographyDiffEstimatorTest, FindsTheSquareOnATranslatingBackground) {
  const MovingSquareScene scene;
  HomographyDiffOptions options;
  options.estimator = GetParam();
  HomographyDiffMethod method(options);
  const cv::Mat first = method.Apply(scene.Frame(0));
  EXPECT_EQ(cv::countNonZero(first), 0);
  for (int t = 1; t < 12; ++t) {
    SCOPED_TRACE("frame " + std::to_string(t));
    const cv::Mat mask = method.Apply(scene.Frame(t));
    ASSERT_EQ(mask.size(), scene.options().size);
    ASSERT_EQ(mask.type(), CV_8UC1);
    // The background moves by -shift; corners on the square are the minority RANSAC rejects.
    const cv::Mat& h = method.last_homography();
    ASSERT_FALSE(h.empty());
    EXPECT_NEAR(h.at<double>(0, 2), -scene.options().background_shift_px.x, 0.1);
    EXPECT_NEAR(h.at<double>(1, 2), -scene.options().background_shift_px.y, 0.1);
    EXPECT_NEAR(h.at<double>(0, 0), 1.0, 1e-3);
    EXPECT_NEAR(h.at<double>(1, 1), 1.0, 1e-3);
    if (t < 2) continue;
    const Coverage c = Measure(mask, SquareRegion(scene, {t, t - 1}));
    EXPECT_GT(c.recall, 0.6);
    EXPECT_LT(c.false_positive_rate, 0.02);
  }
}

INSTANTIATE_TEST_SUITE_P(Estimators, HomographyDiffEstimatorTest,
                         ::testing::Values(HomographyDiffOptions::Estimator::kRansac,
                                           HomographyDiffOptions::Estimator::kMagsac),
                         [](const auto& info) {
                           return info.param == HomographyDiffOptions::Estimator::kRansac
                                      ? "Ransac"
                                      : "Magsac";
                         });

TEST(HomographyDiffMethod, WithoutCompensationTheBackgroundLightsUp) {
  // The same differencing against the UNwarped previous frame: shows that the test above
  // measures the compensation, not a lucky threshold.
  const MovingSquareScene scene;
  const cv::Mat a = scene.Frame(4), b = scene.Frame(5);
  cv::Mat ga, gb, diff, mask;
  cv::cvtColor(a, ga, cv::COLOR_BGR2GRAY);
  cv::cvtColor(b, gb, cv::COLOR_BGR2GRAY);
  cv::GaussianBlur(ga, ga, cv::Size(0, 0), 1.0);
  cv::GaussianBlur(gb, gb, cv::Size(0, 0), 1.0);
  cv::absdiff(ga, gb, diff);
  cv::threshold(diff, mask, HomographyDiffOptions().diff_threshold, 255, cv::THRESH_BINARY);
  EXPECT_GT(Measure(mask, SquareRegion(scene, {5, 4})).false_positive_rate, 0.1);
}

TEST(HomographyDiffMethod, IgnoresTheBorderTheWarpLeavesUndefined) {
  // A large shift leaves a wide strip of frame t with no pixels of frame t-1; the black fill
  // would differ from the texture there.
  MovingSquareSceneOptions o;
  o.background_shift_px = {-9.0, 0.0};  // content moves right: the strip is on the left
  const MovingSquareScene scene(o);
  HomographyDiffMethod method;
  method.Apply(scene.Frame(0));
  const cv::Mat mask = method.Apply(scene.Frame(1));
  ASSERT_FALSE(method.last_homography().empty());
  EXPECT_EQ(cv::countNonZero(mask(cv::Rect(0, 0, 12, mask.rows))), 0);
}

TEST(HomographyDiffMethod, TooFewFeaturesGiveAnAllZeroMask) {
  // A uniform frame has no corners; the next, textured frame cannot be compensated.
  const cv::Size size(320, 240);
  HomographyDiffMethod method;
  const cv::Mat flat(size, CV_8UC3, cv::Scalar(90, 90, 90));
  EXPECT_EQ(cv::countNonZero(method.Apply(flat)), 0);
  cv::Mat textured;
  cv::cvtColor(test_scene::SmoothTexture(size, 2.0, 5), textured, cv::COLOR_GRAY2BGR);
  const cv::Mat mask = method.Apply(textured);
  EXPECT_EQ(mask.size(), size);
  EXPECT_EQ(mask.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(mask), 0);
  EXPECT_EQ(method.last_num_tracked(), 0);
  EXPECT_TRUE(method.last_homography().empty());
}

TEST(HomographyDiffMethod, RejectsBadFrames) {
  HomographyDiffMethod method;
  EXPECT_THROW(method.Apply(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(method.Apply(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
  method.Apply(cv::Mat(20, 30, CV_8UC3, cv::Scalar(0, 0, 0)));
  EXPECT_THROW(method.Apply(cv::Mat(20, 31, CV_8UC3, cv::Scalar(0, 0, 0))), std::invalid_argument);
}

TEST(HomographyDiffOptions, CheckNamesTheField) {
  HomographyDiffOptions o;
  o.min_features = 3;
  try {
    o.Check();
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("min_features"), std::string::npos) << e.what();
  }
  o = HomographyDiffOptions();
  o.diff_threshold = 255;
  EXPECT_THROW(HomographyDiffMethod{o}, std::invalid_argument);
  o = HomographyDiffOptions();
  o.lk_window_px = 20;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  EXPECT_NO_THROW(HomographyDiffOptions().Check());
}

}  // namespace
}  // namespace foeground
