#include "foeground/estimators/rotation_estimator.h"

#include <cmath>
#include <random>
#include <stdexcept>

#include <Eigen/LU>
#include <Eigen/SVD>

namespace foeground {

void RotationEstimatorOptions::Check() const {
  if (!(inlier_angle_rad > 0.0)) {
    throw std::invalid_argument("RotationEstimatorOptions.inlier_angle_rad must be > 0");
  }
  if (iterations < 1)
    throw std::invalid_argument("RotationEstimatorOptions.iterations must be >= 1");
}

Eigen::Matrix3d KabschRotation(const std::vector<Eigen::Vector3d>& b0,
                               const std::vector<Eigen::Vector3d>& b1,
                               const std::vector<int>& indices) {
  return KabschRotation(b0, b1, indices.data(), indices.size());
}

Eigen::Matrix3d KabschRotation(const std::vector<Eigen::Vector3d>& b0,
                               const std::vector<Eigen::Vector3d>& b1, const int* indices,
                               size_t count) {
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (size_t k = 0; k < count; ++k) {
    const int i = indices[k];
    H += b1[i].normalized() * b0[i].normalized().transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  // Guard against a reflection (det = -1) for near-degenerate samples.
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

RotationEstimate EstimateRotation(const std::vector<Eigen::Vector3d>& b0,
                                  const std::vector<Eigen::Vector3d>& b1,
                                  const RotationEstimatorOptions& options) {
  options.Check();
  RotationEstimate est;
  const int n = static_cast<int>(b0.size());
  est.inlier.assign(n, false);
  if (n != static_cast<int>(b1.size()))
    throw std::invalid_argument("EstimateRotation: sizes differ");
  if (n < 2) {
    est.failure_reason = "fewer than 2 correspondences";
    return est;
  }
  std::vector<Eigen::Vector3d> u0(n), u1(n);
  for (int i = 0; i < n; ++i) {
    u0[i] = b0[i].normalized();
    u1[i] = b1[i].normalized();
  }
  const double cos_thr = std::cos(options.inlier_angle_rad);
  auto count = [&](const Eigen::Matrix3d& R, std::vector<int>* in) {
    in->clear();
    for (int i = 0; i < n; ++i) {
      if ((R * u0[i]).dot(u1[i]) >= cos_thr) in->push_back(i);
    }
    return static_cast<int>(in->size());
  };
  std::mt19937 rng(options.seed);
  std::vector<int> best, cur;
  best.reserve(n);  // both hold up to n indices: one allocation each, not one per doubling
  cur.reserve(n);
  count(Eigen::Matrix3d::Identity(), &best);  // the no-rotation hypothesis competes too
  for (int it = 0; it < options.iterations; ++it) {
    const int i = static_cast<int>(rng() % n);
    const int j = static_cast<int>(rng() % n);
    if (i == j || std::abs(u0[i].dot(u0[j])) > 0.99999) continue;  // too close: ill-posed
    const int pair[2] = {i, j};  // not a vector: no allocation per hypothesis
    const Eigen::Matrix3d R = KabschRotation(u0, u1, pair, 2);
    if (count(R, &cur) > static_cast<int>(best.size())) best.swap(cur);
  }
  if (best.size() < 2) {
    est.failure_reason = "no rotation explains two or more correspondences";
    return est;
  }
  // Two refinement rounds on the consensus set.
  for (int round = 0; round < 2; ++round) {
    est.R = KabschRotation(u0, u1, best);
    count(est.R, &best);
    if (best.size() < 2) break;
  }
  for (int i : best) est.inlier[i] = true;
  est.num_inliers = static_cast<int>(best.size());
  est.inlier_fraction = static_cast<double>(est.num_inliers) / n;
  est.success = true;
  return est;
}

}  // namespace foeground
