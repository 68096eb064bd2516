#include "foeground/detect/mask_ops.h"

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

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

// Random masks whose components' block order and pixel order differ (scattered pixels, noise at
// several densities, diagonal chains, checkerboards, thin lines, full rows), at odd and even
// sizes: labels, statistics and centroids are OpenCV's bit for bit, over the box (as the
// run-length labelling replaced it) and, for the components, over the whole frame.
TEST(MaskOps, RunLabellingIsOpenCvsBitForBit) {
  BoxedComponents got;
  cv::RNG rng(7);
  int masks = 0, components = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const cv::Size size(rng.uniform(1, 90), rng.uniform(1, 70));
    cv::Mat mask = cv::Mat::zeros(size, CV_8UC1);
    const int kind = trial % 6;
    if (kind == 0 || kind == 1) {
      // Noise: sparse (many small components) to dense (few large ones, holes).
      const double p = kind == 0 ? rng.uniform(0.02, 0.2) : rng.uniform(0.3, 0.8);
      for (int y = 0; y < size.height; ++y) {
        for (int x = 0; x < size.width; ++x) {
          if (rng.uniform(0.0, 1.0) < p) mask.at<unsigned char>(y, x) = rng.uniform(1, 256);
        }
      }
    } else if (kind == 2) {
      // Checkerboard patches and diagonal chains: 8- but not 4-connected.
      for (int y = 0; y < size.height; ++y) {
        for (int x = 0; x < size.width; ++x) {
          if ((x + y) % 2 == 0 && rng.uniform(0, 4) != 0) mask.at<unsigned char>(y, x) = 255;
        }
      }
    } else if (kind == 3) {
      // Horizontal and vertical lines, some spanning the whole mask.
      for (int k = rng.uniform(1, 6); k > 0; --k) {
        const cv::Point a(rng.uniform(0, size.width), rng.uniform(0, size.height));
        const cv::Point b = rng.uniform(0, 2) ? cv::Point(rng.uniform(0, size.width), a.y)
                                              : cv::Point(a.x, rng.uniform(0, size.height));
        cv::line(mask, a, b, 255);
      }
      if (rng.uniform(0, 3) == 0) mask.row(rng.uniform(0, size.height)).setTo(255);
    } else {
      mask = BlobMask(size, 1000 + trial, rng.uniform(1, 12));
    }
    if (cv::countNonZero(mask) == 0) continue;
    ++masks;
    LabelComponentsInBox(mask, &got);
    const std::string where = "trial " + std::to_string(trial);
    // OpenCV over the same box.
    cv::Mat labels, stats, centroids;
    const int n =
        cv::connectedComponentsWithStats(mask(got.box), labels, stats, centroids, 8, CV_32S);
    ASSERT_EQ(got.count, n) << where;
    components += n - 1;
    EXPECT_EQ(cv::countNonZero(got.labels != labels), 0) << where;
    for (int c = 0; c < n; ++c) {
      for (int k = 0; k < cv::CC_STAT_MAX; ++k) {
        int expected = stats.at<int>(c, k);
        if (c > 0 && k == cv::CC_STAT_LEFT) expected += got.box.x;
        if (c > 0 && k == cv::CC_STAT_TOP) expected += got.box.y;
        EXPECT_EQ(got.stats.at<int>(c, k), expected) << where << " label " << c << " stat " << k;
      }
      for (int k = 0; k < 2; ++k) {
        // Bit for bit: the same integer sums over the same area (and OpenCV's own NaN for the
        // background of a box without any, which is left to OpenCV).
        const double a = got.centroids.at<double>(c, k), b = centroids.at<double>(c, k);
        EXPECT_EQ(std::memcmp(&a, &b, sizeof a), 0)
            << where << " label " << c << ": " << a << " vs " << b;
      }
    }
    // And the whole frame's components, in its order.
    cv::Mat full_labels;
    ASSERT_EQ(cv::connectedComponents(mask, full_labels, 8, CV_32S), n) << where;
    int wrong = 0;
    for (int y = 0; y < size.height; ++y) {
      for (int x = 0; x < size.width; ++x)
        wrong += got.LabelAt({x, y}) != full_labels.at<int>(y, x);
    }
    EXPECT_EQ(wrong, 0) << where;
  }
  // The trials did cover what they are for.
  EXPECT_GT(masks, 500);
  EXPECT_GT(components, 10000);
}

