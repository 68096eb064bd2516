#include "foeground/baselines/foeground_method.h"

#include <stdexcept>

#include <gtest/gtest.h>

#include "foeground/baselines/test_scene.h"

namespace foeground {
namespace {

TEST(FoegroundMethod, WrapsThePipeline) {
  const test_scene::MovingSquareScene scene;
  const cv::Size size = scene.options().size;
  FoegroundMethod method(Camera::Approximate(size.width, size.height), std::nullopt, std::nullopt,
                         size);
  EXPECT_EQ(method.name(), "foeground-geometric");  // the default mode
  const cv::Mat first = method.Apply(scene.Frame(0));
  EXPECT_EQ(first.size(), size);
  EXPECT_EQ(first.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(first), 0);
  for (int t = 1; t < 4; ++t) {
    const cv::Mat mask = method.Apply(scene.Frame(t));
    EXPECT_EQ(mask.size(), size);
    EXPECT_EQ(mask.type(), CV_8UC1);
    // The adapter returns the pipeline's own mask, not a copy of something else.
    EXPECT_EQ(method.last_result().frame_index, t);
    EXPECT_EQ(cv::countNonZero(mask != method.last_result().mask), 0);
    EXPECT_FALSE(method.last_result().vectors.empty());
  }
}

TEST(FoegroundMethod, RejectsAFrameOfAnotherSize) {
  FoegroundMethod method(Camera::Approximate(64, 48), std::nullopt, std::nullopt, {64, 48});
  EXPECT_THROW(method.Apply(cv::Mat(48, 65, CV_8UC3, cv::Scalar(0, 0, 0))), std::invalid_argument);
  EXPECT_THROW(method.Apply(cv::Mat(48, 64, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
}

}  // namespace
}  // namespace foeground
