#include "foeground/core/area_resize.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

namespace foeground {
namespace {

cv::Mat RandomImage(cv::Size size, std::mt19937* rng) {
  cv::Mat image(size, CV_8UC1);
  std::uniform_int_distribution<int> level(0, 255);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) image.at<unsigned char>(y, x) = level(*rng);
  }
  return image;
}

// The same pixels as OpenCV's INTER_AREA, bit for bit, at the factors it reduces with its
// generic loop (non-integer on either axis) and at those it hands to OpenCV. The reductions of
// real footage among them: DAVIS 854x480 and KITTI 1242x375 to a quarter.
TEST(AreaResizer, SamePixelsAsOpenCvInterArea) {
  std::mt19937 rng(3);
  const cv::Size cases[][2] = {
      {{854, 480}, {213, 120}},  {{1242, 375}, {310, 93}}, {{960, 540}, {240, 135}},
      {{1280, 720}, {320, 180}}, {{101, 67}, {33, 22}},    {{100, 100}, {99, 7}},
      {{7, 5}, {3, 2}},          {{1000, 3}, {7, 1}},      {{64, 64}, {64, 30}},
      {{5, 9}, {5, 9}},          {{853, 479}, {1, 1}}};
  AreaResizer resizer;  // reused: its tables follow the sizes
  for (int rep = 0; rep < 2; ++rep) {
    for (const auto& c : cases) {
      const cv::Mat src = RandomImage(c[0], &rng);
      cv::Mat ours, theirs;
      resizer.Resize(src, c[1], &ours);
      cv::resize(src, theirs, c[1], 0, 0, cv::INTER_AREA);
      ASSERT_EQ(ours.size(), c[1]);
      ASSERT_EQ(ours.type(), CV_8UC1);
      EXPECT_EQ(cv::norm(ours, theirs, cv::NORM_INF), 0.0)
          << c[0].width << "x" << c[0].height << " -> " << c[1].width << "x" << c[1].height;
    }
  }
  // A smooth image too (random pixels hide rounding ties less well than ramps do).
  cv::Mat ramp(480, 854, CV_8UC1);
  for (int y = 0; y < ramp.rows; ++y) {
    for (int x = 0; x < ramp.cols; ++x) ramp.at<unsigned char>(y, x) = (x / 3 + y / 2) % 256;
  }
  cv::Mat ours, theirs;
  resizer.Resize(ramp, {213, 120}, &ours);
  cv::resize(ramp, theirs, {213, 120}, 0, 0, cv::INTER_AREA);
  EXPECT_EQ(cv::norm(ours, theirs, cv::NORM_INF), 0.0);
  // A region of interest (rows not contiguous) and the output given as the input.
  const cv::Mat big = RandomImage({900, 500}, &rng);
  const cv::Mat roi = big(cv::Rect(20, 10, 854, 480));
  resizer.Resize(roi, {213, 120}, &ours);
  cv::resize(roi, theirs, {213, 120}, 0, 0, cv::INTER_AREA);
  EXPECT_EQ(cv::norm(ours, theirs, cv::NORM_INF), 0.0);
  cv::Mat same = roi.clone();
  resizer.Resize(same, {213, 120}, &same);
  EXPECT_EQ(cv::norm(same, theirs, cv::NORM_INF), 0.0);
}

// With the region outside which the image is zero, the same pixels again: at non-integer and
// integer factors, regions at the image's edges, of one pixel, empty, and a region larger than
// the image (clipped). A binary mask of discs, as the dense support reduces, and random levels.
TEST(AreaResizer, RegionHintGivesTheSamePixels) {
  std::mt19937 rng(5);
  const cv::Size cases[][2] = {{{854, 480}, {213, 120}}, {{1280, 720}, {320, 180}},
                               {{960, 540}, {240, 135}}, {{1242, 375}, {310, 93}},
                               {{101, 67}, {33, 22}},    {{100, 100}, {99, 7}}};
  std::uniform_int_distribution<int> coord(0, 1 << 20);
  AreaResizer resizer;
  for (const auto& c : cases) {
    const cv::Size size = c[0];
    std::vector<cv::Rect> regions = {{0, 0, 1, 1},
                                     {size.width - 1, size.height - 1, 1, 1},
                                     {0, 0, 0, 0},
                                     {-5, -5, size.width + 10, size.height + 10},
                                     {0, size.height / 3, size.width, 7},
                                     {size.width / 2, 0, 3, size.height}};
    for (int k = 0; k < 20; ++k) {
      const int x = coord(rng) % size.width, y = coord(rng) % size.height;
      regions.emplace_back(x, y, 1 + coord(rng) % (size.width - x),
                           1 + coord(rng) % (size.height - y));
    }
    for (const cv::Rect& region : regions) {
      for (int binary = 0; binary < 2; ++binary) {
        cv::Mat src = cv::Mat::zeros(size, CV_8UC1);
        const cv::Rect inside = region & cv::Rect(cv::Point(), size);
        if (!inside.empty()) {
          if (binary) {
            // Drawn into the region's own header: clipped to it.
            cv::Mat sub = src(inside);
            cv::circle(sub, {inside.width / 2, inside.height / 2},
                       std::max(1, std::min(inside.width, inside.height) / 2 + 2), 255, cv::FILLED);
          } else {
            RandomImage(inside.size(), &rng).copyTo(src(inside));
          }
        }
        cv::Mat ours, theirs;
        resizer.Resize(src, region, c[1], &ours);
        cv::resize(src, theirs, c[1], 0, 0, cv::INTER_AREA);
        ASSERT_EQ(ours.size(), c[1]);
        ASSERT_EQ(ours.type(), CV_8UC1);
        EXPECT_EQ(cv::norm(ours, theirs, cv::NORM_INF), 0.0)
            << size.width << "x" << size.height << " -> " << c[1].width << "x" << c[1].height
            << ", region " << region.x << "," << region.y << " " << region.width << "x"
            << region.height << (binary ? " (disc)" : " (random)");
      }
    }
  }
}

TEST(AreaResizer, RejectsEmptyInput) {
  AreaResizer resizer;
  cv::Mat out;
  EXPECT_THROW(resizer.Resize(cv::Mat(), {2, 2}, &out), std::invalid_argument);
  EXPECT_THROW(resizer.Resize(cv::Mat(4, 4, CV_8UC1), {0, 2}, &out), std::invalid_argument);
}

}  // namespace
}  // namespace foeground