// The definition, over the whole frame: zero pixels 4-connected to a zero pixel on the image's
// edge are background; every other zero pixel is a hole.
cv::Mat FillHolesByDefinition(const cv::Mat& mask) {
  cv::Mat out = mask.clone();
  cv::Mat outside = cv::Mat::zeros(mask.size(), CV_8UC1);
  std::vector<cv::Point> stack;
  auto push = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= mask.cols || y >= mask.rows) return;
    if (mask.at<unsigned char>(y, x) != 0 || outside.at<unsigned char>(y, x)) return;
    outside.at<unsigned char>(y, x) = 1;
    stack.emplace_back(x, y);
  };
  for (int x = 0; x < mask.cols; ++x) {
    push(x, 0);
    push(x, mask.rows - 1);
  }
  for (int y = 0; y < mask.rows; ++y) {
    push(0, y);
    push(mask.cols - 1, y);
  }
  while (!stack.empty()) {
    const cv::Point p = stack.back();
    stack.pop_back();
    push(p.x + 1, p.y);
    push(p.x - 1, p.y);
    push(p.x, p.y + 1);
    push(p.x, p.y - 1);
  }
  for (int y = 0; y < mask.rows; ++y) {
    for (int x = 0; x < mask.cols; ++x) {
      if (mask.at<unsigned char>(y, x) == 0 && !outside.at<unsigned char>(y, x)) {
        out.at<unsigned char>(y, x) = 255;
      }
    }
  }
  return out;
}

TEST(MaskOps, FillHolesFillsEnclosedBackgroundOnly) {
  FillHolesScratch scratch;
  const cv::Size size(120, 90);
  // A ring: its inside is filled, its outside is not.
  cv::Mat ring = cv::Mat::zeros(size, CV_8UC1);
  ring(cv::Rect(20, 20, 40, 30)).setTo(255);
  ring(cv::Rect(22, 22, 36, 26)).setTo(0);
  cv::Mat got = ring.clone();
  FillHoles(&got, &scratch);
  EXPECT_EQ(cv::countNonZero(got), 40 * 30);
  EXPECT_EQ(got.at<unsigned char>(35, 40), 255);
  EXPECT_EQ(got.at<unsigned char>(10, 10), 0);
  // The same ring with a one-pixel gap: its inside is background, reached from outside.
  cv::Mat open = ring.clone();
  open.at<unsigned char>(20, 40) = 0;
  open.at<unsigned char>(21, 40) = 0;
  got = open.clone();
  FillHoles(&got, &scratch);
  EXPECT_EQ(cv::countNonZero(got != open), 0);
  // A gap only across a diagonal (8-connected region, 4-connected background): still closed.
  cv::Mat diamond = cv::Mat::zeros(size, CV_8UC1);
  for (int k = 0; k < 10; ++k) {
    diamond.at<unsigned char>(40 - k, 50 + k) = 255;
    diamond.at<unsigned char>(30 + k, 60 + k) = 255;
    diamond.at<unsigned char>(40 + k, 70 - k) = 255;
    diamond.at<unsigned char>(50 - k, 60 - k) = 255;
  }
  got = diamond.clone();
  FillHoles(&got, &scratch);
  EXPECT_EQ(got.at<unsigned char>(40, 60), 255);
  EXPECT_EQ(got.at<unsigned char>(40, 45), 0);
  // A U standing on the image's bottom edge: its inside opens onto the edge, not a hole.
  cv::Mat u = cv::Mat::zeros(size, CV_8UC1);
  u(cv::Rect(10, 60, 4, 30)).setTo(255);
  u(cv::Rect(30, 60, 4, 30)).setTo(255);
  u(cv::Rect(10, 60, 24, 4)).setTo(255);
  got = u.clone();
  FillHoles(&got, &scratch);
  EXPECT_EQ(cv::countNonZero(got != u), 0);
  // A region inside a hole: the ring, the gap around the island and the island are one region.
  cv::Mat nested = ring.clone();
  nested(cv::Rect(35, 30, 8, 8)).setTo(128);
  got = nested.clone();
  FillHoles(&got, &scratch);
  EXPECT_EQ(cv::countNonZero(got), 40 * 30);
  EXPECT_EQ(got.at<unsigned char>(32, 37), 128);  // set pixels keep their value
  EXPECT_EQ(got.at<unsigned char>(25, 25), 255);
  // Nothing to do: empty and full masks.
  cv::Mat empty = cv::Mat::zeros(size, CV_8UC1);
  FillHoles(&empty, &scratch);
  EXPECT_EQ(cv::countNonZero(empty), 0);
  cv::Mat full(size, CV_8UC1, cv::Scalar(255));
  FillHoles(&full, &scratch);
  EXPECT_EQ(cv::countNonZero(full), size.area());
  cv::Mat wrong_type = cv::Mat::zeros(size, CV_32F);
  EXPECT_THROW(FillHoles(&wrong_type, &scratch), std::invalid_argument);
}

