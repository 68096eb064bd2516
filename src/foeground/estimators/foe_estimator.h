#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace foeground {

// Focus of Expansion as the least-squares meeting point of the flow lines, with the paper's
// leave-one-out outlier rejection (Diamantas & Alexis, Sec. 3, eqs. 1-6).
//
// Each flow vector with start r and displacement d defines the line through r along d. The
// paper writes it as alpha^T h = beta with alpha = v - r, v a point on the perpendicular through
// r (eqs. 1-2), beta = alpha^T r, and does not say how far along the perpendicular v lies. The
// natural construction, v = r + d rotated by 90 degrees, gives |alpha| = |d|, so eq. 4 minimises
// sum |d_i|^2 dist(h, line_i)^2: lines of long vectors count more. That is also what the noise
// calls for: a vector of length m with endpoint noise sigma has direction noise sigma / m, so its
// line's distance error grows as 1/m. Unit weights (every line equal) are available as an option;
// on real footage they let the many short, noisy vectors of distant scenery swing the FOE by tens
// of pixels. Weighted or not, all distances reported are Euclidean (unit normals).
//
// Eq. 5 as printed adds a noise term eps_i to C = sum alpha alpha^T; that is a typo (noise does not
// enter the normal equations) and is ignored.
//
// Leave-one-out (Sec. 3): for every vector j the FOE P_j is solved from the other n-1 lines and
// the distance of j to P_j is recorded. The paper calls it "the Euclidean distance d(p_j, P_i)
// between point p_j of the removed vector and the convergence point"; read literally (distance
// from the vector's start point to the FOE) it would reject the vectors farthest from the FOE,
// which are the longest and most informative ones, and measure nothing about consistency. We use
// the distance from P_j to the left-out vector's LINE, which is what makes a vector an outlier.
// All n leave-one-out systems are rank-1 downdates of the full 2x2 system, so the whole step is
// O(n), not n re-solves.
struct FoeEstimatorOptions {
  // Weight of each line in the least squares: |d|^2 (paper's alpha = rotated flow vector) or 1.
  enum class Weighting { kFlowMagnitudeSquared, kUnit };
  Weighting weighting = Weighting::kFlowMagnitudeSquared;
  // Leave-one-out distances above this percentile mark outliers (paper: 90th), in [50, 100].
  double outlier_percentile = 90.0;
  // Rounds of leave-one-out rejection; each round re-runs leave-one-out on the previous round's
  // inliers (paper: 1). >= 1.
  int iterations = 1;
  // Vectors shorter than this carry no usable direction and are not used (pixels, >= 0). They
  // are neither inliers nor outliers of the FOE (reported as such in FoeEstimate::used).
  double min_flow_px = 0.5;
  // Fewer usable vectors than this: no FOE (>= 3; two lines always meet).
  int min_vectors = 8;
  // Reciprocal condition number of the 2x2 normal matrix C below which the lines are called
  // parallel and the FOE undefined (0..1). Parallel flow (pure sideways translation or pure
  // rotation about the vertical axis) puts the FOE at infinity.
  double min_reciprocal_condition = 1e-3;
  // An FOE farther than this from the centre of the vectors' bounding box, in units of the box
  // diagonal, is reported as at infinity (failure) rather than as a huge number (>= 1).
  double max_distance_in_extents = 50.0;

  void Check() const;
};

struct FoeEstimate {
  bool success = false;
  // Why there is no FOE when success is false (empty otherwise).
  std::string failure_reason;
  // The FOE in the coordinates of the input vectors (pixels). Only meaningful when success.
  Eigen::Vector2d foe = Eigen::Vector2d::Zero();
  // Per input vector: took part in the estimation (long enough).
  std::vector<bool> used;
  // Per input vector: used and survived every rejection round.
  std::vector<bool> inlier;
  // Per input vector: distance (px) of its line to the leave-one-out FOE in the last round in
  // which it took part; +inf when that leave-one-out system was singular; 0 for unused vectors.
  std::vector<double> loo_distance;
  int num_used = 0;
  int num_inliers = 0;
  // RMS distance (px) of the inlier lines to the final FOE.
  double rms_distance_px = 0.0;
  // Reciprocal condition number of the final normal matrix.
  double reciprocal_condition = 0.0;
  // True when the majority of inliers point toward the FOE: a focus of contraction (reverse).
  bool contracting = false;
};

// The 2x2 normal equations C h = gamma (paper eq. 5) of a set of lines n_i^T h = b_i, |n_i| = 1.
struct FoeLineSystem {
  Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
  Eigen::Vector2d gamma = Eigen::Vector2d::Zero();
  int n = 0;

  void Add(const Eigen::Vector2d& normal, double offset, double weight = 1.0);
  // Solves C h = gamma (eq. 6) in closed form. Returns false when det(C) is not positive
  // relative to trace(C)^2 * min_reciprocal_condition.
  bool Solve(double min_reciprocal_condition, Eigen::Vector2d* h) const;
  // Reciprocal condition number lambda_min / lambda_max of C (0 for an empty system).
  double ReciprocalCondition() const;
};

// Leave-one-out distances for lines (normals[i], offsets[i]) with weights[i] (empty = all 1)
// restricted to the indices in `subset`: for each j in subset, the distance from line j to the
// weighted least-squares solution of all other lines of the subset. O(|subset|). Singular
// leave-one-out systems give +inf.
std::vector<double> LeaveOneOutDistances(const std::vector<Eigen::Vector2d>& normals,
                                         const std::vector<double>& offsets,
                                         const std::vector<double>& weights,
                                         const std::vector<int>& subset,
                                         double min_reciprocal_condition);

// The whole estimator: starts (p0) and ends (p1) of the flow vectors, in pixels.
FoeEstimate EstimateFoe(const std::vector<Eigen::Vector2d>& p0,
                        const std::vector<Eigen::Vector2d>& p1, const FoeEstimatorOptions& options);

}  // namespace foeground
