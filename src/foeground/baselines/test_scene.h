#pragma once

// Synthetic frames for the baselines' tests and benchmarks (header-only, not in the library): a
// smoothly textured background translated by a known (sub-)pixel shift per frame, with a
// textured square moving independently on top. The ground truth is exact: the background moves
// by a pure translation (a homography), the square by its own velocity.

#include <cmath>
#include <initializer_list>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "foeground/core/test_textures.h"

namespace foeground::test_scene {

using test_textures::SmoothTexture;

// A colour texture: a shared SmoothTexture luminance (70 %) plus an independent one per channel
// (30 %). The shared part keeps the grey-level contrast that grey-level methods see; the
// independent part gives every pixel its own chroma, so that MOG2's shadow test (same chroma,
// darker) does not take half of a grey texture for a shadow of the other half.
inline cv::Mat SmoothColourTexture(cv::Size size, double sigma_px, unsigned seed) {
  const cv::Mat luminance = SmoothTexture(size, sigma_px, seed);
  std::vector<cv::Mat> channels;
  for (unsigned c = 0; c < 3; ++c) {
    cv::Mat channel;
    cv::addWeighted(luminance, 0.7, SmoothTexture(size, sigma_px, seed + 17 * (c + 1)), 0.3, 0.0,
                    channel);
    channels.push_back(channel);
  }
  cv::Mat out;
  cv::merge(channels, out);
  return out;
}

struct MovingSquareSceneOptions {
  cv::Size size{640, 360};
  // Background image motion per frame, pixels (the camera pans the other way).
  cv::Point2d background_shift_px{2.6, 0.9};
  // Blur of the background texture, pixels.
  double background_sigma_px = 2.0;
  // Side of the square, its top-left corner at frame 0 and its velocity, pixels (per frame).
  int square_side_px = 60;
  cv::Point2d square_start_px{150.0, 120.0};
  cv::Point2d square_velocity_px{6.0, 2.5};
  // Blur of the square's texture, pixels.
  double square_sigma_px = 1.5;
  unsigned seed = 1;
};

class MovingSquareScene {
 public:
  explicit MovingSquareScene(const MovingSquareSceneOptions& options = MovingSquareSceneOptions())
      : options_(options),
        margin_(static_cast<int>(std::ceil(std::abs(options.background_shift_px.x) +
                                           std::abs(options.background_shift_px.y))) *
                    kMaxFrames +
                2),
        background_(SmoothColourTexture(options.size + cv::Size(2 * margin_, 2 * margin_),
                                        options.background_sigma_px, options.seed)),
        square_(SmoothColourTexture(cv::Size(options.square_side_px, options.square_side_px),
                                    options.square_sigma_px, options.seed + 1000)) {}

  // Frames t in [0, kMaxFrames) stay inside the oversized background, so no frame shows a
  // reflected or black border that would not follow the translation.
  static constexpr int kMaxFrames = 80;

  // 8-bit BGR frame t.
  cv::Mat Frame(int t) const {
    // Frame t shows the background at x + margin + t * shift: content moves by -shift.
    const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, margin_ + t * options_.background_shift_px.x,
                       0, 1, margin_ + t * options_.background_shift_px.y);
    cv::Mat bgr;
    cv::warpAffine(background_, bgr, m, options_.size, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                   cv::BORDER_REPLICATE);
    const cv::Rect box = SquareAt(t) & cv::Rect(cv::Point(0, 0), options_.size);
    if (!box.empty()) {
      square_(cv::Rect(box.tl() - SquareAt(t).tl(), box.size())).copyTo(bgr(box));
    }
    return bgr;
  }

  // The square's pixels in frame t (integer placement, so the ground truth is exact).
  cv::Rect SquareAt(int t) const {
    const cv::Point tl(static_cast<int>(std::lround(options_.square_start_px.x +
                                                    t * options_.square_velocity_px.x)),
                       static_cast<int>(std::lround(options_.square_start_px.y +
                                                    t * options_.square_velocity_px.y)));
    return cv::Rect(tl, cv::Size(options_.square_side_px, options_.square_side_px));
  }

  const MovingSquareSceneOptions& options() const { return options_; }

 private:
  MovingSquareSceneOptions options_;
  int margin_;
  cv::Mat background_;
  cv::Mat square_;
};

// Fraction of `region` (non-zero pixels) covered by `mask`, and fraction of the rest covered.
struct Coverage {
  double recall = 0.0;
  double false_positive_rate = 0.0;
};

inline Coverage Measure(const cv::Mat& mask, const cv::Mat& region) {
  Coverage c;
  const int in_region = cv::countNonZero(region);
  const int outside = static_cast<int>(region.total()) - in_region;
  c.recall = in_region > 0 ? static_cast<double>(cv::countNonZero(mask & region)) / in_region : 0;
  c.false_positive_rate =
      outside > 0 ? static_cast<double>(cv::countNonZero(mask & ~region)) / outside : 0;
  return c;
}

// The union of the square's positions in `frames`. Frame differencing legitimately fires where
// the square is AND where it was (the uncovered background), so its region is {t, t - 1};
// a background model fires at the current position only, {t}.
inline cv::Mat SquareRegion(const MovingSquareScene& scene, std::initializer_list<int> frames) {
  cv::Mat region = cv::Mat::zeros(scene.options().size, CV_8UC1);
  const cv::Rect image(cv::Point(0, 0), region.size());
  for (int t : frames) region(scene.SquareAt(t) & image).setTo(255);
  return region;
}

}  // namespace foeground::test_scene
