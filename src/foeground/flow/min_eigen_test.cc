#include "foeground/flow/min_eigen.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "foeground/core/test_textures.h"

namespace foeground {
namespace {

// OpenCV computes the Sobel passes with fused multiply-adds where it dispatches to its AVX2 (or
// AVX-512) code, as CornerMinEigenVal always does: on a CPU with AVX2 and FMA3, when OpenCV was
// built with AVX2 among its dispatched code (Debian's is). Elsewhere (SSE only) the last bits
// differ.
bool OpenCvFuses() {
  if (!cv::checkHardwareSupport(CV_CPU_AVX2) || !cv::checkHardwareSupport(CV_CPU_FMA3)) {
    return false;
  }
  const std::string info = cv::getBuildInformation();
  const size_t at = info.find("Dispatched code generation:");
  if (at == std::string::npos) return false;
  const std::string line = info.substr(at, info.find('\n', at) - at);
  return line.find("AVX2") != std::string::npos;
}

struct Difference {
  long differing = 0, total = 0;
  double max_relative = 0.0;  // of the region's largest |value|
};

void CompareWithOpenCv(const cv::Mat& gray, const cv::Rect& roi, int block, MinEigenScratch* s,
                       Difference* d) {
  cv::Mat expected;
  cv::cornerMinEigenVal(gray(roi), expected, block, 3);
  const cv::Mat got = CornerMinEigenVal(gray, roi, block, s);
  ASSERT_EQ(got.size(), expected.size());
  ASSERT_EQ(got.type(), CV_32FC1);
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(expected, &lo, &hi);
  const double range = std::max(std::abs(lo), std::abs(hi));
  for (int y = 0; y < got.rows; ++y) {
    for (int x = 0; x < got.cols; ++x) {
      const float a = got.at<float>(y, x), b = expected.at<float>(y, x);
      ++d->total;
      if (a != b) {
        ++d->differing;
        if (range > 0) d->max_relative = std::max(d->max_relative, std::abs(a - b) / range);
      }
    }
  }
}

std::vector<cv::Mat> TestImages() {
  std::vector<cv::Mat> images;
  images.push_back(test_textures::StretchedTexture(cv::Size(320, 200), 2.0, 7));
  cv::Mat noise(120, 170, CV_8UC1);
  cv::RNG rng(3);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  images.push_back(noise);
  // Hard edges and flat areas: a checkerboard of 9 px squares with a bright disc.
  cv::Mat board(150, 150, CV_8UC1);
  for (int y = 0; y < board.rows; ++y) {
    for (int x = 0; x < board.cols; ++x) {
      board.at<unsigned char>(y, x) = ((x / 9 + y / 9) % 2) ? 200 : 30;
    }
  }
  cv::circle(board, {70, 80}, 25, 255, -1);
  images.push_back(board);
  return images;
}

// The result is OpenCV's, pixel for pixel, over whole images, grid cells, regions at every
// border and of every shape down to 1 x 1, for the blocks that take OpenCV's two row-sum paths.
TEST(CornerMinEigenVal, MatchesOpenCv) {
  MinEigenScratch scratch;
  Difference d;
  cv::RNG rng(11);
  for (const cv::Mat& image : TestImages()) {
    for (int block : {3, 5, 7, 9}) {
      std::vector<cv::Rect> regions = {cv::Rect(0, 0, image.cols, image.rows)};
      const int cw = image.cols / 4, ch = image.rows / 3;
      for (int gy = 0; gy < 3; ++gy) {
        for (int gx = 0; gx < 4; ++gx) regions.emplace_back(gx * cw, gy * ch, cw, ch);
      }
      regions.emplace_back(0, 0, 1, 1);
      regions.emplace_back(image.cols - 1, image.rows - 1, 1, 1);
      regions.emplace_back(image.cols - 2, 0, 2, image.rows);
      regions.emplace_back(0, image.rows - 3, image.cols, 3);
      for (int k = 0; k < 40; ++k) {
        const int w = rng.uniform(1, std::min(image.cols, 90) + 1);
        const int h = rng.uniform(1, std::min(image.rows, 70) + 1);
        regions.emplace_back(rng.uniform(0, image.cols - w + 1), rng.uniform(0, image.rows - h + 1),
                             w, h);
      }
      for (const cv::Rect& roi : regions) CompareWithOpenCv(image, roi, block, &scratch, &d);
    }
  }
  ASSERT_GT(d.total, 1000000);
  if (OpenCvFuses()) {
    EXPECT_EQ(d.differing, 0) << "of " << d.total << " values, largest difference "
                              << d.max_relative << " of a region's largest";
  } else {
    // Without OpenCV's fused multiply-adds a derivative differs by an ulp or so; measured on
    // the shipped clip's cells 2.1e-5 at most.
    EXPECT_LE(d.max_relative, 1e-4);
  }
}

// What a corner response must be, without OpenCV: zero on a flat image and on a ramp (one
// gradient direction), positive where two gradient directions meet.
TEST(CornerMinEigenVal, ZeroWithoutTwoGradientDirections) {
  MinEigenScratch scratch;
  const cv::Mat flat(40, 50, CV_8UC1, cv::Scalar(90));
  const cv::Mat e0 = CornerMinEigenVal(flat, cv::Rect(0, 0, 50, 40), 5, &scratch);
  EXPECT_EQ(cv::countNonZero(e0), 0);

  // I = 2x + 3y: dx, dy constant, so the covariance is rank one and its smaller eigenvalue 0
  // up to float rounding of values near g^2 = (4 * 2 * 2 * scale)^2 * 25.
  cv::Mat ramp(40, 50, CV_8UC1);
  for (int y = 0; y < ramp.rows; ++y) {
    for (int x = 0; x < ramp.cols; ++x) ramp.at<unsigned char>(y, x) = 2 * x + 3 * y;
  }
  const cv::Rect inner(4, 4, 42, 32);  // away from the image border, where the ramp folds back
  const cv::Mat e1 = CornerMinEigenVal(ramp, inner, 5, &scratch);
  const double scale = 1.0 / (4 * 5 * 255.0);
  const double gx = 8 * 2 * scale, gy = 8 * 3 * scale;  // Sobel: 4 x the central difference
  const double largest = 25 * (gx * gx + gy * gy);      // the other eigenvalue, block 5 x 5
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(e1, &lo, &hi);
  EXPECT_LE(std::max(std::abs(lo), std::abs(hi)), 1e-5 * largest);

  // A bright square's corner: two edges meet, the response peaks there.
  cv::Mat square(40, 40, CV_8UC1, cv::Scalar(0));
  square(cv::Rect(20, 20, 20, 20)).setTo(255);
  const cv::Mat e2 = CornerMinEigenVal(square, cv::Rect(0, 0, 40, 40), 3, &scratch).clone();
  cv::Point at;
  cv::minMaxLoc(e2, nullptr, nullptr, nullptr, &at);
  EXPECT_LE(std::abs(at.x - 20) + std::abs(at.y - 20), 2) << at;
  EXPECT_NEAR(e2.at<float>(10, 10), 0.0f, 1e-12);  // flat
  EXPECT_NEAR(e2.at<float>(30, 20), 0.0f, 1e-6);   // on one edge only
}

// Once the buffers have grown, a call allocates nothing: the result lies in the same memory.
TEST(CornerMinEigenVal, ReusesItsBuffers) {
  MinEigenScratch scratch;
  const cv::Mat image = test_textures::StretchedTexture(cv::Size(200, 100), 2.0, 5);
  const cv::Mat first = CornerMinEigenVal(image, cv::Rect(0, 0, 200, 100), 5, &scratch);
  const std::vector<float>* buffers[] = {&scratch.window, &scratch.diff,   &scratch.smooth,
                                         &scratch.xx,     &scratch.xy,     &scratch.yy,
                                         &scratch.xx_box, &scratch.xy_box, &scratch.eig};
  std::vector<const float*> before;
  for (const std::vector<float>* b : buffers) before.push_back(b->data());
  const double* sums_before = scratch.sx.data();
  for (const cv::Rect& roi : {cv::Rect(10, 10, 80, 60), cv::Rect(0, 0, 200, 100)}) {
    const cv::Mat again = CornerMinEigenVal(image, roi, 5, &scratch);
    EXPECT_EQ(again.data, first.data);
  }
  for (size_t i = 0; i < before.size(); ++i) EXPECT_EQ(buffers[i]->data(), before[i]) << i;
  EXPECT_EQ(scratch.sx.data(), sums_before);
}

TEST(CornerMinEigenVal, RejectsBadArguments) {
  MinEigenScratch scratch;
  const cv::Mat gray(20, 20, CV_8UC1, cv::Scalar(0));
  const cv::Mat color(20, 20, CV_8UC3, cv::Scalar(0));
  EXPECT_THROW(CornerMinEigenVal(color, cv::Rect(0, 0, 5, 5), 5, &scratch), std::invalid_argument);
  EXPECT_THROW(CornerMinEigenVal(cv::Mat(), cv::Rect(0, 0, 5, 5), 5, &scratch),
               std::invalid_argument);
  EXPECT_THROW(CornerMinEigenVal(gray, cv::Rect(0, 0, 5, 5), 4, &scratch), std::invalid_argument);
  EXPECT_THROW(CornerMinEigenVal(gray, cv::Rect(0, 0, 5, 5), 1, &scratch), std::invalid_argument);
  EXPECT_THROW(CornerMinEigenVal(gray, cv::Rect(16, 0, 5, 5), 5, &scratch), std::invalid_argument);
  EXPECT_THROW(CornerMinEigenVal(gray, cv::Rect(0, 0, 0, 5), 5, &scratch), std::invalid_argument);
}

}  // namespace
}  // namespace foeground
