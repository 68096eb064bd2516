#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace foeground {

// Homography between two views, to ~ H from (homogeneous), robustly: OpenCV's USAC MAGSAC++
// with its inlier refinement. It is the image motion of everything seen from one centre (pure
// rotation, H = K R K^-1) and of one plane under any motion, so with a camera that barely
// translates it is the background's motion up to the parallax of what stands off the dominant
// plane. The geometric classifier falls back on it when the translation is not observable.
struct HomographyEstimatorOptions {
  // Inlier threshold on the transfer error |H from - to|, pixels (> 0).
  double threshold_px = 1.0;
  // RANSAC confidence in (0, 1).
  double confidence = 0.999;
  // RANSAC iteration cap (>= 1).
  int max_iterations = 1000;
  // Fewer correspondences or inliers than this: no estimate (>= 4).
  int min_inliers = 15;

  void Check() const;
};

struct HomographyEstimate {
  bool success = false;
  std::string failure_reason;
  // to ~ H from, normalised to H(2, 2) = 1.
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
  std::vector<bool> inlier;
  int num_inliers = 0;
};

// from, to: corresponding pixels. Fails (no exception) on too few points, a degenerate
// configuration (collinear or coincident points) and an orientation-reversing or singular H
// (no camera motion mirrors the image).
HomographyEstimate EstimateHomography(const std::vector<Eigen::Vector2d>& from,
                                      const std::vector<Eigen::Vector2d>& to,
                                      const HomographyEstimatorOptions& options);

// H applied to a pixel (the inhomogeneous result; non-finite when p maps to infinity).
Eigen::Vector2d ApplyHomography(const Eigen::Matrix3d& H, const Eigen::Vector2d& p);

}  // namespace foeground
