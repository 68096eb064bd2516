#include "foeground/core/gray.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace foeground {
namespace {

// BGR and BGRA through cv::cvtColor's weights (not a channel's copy: a blue-only image is dark),
// a one-channel frame copied into a buffer of its own, and a buffer reused when it fits.
TEST(ToGray, ConvertsColourAndCopiesGray) {
  cv::Mat bgr(8, 8, CV_8UC3);
  cv::randu(bgr, 0, 256);
  cv::Mat expected, gray;
  cv::cvtColor(bgr, expected, cv::COLOR_BGR2GRAY);
  ToGray(bgr, &gray);
  ASSERT_EQ(gray.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(gray, expected, cv::NORM_INF), 0.0);
  const uchar* buffer = gray.data;
  ToGray(bgr, &gray);
  EXPECT_EQ(gray.data, buffer);

  const cv::Mat blue(4, 4, CV_8UC3, cv::Scalar(200, 0, 0));
  ToGray(blue, &gray);
  EXPECT_EQ(gray.at<uchar>(0, 0), 23);  // 0.114 * 200

  cv::Mat bgra;
  cv::cvtColor(bgr, bgra, cv::COLOR_BGR2BGRA);
  ToGray(bgra, &gray);
  EXPECT_EQ(cv::norm(gray, expected, cv::NORM_INF), 0.0);

  cv::Mat copy;
  ToGray(expected, &copy);
  EXPECT_EQ(cv::norm(copy, expected, cv::NORM_INF), 0.0);
  EXPECT_NE(copy.data, expected.data);
}

}  // namespace
}  // namespace foeground
