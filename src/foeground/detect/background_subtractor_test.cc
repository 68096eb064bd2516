#include "foeground/detect/background_subtractor.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace foeground {
namespace {

const std::string kClip =
    std::string(FOEGROUND_SOURCE_DIR) + "/data/udacity-highway/test_video.mp4";

// The same loop a user has for MOG2 runs with our subtractor, and gives exactly the Pipeline's
// masks.
TEST(BackgroundSubtractor, DropInForMog2Loop) {
  Camera camera = Camera::Approximate(1280, 720);
  PipelineOptions options;
  std::vector<cv::Ptr<cv::BackgroundSubtractor>> subtractors = {
      cv::createBackgroundSubtractorMOG2(), CreateBackgroundSubtractor(camera, options)};
  Pipeline reference(camera, std::nullopt, std::nullopt, {1280, 720}, options);
  cv::VideoCapture video(kClip);
  ASSERT_TRUE(video.isOpened());
  cv::Mat frame, mask;
  int n = 0, moving_pixels = 0;
  while (video.read(frame) && n < 8) {
    const FrameResult expected = reference.Process(frame);
    for (auto& sub : subtractors) {
      sub->apply(frame, mask);
      ASSERT_EQ(mask.size(), frame.size());
      ASSERT_EQ(mask.type(), CV_8UC1);
    }
    // `mask` now holds ours (last in the list).
    EXPECT_EQ(cv::countNonZero(mask != expected.mask), 0) << "frame " << n;
    if (n == 0) EXPECT_EQ(cv::countNonZero(mask), 0);
    moving_pixels += cv::countNonZero(mask);
    ++n;
  }
  EXPECT_EQ(n, 8);
  EXPECT_GT(moving_pixels, 0);  // the clip has cars moving ahead
  cv::Mat background;
  subtractors.back()->getBackgroundImage(background);
  EXPECT_EQ(background.size(), frame.size());
}

TEST(BackgroundSubtractor, FrameOfAnotherSizeThrows) {
  auto sub = CreateBackgroundSubtractor(Camera::Approximate(64, 48));
  cv::Mat mask;
  sub->apply(cv::Mat(48, 64, CV_8UC3, cv::Scalar(10, 20, 30)), mask);
  EXPECT_THROW(sub->apply(cv::Mat(50, 64, CV_8UC3, cv::Scalar(0, 0, 0)), mask), cv::Exception);
}

}  // namespace
}  // namespace foeground
