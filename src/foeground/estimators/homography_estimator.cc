#include "foeground/estimators/homography_estimator.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <opencv2/calib3d.hpp>

namespace foeground {

void HomographyEstimatorOptions::Check() const {
  auto fail = [](const char* field, const char* what) {
    throw std::invalid_argument(std::string("HomographyEstimatorOptions.") + field + " " + what);
  };
  if (!(threshold_px > 0.0)) fail("threshold_px", "must be > 0");
  if (!(confidence > 0.0 && confidence < 1.0)) fail("confidence", "must be in (0, 1)");
  if (max_iterations < 1) fail("max_iterations", "must be >= 1");
  if (min_inliers < 4) fail("min_inliers", "must be >= 4");
}

HomographyEstimate EstimateHomography(const std::vector<Eigen::Vector2d>& from,
                                      const std::vector<Eigen::Vector2d>& to,
                                      const HomographyEstimatorOptions& options) {
  options.Check();
  if (from.size() != to.size()) throw std::invalid_argument("EstimateHomography: sizes differ");
  HomographyEstimate est;
  const int n = static_cast<int>(from.size());
  est.inlier.assign(n, false);
  if (n < options.min_inliers) {
    est.failure_reason = "too few correspondences for a homography (" + std::to_string(n) + ")";
    return est;
  }
  std::vector<cv::Point2d> a(n), b(n);
  for (int i = 0; i < n; ++i) {
    if (!from[i].allFinite() || !to[i].allFinite()) {
      throw std::invalid_argument("EstimateHomography: non-finite point");
    }
    a[i] = {from[i].x(), from[i].y()};
    b[i] = {to[i].x(), to[i].y()};
  }
  cv::Mat H;
  std::vector<unsigned char> mask;
  try {
    H = cv::findHomography(a, b, cv::USAC_MAGSAC, options.threshold_px, mask,
                           options.max_iterations, options.confidence);
  } catch (const cv::Exception&) {
    H.release();  // degenerate input: reported below
  }
  if (H.empty() || H.rows != 3 || H.cols != 3 || static_cast<int>(mask.size()) != n) {
    est.failure_reason = "no homography (degenerate configuration)";
    return est;
  }
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) est.H(r, c) = H.at<double>(r, c);
  }
  if (!est.H.allFinite() || std::abs(est.H(2, 2)) < 1e-12) {
    est.failure_reason = "no homography (degenerate configuration)";
    return est;
  }
  est.H /= est.H(2, 2);
  if (!(est.H.determinant() > 1e-9)) {
    est.failure_reason = "homography singular or mirroring the image";
    return est;
  }
  for (int i = 0; i < n; ++i) {
    est.inlier[i] = mask[i] != 0;
    est.num_inliers += est.inlier[i] ? 1 : 0;
  }
  if (est.num_inliers < options.min_inliers) {
    est.failure_reason = "too few homography inliers (" + std::to_string(est.num_inliers) + ")";
    return est;
  }
  est.success = true;
  return est;
}

Eigen::Vector2d ApplyHomography(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = H * p.homogeneous();
  return q.head<2>() / q.z();
}

}  // namespace foeground
