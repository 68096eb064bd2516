#pragma once

// Random textures for unit tests and benchmarks (header-only, not in the library). Below every
// module in the dependency order, so that any module's tests can use them (docs/architecture.md).

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace foeground::test_textures {

// Uniform white noise (0..255, float) blurred with `sigma_px`: what both textures below scale.
inline cv::Mat BlurredNoise(cv::Size size, double sigma_px, unsigned seed) {
  cv::Mat noise(size, CV_32F);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), sigma_px);
  return noise;
}

// White noise blurred with `sigma_px`, stretched to the full 0..255 range: smooth enough for
// LK's brightness-constancy model to hold, textured everywhere.
inline cv::Mat StretchedTexture(cv::Size size, double sigma_px, unsigned seed) {
  cv::Mat noise = BlurredNoise(size, sigma_px, seed);
  cv::normalize(noise, noise, 0, 255, cv::NORM_MINMAX);
  cv::Mat out;
  noise.convertTo(out, CV_8U);
  return out;
}

// White noise blurred with `sigma_px`, then scaled to mean 128 and standard deviation
// `contrast` grey levels (saturating): the contrast of real scenery, independent of the image
// size (a min-max stretch, as StretchedTexture's, ties the contrast to the extremes and so to
// the size).
inline cv::Mat SmoothTexture(cv::Size size, double sigma_px, unsigned seed, double contrast = 50) {
  const cv::Mat noise = BlurredNoise(size, sigma_px, seed);
  cv::Scalar mean, stddev;
  cv::meanStdDev(noise, mean, stddev);
  const double scale = contrast / stddev[0];
  cv::Mat out;
  noise.convertTo(out, CV_8U, scale, 128.0 - mean[0] * scale);
  return out;
}

}  // namespace foeground::test_textures
