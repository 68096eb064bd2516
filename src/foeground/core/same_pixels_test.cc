#include "foeground/core/same_pixels.h"

#include <gtest/gtest.h>

namespace foeground {
namespace {

TEST(SamePixels, ComparesSizeTypeAndEveryByte) {
  cv::Mat a(7, 9, CV_8UC3);
  cv::randu(a, 0, 256);
  EXPECT_TRUE(SamePixels(a, a));          // the same buffer
  EXPECT_TRUE(SamePixels(a, a.clone()));  // another buffer, the same bytes
  // A region of a larger image: another row stride, the same pixels.
  cv::Mat big(12, 15, CV_8UC3, cv::Scalar(1, 2, 3));
  a.copyTo(big(cv::Rect(4, 3, 9, 7)));
  EXPECT_TRUE(SamePixels(a, big(cv::Rect(4, 3, 9, 7))));
  cv::Mat changed = a.clone();
  changed.at<cv::Vec3b>(6, 8)[2] ^= 1;  // the last byte of the last row
  EXPECT_FALSE(SamePixels(a, changed));
  EXPECT_FALSE(SamePixels(a, a.rowRange(0, 6)));
  cv::Mat other_type;
  a.convertTo(other_type, CV_16UC3);
  EXPECT_FALSE(SamePixels(a, other_type));
}

}  // namespace
}  // namespace foeground
