#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace foeground {

// Pure camera rotation between two views from bearing correspondences: b1 ~ R b0. RANSAC over
// the 2-point minimal sample (Kabsch on two bearings), refined by Kabsch on all inliers. Used to
// tell a stopped (or only rotating) camera, whose whole image obeys one rotation, from a
// translating one, whose near points show parallax that no rotation explains.
struct RotationEstimatorOptions {
  // Inlier threshold on the angle between R b0 and b1, radians (> 0). ~0.5 px at f = 1000.
  double inlier_angle_rad = 5e-4;
  // RANSAC iterations (>= 1); the sample space is tiny, so a few hundred suffice.
  int iterations = 200;
  // Seed of the sampler (deterministic results).
  unsigned seed = 1;

  void Check() const;
};

struct RotationEstimate {
  bool success = false;
  std::string failure_reason;
  // Rotation taking frame-0 bearings to frame-1 bearings.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  std::vector<bool> inlier;
  int num_inliers = 0;
  double inlier_fraction = 0.0;
};

// b0, b1: bearings (any length, normalised internally). Needs >= 2 correspondences.
RotationEstimate EstimateRotation(const std::vector<Eigen::Vector3d>& b0,
                                  const std::vector<Eigen::Vector3d>& b1,
                                  const RotationEstimatorOptions& options);

// Bearing pairs (u0_i, u1_i) as a structure of arrays, for CountRotationInliers.
struct BearingPairs {
  std::vector<double> x0, y0, z0, x1, y1, z1;
  // Copies u0, u1 (the same length; meant to be unit vectors).
  void Assign(const std::vector<Eigen::Vector3d>& u0, const std::vector<Eigen::Vector3d>& u1);
  int size() const { return static_cast<int>(x0.size()); }
};

// RANSAC's inlier count of a rotation: the i with (R u0_i) . u1_i >= cos_threshold, each
// computed as Eigen 3.4 computes (R * u0[i]).dot(u1[i]) (rows 0 and 1 of the product left to
// right, row 2 right to left, the dot product left to right, no fused multiply-add), so that the
// decisions are Eigen's bit for bit (tested). Four pairs at a time with AVX2 where the CPU has it
// (use_avx2), else one at a time.
// need > 0: gives up once fewer than `need` inliers remain possible, and then returns a count
// below `need` (not the full count): RANSAC wants to know only whether a hypothesis beats the
// best so far. `inliers`, if given, receives the inliers' indices (ascending; need is then
// ignored). Returns the count.
int CountRotationInliers(const BearingPairs& pairs, const Eigen::Matrix3d& R, double cos_threshold,
                         int need = 0, std::vector<int>* inliers = nullptr, bool use_avx2 = true);

// Least-squares rotation (Kabsch / orthogonal Procrustes) with b1_i ~ R b0_i over `indices`.
Eigen::Matrix3d KabschRotation(const std::vector<Eigen::Vector3d>& b0,
                               const std::vector<Eigen::Vector3d>& b1,
                               const std::vector<int>& indices);
// The least-squares rotation of two unit-bearing pairs, b_k ~ R a_k, in closed form: the same
// rotation as KabschRotation of the pair (to rounding; tested). With a+- = a1 +- a2 (orthogonal
// for unit a1, a2) and likewise b+-, H = sum b_k a_k^T = (b+ a+^T + b- a-^T) / 2 has the SVD
// U = [b+ b- b+ x b-] (normalised), V = [a+ a- a+ x a-], so Kabsch's U V^T is three outer
// products: no iterative SVD in the RANSAC loop. The bearings must be unit vectors and not
// (anti)parallel; returns false, R untouched, when a+- or b+- is too short to normalise.
bool TwoPointRotation(const Eigen::Vector3d& a1, const Eigen::Vector3d& a2,
                      const Eigen::Vector3d& b1, const Eigen::Vector3d& b2, Eigen::Matrix3d* R);

// The same over indices[0, count): the RANSAC loop's two-point samples, without a vector.
Eigen::Matrix3d KabschRotation(const std::vector<Eigen::Vector3d>& b0,
                               const std::vector<Eigen::Vector3d>& b1, const int* indices,
                               size_t count);

}  // namespace foeground
