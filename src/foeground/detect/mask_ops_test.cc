#include "foeground/detect/mask_ops.h"

#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace foeground {
namespace {

// A mostly empty mask with a few blobs (discs, filled polygons, single pixels) at odd and even
// offsets, some touching the frame's edges: what the classifier's sparse masks look like.
cv::Mat BlobMask(cv::Size size, unsigned seed, int blobs) {
  cv::Mat mask = cv::Mat::zeros(size, CV_8UC1);
  cv::RNG rng(seed);
  for (int b = 0; b < blobs; ++b) {
    const cv::Point c(rng.uniform(-10, size.width + 10), rng.uniform(-10, size.height + 10));
    switch (rng.uniform(0, 3)) {
      case 0:
        cv::circle(mask, c, rng.uniform(1, 30), 255, cv::FILLED);
        break;
      case 1: {
        std::vector<cv::Point> poly;
        for (int k = 0; k < 5; ++k) {
          poly.push_back(c + cv::Point(rng.uniform(-40, 40), rng.uniform(-40, 40)));
        }
        cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{poly}, 255);
        break;
      }
      default:
        if (cv::Rect(0, 0, size.width, size.height).contains(c)) mask.at<unsigned char>(c) = 255;
    }
  }
  return mask;
}

TEST(MaskOps, DilationEqualsOpenCvOverTheWholeFrame) {
  const cv::Size size(321, 203);
  for (int radius : {1, 4, 12}) {
    const cv::Mat k =
        cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * radius + 1, 2 * radius + 1});
    for (unsigned seed = 1; seed <= 30; ++seed) {
      const cv::Mat mask = BlobMask(size, seed, seed % 6);  // 0 blobs too
      cv::Mat expected, got;
      cv::dilate(mask, expected, k);
      DilateNearSetPixels(mask, k, &got);
      ASSERT_EQ(got.size(), mask.size());
      EXPECT_EQ(cv::countNonZero(expected != got), 0) << "radius " << radius << " seed " << seed;
    }
  }
  cv::Mat out;
  EXPECT_THROW(
      DilateNearSetPixels(cv::Mat::zeros(10, 10, CV_8UC1), cv::Mat::ones(4, 4, CV_8U), &out),
      std::invalid_argument);
}

TEST(MaskOps, ComponentsInTheBoxAreTheWholeFramesInTheSameOrder) {
  BoxedComponents got;  // reused across calls, as the classifier does
  // A box without a background pixel (OpenCV leaves the background's left / top at INT_MAX).
  cv::Mat full = cv::Mat::zeros(100, 120, CV_8UC1);
  full(cv::Rect(10, 20, 30, 40)).setTo(255);
  LabelComponentsInBox(full, &got);
  ASSERT_EQ(got.count, 2);
  EXPECT_EQ(got.Bounds(1), cv::Rect(10, 20, 30, 40));
  EXPECT_EQ(got.Area(1), 30 * 40);
  EXPECT_EQ(got.LabelAt({10, 20}), 1);
  EXPECT_EQ(got.LabelAt({9, 20}), 0);
  LabelComponentsInBox(cv::Mat::zeros(100, 120, CV_8UC1), &got);
  EXPECT_EQ(got.count, 1);
  EXPECT_EQ(got.LabelAt({10, 20}), 0);
  for (const cv::Size size : {cv::Size(321, 203), cv::Size(640, 360)}) {
    for (unsigned seed = 1; seed <= 40; ++seed) {
      const cv::Mat mask = BlobMask(size, 100 + seed, seed % 9);
      cv::Mat labels, stats, centroids;
      const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
      LabelComponentsInBox(mask, &got);
      const std::string where = std::to_string(size.width) + " seed " + std::to_string(seed);
      ASSERT_EQ(got.count, n) << where;
      for (int c = 1; c < n; ++c) {
        EXPECT_EQ(got.Bounds(c), cv::Rect(stats.at<int>(c, 0), stats.at<int>(c, 1),
                                          stats.at<int>(c, 2), stats.at<int>(c, 3)))
            << where << " label " << c;
        EXPECT_EQ(got.Area(c), stats.at<int>(c, cv::CC_STAT_AREA)) << where << " label " << c;
      }
      int wrong = 0;
      for (int y = 0; y < size.height; ++y) {
        for (int x = 0; x < size.width; ++x) {
          wrong += got.LabelAt({x, y}) != labels.at<int>(y, x);
        }
      }
      EXPECT_EQ(wrong, 0) << where;
    }
  }
}

}  // namespace
}  // namespace foeground
