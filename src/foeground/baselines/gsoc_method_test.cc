#include "foeground/baselines/gsoc_method.h"

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "foeground/baselines/test_scene.h"

namespace foeground {
namespace {

using test_scene::MovingSquareScene;
using test_scene::MovingSquareSceneOptions;

TEST(GsocMethod, ReturnsABinaryMaskOfTheFrameSizeForEveryFrame) {
  MovingSquareSceneOptions o;
  o.size = cv::Size(320, 180);  // GSOC's motion compensation is slow: keep the test short
  o.square_side_px = 40;
  o.square_start_px = {60.0, 60.0};
  o.square_velocity_px = {4.0, 1.0};
  const MovingSquareScene scene(o);
  GsocMethod method;
  EXPECT_EQ(method.name(), "gsoc-mc");
  for (int t = 0; t < 15; ++t) {
    SCOPED_TRACE("frame " + std::to_string(t));
    const cv::Mat mask = method.Apply(scene.Frame(t));
    ASSERT_EQ(mask.size(), o.size);
    ASSERT_EQ(mask.type(), CV_8UC1);
    EXPECT_EQ(cv::countNonZero(mask), cv::countNonZero(mask == 255));  // only 0 and 255
    if (t == 0) EXPECT_EQ(cv::countNonZero(mask), 0);
  }
}

TEST(GsocMethod, WarmupFramesAreAllZero) {
  const MovingSquareScene scene(MovingSquareSceneOptions{
      cv::Size(160, 120), {1.0, 0.0}, 3.0, 30, {20.0, 20.0}, {5.0, 3.0}, 1.5, 3});
  GsocOptions o;
  o.warmup_frames = 4;
  GsocMethod method(o);
  for (int t = 0; t < 4; ++t) {
    const cv::Mat mask = method.Apply(scene.Frame(t));
    EXPECT_EQ(mask.size(), cv::Size(160, 120));
    EXPECT_EQ(cv::countNonZero(mask), 0) << t;
  }
}

TEST(GsocOptions, CheckNamesTheField) {
  GsocOptions o;
  o.blinking_suppression_decay = 1.0f;
  try {
    GsocMethod method(o);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("blinking_suppression_decay"), std::string::npos)
        << e.what();
  }
  o = GsocOptions();
  o.num_samples = 1;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  EXPECT_NO_THROW(GsocOptions().Check());
}

}  // namespace
}  // namespace foeground
