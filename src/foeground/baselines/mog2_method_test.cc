#include "foeground/baselines/mog2_method.h"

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

constexpr int kWarmup = 20;

TEST(Mog2Method, FrameZeroIsAllZero) {
  const MovingSquareScene scene;
  Mog2Method method;
  EXPECT_EQ(method.name(), "mog2");
  const cv::Mat mask = method.Apply(scene.Frame(0));
  EXPECT_EQ(mask.size(), scene.options().size);
  EXPECT_EQ(mask.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(mask), 0);
}

TEST(Mog2Method, WarmupFramesAreAllZero) {
  const MovingSquareScene scene;
  Mog2Options o;
  o.warmup_frames = 5;
  Mog2Method method(o);
  for (int t = 0; t < 5; ++t) EXPECT_EQ(cv::countNonZero(method.Apply(scene.Frame(t))), 0) << t;
  // Past the warm-up the square (on a learnt background) is foreground again.
  EXPECT_GT(cv::countNonZero(method.Apply(scene.Frame(5))), 0);
}

TEST(Mog2Method, FindsTheSquareOnAStaticBackground) {
  MovingSquareSceneOptions o;
  o.background_shift_px = {0.0, 0.0};
  o.square_velocity_px = {4.0, 1.5};
  const MovingSquareScene scene(o);
  Mog2Method method;
  for (int t = 0; t < kWarmup; ++t) method.Apply(scene.Frame(t));
  for (int t = kWarmup; t < kWarmup + 10; ++t) {
    SCOPED_TRACE("frame " + std::to_string(t));
    const Coverage c = Measure(method.Apply(scene.Frame(t)), SquareRegion(scene, {t}));
    EXPECT_GT(c.recall, 0.6);
    EXPECT_LT(c.false_positive_rate, 0.02);
  }
}

TEST(Mog2Method, ATranslatingBackgroundIsMostlyForeground) {
  // The reason MOG2 is the wrong tool on a vehicle: each pixel is compared with its own past, and
  // on a moving camera that past is other scenery.
  const MovingSquareScene scene;
  Mog2Method method;
  for (int t = 0; t < kWarmup; ++t) method.Apply(scene.Frame(t));
  double sum = 0.0;
  const int n = 10;
  for (int t = kWarmup; t < kWarmup + n; ++t) {
    sum += Measure(method.Apply(scene.Frame(t)), SquareRegion(scene, {t})).false_positive_rate;
  }
  EXPECT_GT(sum / n, 0.2);
}

TEST(Mog2Method, ShadowsAreNotMoving) {
  // A static colour texture, then a rectangle darkened to 70 %: same chroma, lower brightness is
  // what MOG2's shadow test (tau = 0.5) labels 127, which Apply() must map to 0.
  const cv::Size size(320, 240);
  std::vector<cv::Mat> channels;
  for (unsigned c = 0; c < 3; ++c) {
    cv::Mat t = test_scene::SmoothTexture(size, 3.0, 10 + c);
    t.convertTo(t, CV_8U, 0.6, 60);  // keep away from 0 so darkening preserves chroma
    channels.push_back(t);
  }
  cv::Mat background;
  cv::merge(channels, background);
  cv::Mat shadowed = background.clone();
  const cv::Rect shadow(100, 80, 120, 80);
  shadowed(shadow).convertTo(shadowed(shadow), CV_8U, 0.7);
  for (bool detect_shadows : {true, false}) {
    SCOPED_TRACE(detect_shadows ? "detect_shadows" : "no shadow detection");
    Mog2Options o;
    o.detect_shadows = detect_shadows;
    Mog2Method method(o);
    for (int t = 0; t < kWarmup; ++t) method.Apply(background);
    const cv::Mat mask = method.Apply(shadowed);
    const double in_shadow = cv::countNonZero(mask(shadow)) / static_cast<double>(shadow.area());
    if (detect_shadows) {
      EXPECT_LT(in_shadow, 0.05);
    } else {
      EXPECT_GT(in_shadow, 0.9);
    }
    // Only 0 and 255, never 127.
    EXPECT_EQ(cv::countNonZero(mask == 127), 0);
  }
}

TEST(Mog2Method, RejectsBadFrames) {
  Mog2Method method;
  EXPECT_THROW(method.Apply(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
  method.Apply(cv::Mat(20, 30, CV_8UC3, cv::Scalar(0, 0, 0)));
  EXPECT_THROW(method.Apply(cv::Mat(21, 30, CV_8UC3, cv::Scalar(0, 0, 0))), std::invalid_argument);
}

TEST(Mog2Options, CheckNamesTheField) {
  Mog2Options o;
  o.var_threshold = 0.0;
  try {
    Mog2Method method(o);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("var_threshold"), std::string::npos) << e.what();
  }
  o = Mog2Options();
  o.warmup_frames = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  EXPECT_NO_THROW(Mog2Options().Check());
}

}  // namespace
}  // namespace foeground
