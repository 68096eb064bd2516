#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "foeground/estimators/rotation_estimator.h"

namespace foeground {

// Inter-frame camera motion from sparse correspondences in ideal (undistorted) pixels:
// rotation R and the direction of the camera centre's displacement, with the FOE it implies.
//
// 1. A pure-rotation fit (estimators/rotation_estimator) decides whether the camera translated
//    at all: if one rotation explains nearly every vector, the vehicle is stopped (or only
//    turning on the spot) and there is no FOE. This is the case the essential matrix cannot
//    handle (zero baseline makes E undefined and RANSAC returns noise).
// 2. Otherwise the calibrated essential matrix is estimated with OpenCV's USAC MAGSAC++ and
//    decomposed (cheirality test) into R and t. The camera centre moved along c = -R^T t,
//    expressed in frame t-1; the FOE is K c projected. c_z < 0 = reversing (focus of
//    contraction).
// 3. Rotation and FOE are refined jointly (Levenberg-Marquardt over 3 rotation + 2 FOE
//    parameters) on the inliers, minimising the distance in pixels of each de-rotated end point
//    from the radial line through its start and the FOE, the one residual whose noise is the
//    tracking noise whatever the vector's length. E's algebraic error couples rotation and
//    translation (the bas-relief ambiguity) more loosely than this geometric error does.
struct EgoMotionOptions {
  // Essential-matrix RANSAC inlier threshold, pixels (> 0).
  double ransac_threshold_px = 1.0;
  // RANSAC confidence in (0, 1).
  double ransac_confidence = 0.999;
  // RANSAC iteration cap (>= 1).
  int ransac_max_iterations = 1000;
  // Stationary test: the rotation-only model's inlier threshold (pixels) and the fraction of
  // vectors it must explain for the camera to count as not translating.
  // ~2.5 sigma of the flow noise of a good LK track (0.2-0.3 px per end point).
  double stationary_threshold_px = 0.8;
  double stationary_inlier_fraction = 0.8;
  // Largest inter-frame rotation considered, degrees (a car turning at 90 deg/s at 10 fps
  // rotates 9 deg per frame). Decompositions of E beyond it are rejected.
  double max_rotation_deg = 15.0;
  // Fewer correspondences than this: no estimate (>= 8).
  int min_points = 15;
  // Joint rotation + FOE refinement iterations (0 = keep the essential matrix's estimate).
  int refinement_iterations = 10;
  // Huber threshold of the refinement's residual, pixels (> 0).
  double refinement_huber_px = 1.0;
  // A refined FOE farther than this from the essential matrix's is discarded, pixels (> 0).
  double max_refinement_shift_px = 80.0;

  void Check() const;
};

struct EgoMotion {
  bool success = false;
  std::string failure_reason;
  // Rotation: X_t = R X_{t-1} + t for a static point X (camera coordinates).
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  // Unit direction of the camera centre's displacement, in frame t-1 coordinates; zero when
  // stationary.
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
  bool stationary = false;
  // Reversing: the camera moves backwards (focus of contraction).
  bool reversing = false;
  // FOE in ideal pixels, when the displacement is not parallel to the image plane.
  std::optional<Eigen::Vector2d> foe;
  // Per vector: consistent with the estimated motion (epipolar inlier, or rotation inlier when
  // stationary).
  std::vector<bool> inlier;
  int num_inliers = 0;
  // Fraction of vectors the pure-rotation model explains.
  double rotation_only_fraction = 0.0;
  // The pure-rotation fit's rotation, whether or not it made the camera stationary (nullopt
  // when that fit failed): the model to fall back on when the translation proves unobservable
  // (see GeometricClassifierOptions::max_foe_sigma_px).
  std::optional<Eigen::Matrix3d> rotation_only_R;
  // RMS of the refinement's point-to-radial-line residual over the inliers, pixels.
  double rms_residual_px = 0.0;
  // Covariance of the refined FOE, pixels^2 (rms^2 (J^T W J)^-1, marginalised over rotation);
  // zero when not refined.
  Eigen::Matrix2d foe_covariance = Eigen::Matrix2d::Zero();
};

// K: ideal pinhole intrinsics; p0, p1: ideal pixels in frames t-1 and t. prior_foe: the
// previous frame's FOE (ideal pixels), an extra starting point for the refinement.
EgoMotion EstimateEgoMotion(const Eigen::Matrix3d& K, const std::vector<Eigen::Vector2d>& p0,
                            const std::vector<Eigen::Vector2d>& p1, const EgoMotionOptions& options,
                            std::optional<Eigen::Vector2d> prior_foe = std::nullopt);

// Ideal pixel p1 of frame t mapped to where it would be without the rotation R (the infinite
// homography K R^T K^-1): after this, static flow is pure translation, radial from the FOE.
Eigen::Vector2d Derotate(const Eigen::Matrix3d& K, const Eigen::Matrix3d& K_inv,
                         const Eigen::Matrix3d& R, const Eigen::Vector2d& p1);

// Bearings K^-1 p1 and start points p0 of many vectors, as a structure of arrays, for
// DerotateMany.
struct DerotationInput {
  std::vector<double> ux, uy, uz, px, py;
  void Resize(size_t n);
  void Set(size_t k, const Eigen::Vector3d& bearing, const Eigen::Vector2d& p0) {
    ux[k] = bearing.x();
    uy[k] = bearing.y();
    uz[k] = bearing.z();
    px[k] = p0.x();
    py[k] = p0.y();
  }
  size_t size() const { return ux.size(); }
};

// d[k] = Derotate(K, K_inv, R, p1_k) - p0_k for every vector of `in` (bearing_k = K_inv
// p1_k.homogeneous()), bit for bit: Eigen 3.4's order for K * (R^T u) (R^T u and K's rows 0
// and 1 summed left to right, K's row 2 right to left) and for q.head<2>() / q.z() - p0, without
// fused multiply-adds (tested). Four vectors at a time with AVX2 where the CPU has it
// (use_avx2). RefineJointly evaluates it once or twice per iteration (each step tried).
void DerotateMany(const Eigen::Matrix3d& K, const Eigen::Matrix3d& R, const DerotationInput& in,
                  std::vector<Eigen::Vector2d>* d, bool use_avx2 = true);

// The joint refinement's residual of one vector and its gradient, in closed form: the signed
// distance (pixels) of the de-rotated end point d + p0, d = Derotate(K, K^-1, R, p1) - p0, from
// the line through p0 and the FOE, times |p0 - foe| / max(|p0 - foe|, 20) (the floor keeps
// vectors next to the FOE, whose radial direction is undefined, from dominating):
//   r = ((p0 - foe) x d) / max(|p0 - foe|, 20).
// Gradient (*jacobian) with respect to a rotation increment w applied on the left, R ->
// exp(w) R (radians, at w = 0), then the FOE (pixels). KRt = K R^T; `bearing` = K^-1 p1
// (homogeneous); `d` the de-rotated flow at R. Tested against central differences.
double RadialResidual(const Eigen::Matrix3d& KRt, const Eigen::Vector3d& bearing,
                      const Eigen::Vector2d& p0, const Eigen::Vector2d& d,
                      const Eigen::Vector2d& foe, Eigen::Matrix<double, 1, 5>* jacobian);

}  // namespace foeground