TEST(MaskOps, FillHolesEqualsTheDefinitionOverTheWholeFrame) {
  FillHolesScratch scratch;  // reused across sizes, as the classifier does
  int with_holes = 0;
  for (const cv::Size size : {cv::Size(321, 203), cv::Size(64, 48), cv::Size(640, 360)}) {
    for (unsigned seed = 1; seed <= 40; ++seed) {
      cv::Mat mask = BlobMask(size, 300 + seed, seed % 7);
      // Rings and outlines, some cut by the frame's edge, some with gaps.
      cv::RNG rng(seed);
      for (int k = 0; k < static_cast<int>(seed % 5); ++k) {
        const cv::Point c(rng.uniform(-20, size.width + 20), rng.uniform(-20, size.height + 20));
        cv::circle(mask, c, rng.uniform(3, 40), 255, rng.uniform(1, 4));
        if (rng.uniform(0, 2)) cv::line(mask, c, c + cv::Point(60, 0), 0, 2);
      }
      const cv::Mat want = FillHolesByDefinition(mask);
      with_holes += cv::countNonZero(want != mask) > 0;
      FillHoles(&mask, &scratch);
      EXPECT_EQ(cv::countNonZero(mask != want), 0)
          << size.width << "x" << size.height << " seed " << seed;
    }
  }
  EXPECT_GT(with_holes, 30);  // the cases do have holes to fill
  // Noise and checkerboards: holes everywhere, many closed only across a diagonal of set pixels
  // (4-connected background) and open across a diagonal of background pixels.
  cv::RNG rng(11);
  int filled = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const cv::Size size(rng.uniform(1, 80), rng.uniform(1, 60));
    cv::Mat mask = cv::Mat::zeros(size, CV_8UC1);
    const double p = rng.uniform(0.2, 0.9);
    for (int y = 0; y < size.height; ++y) {
      for (int x = 0; x < size.width; ++x) {
        const bool set = trial % 3 == 0 ? (x + y) % 2 == 0 && rng.uniform(0.0, 1.0) < p
                                        : rng.uniform(0.0, 1.0) < p;
        if (set) mask.at<unsigned char>(y, x) = rng.uniform(1, 256);
      }
    }
    const cv::Mat want = FillHolesByDefinition(mask);
    filled += cv::countNonZero(want != mask);
    FillHoles(&mask, &scratch);
    EXPECT_EQ(cv::countNonZero(mask != want), 0) << "trial " << trial;
  }
  EXPECT_GT(filled, 5000);
}

}  // namespace
}  // namespace foeground
