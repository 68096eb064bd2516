#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "foeground/baselines/mask_method.h"

namespace foeground {

struct HomographyDiffOptions {
  // Shi-Tomasi corners detected per frame (cv::goodFeaturesToTrack maxCorners). >= 1.
  int max_features = 1000;
  // Shi-Tomasi quality level relative to the frame's best corner, (0, 1).
  double quality_level = 0.01;
  // Minimum distance between corners, pixels. > 0.
  double min_distance_px = 10.0;
  // Shi-Tomasi block size, pixels. >= 3 and odd.
  int block_size = 3;
  // Pyramidal Lucas-Kanade window side (pixels, odd >= 5) and pyramid levels (>= 0).
  int lk_window_px = 21;
  int lk_levels = 3;
  // Fewer tracked corners than this, or fewer homography inliers, and the frame's mask is all
  // zero: a homography from a handful of points is a guess. >= 4 (the minimum for a homography).
  int min_features = 8;
  // Robust estimator of the homography t-1 -> t.
  enum class Estimator { kRansac, kMagsac };
  Estimator estimator = Estimator::kRansac;
  // Maximum reprojection error of an inlier, pixels. > 0.
  double reprojection_threshold_px = 2.0;
  // Robust estimator confidence, (0, 1), and iteration cap, >= 1.
  double confidence = 0.995;
  int max_iterations = 2000;
  // Gaussian blur applied to both grayscale frames before differencing, sigma in pixels: absorbs
  // the sub-pixel error of the homography and the smoothing of the bilinear warp, which would
  // otherwise light up every strong edge. 0 = no blur. >= 0.
  double blur_sigma_px = 1.0;
  // A pixel is moving when |I_t - warp(I_{t-1})| exceeds this, 8-bit grey levels. In [0, 255).
  int diff_threshold = 25;
  // Pixels within this distance of the region the warp leaves undefined (outside frame t-1) are
  // never moving; the bilinear warp blends them with the black fill. >= 0.
  int border_margin_px = 2;
  // Elliptical structuring elements, diameters in pixels: opening removes isolated noise pixels,
  // closing then fills the holes a weakly textured object leaves. 0 or 1 = skip that step.
  int open_kernel_px = 3;
  int close_kernel_px = 9;

  void Check() const;
};

// Classic homography-compensated frame differencing: Shi-Tomasi corners in frame t-1, pyramidal
// LK into frame t, a robust homography, frame t-1 warped onto frame t, absolute grey difference,
// threshold, morphology. The homography models the background as a plane (or the camera as
// purely rotating): right for distant scenery, wrong near the vehicle, where the parallax of a
// forward-moving camera is large. The difference also fires at BOTH the object's current and
// its previous position (the uncovered background), and inside an untextured object only at its
// edges.
class HomographyDiffMethod : public MaskMethod {
 public:
  explicit HomographyDiffMethod(const HomographyDiffOptions& options = HomographyDiffOptions());

  std::string name() const override { return "homography-diff"; }
  // Frame 0: all zero (no previous frame). Later frames: all zero when fewer than min_features
  // corners were tracked, the estimator failed, it kept fewer than min_features inliers, or the
  // homography is degenerate (non-finite, or its linear part flips or scales area by more than
  // 4x: not a camera motion between consecutive frames).
  cv::Mat Apply(const cv::Mat& frame) override;

  // Diagnostics of the last Apply(): corners tracked into the frame and homography inliers
  // (0 when no homography was estimated).
  int last_num_tracked() const { return last_num_tracked_; }
  int last_num_inliers() const { return last_num_inliers_; }
  // Homography of the last Apply() (3x3 CV_64F, maps t-1 to t); empty when there was none.
  const cv::Mat& last_homography() const { return last_homography_; }

 private:
  // Detects corners in gray_ and keeps pyramid_/blurred_/corners_ as the next "previous" frame.
  void KeepAsPrevious();

  HomographyDiffOptions options_;
  cv::Mat open_kernel_, close_kernel_;
  cv::Size size_;
  int frame_index_ = 0;
  cv::Mat gray_, blurred_, prev_blurred_;
  std::vector<cv::Mat> pyramid_, prev_pyramid_;
  std::vector<cv::Point2f> prev_corners_;
  int last_num_tracked_ = 0;
  int last_num_inliers_ = 0;
  cv::Mat last_homography_;
};

}  // namespace foeground
