#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

namespace foeground {

// The paper's three classes (Sec. 4, colour code red / green / blue).
enum class VectorLabel : std::uint8_t {
  kStatic = 0,   // consistent with the ego-motion model (green)
  kMoving = 1,   // deviates from the model: independently moving object (blue)
  kOutlier = 2,  // rejected by the FOE estimation (red)
};

inline const char* LabelName(VectorLabel label) {
  switch (label) {
    case VectorLabel::kStatic:
      return "static";
    case VectorLabel::kMoving:
      return "moving";
    case VectorLabel::kOutlier:
      return "outlier";
  }
  return "static";
}

// One sparse flow vector between frame t-1 and frame t.
struct FlowVector {
  std::int64_t track_id = -1;
  // Observed positions in the input image (distorted pixels) in frames t-1 and t.
  Eigen::Vector2d p0 = Eigen::Vector2d::Zero();
  Eigen::Vector2d p1 = Eigen::Vector2d::Zero();
  // Shape of p1's position uncertainty relative to an isotropic corner's: lambda_max(G) G^-1
  // for the gradient structure tensor G of the tracking window at p1. The identity for a
  // corner; along an edge it grows as lambda_max / lambda_min, for there the window cannot
  // measure motion (the aperture problem) and a track slides. Symmetric, eigenvalues >= 1.
  // The identity when unknown (bare correspondences, external tracks without it).
  Eigen::Matrix2d aperture = Eigen::Matrix2d::Identity();
};

}  // namespace foeground
