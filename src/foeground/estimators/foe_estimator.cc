#include "foeground/estimators/foe_estimator.h"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/LU>

#include "foeground/estimators/statistics.h"

namespace foeground {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Closed-form solve of a symmetric 2x2 system with a conditioning guard.
bool Solve2x2(const Eigen::Matrix2d& C, const Eigen::Vector2d& g, double min_rcond,
              Eigen::Vector2d* h) {
  const double a = C(0, 0), b = C(0, 1), d = C(1, 1);
  const double tr = a + d;
  const double det = a * d - b * b;
  if (!(tr > 0.0)) return false;
  // For a PSD 2x2 matrix with eigenvalue ratio r = l_min / l_max, det / tr^2 = r / (1 + r)^2,
  // which is increasing in r: compare against its value at r = min_rcond, no square root.
  if (!(det > tr * tr * min_rcond / ((1.0 + min_rcond) * (1.0 + min_rcond)))) return false;
  (*h)(0) = (d * g(0) - b * g(1)) / det;
  (*h)(1) = (a * g(1) - b * g(0)) / det;
  return std::isfinite((*h)(0)) && std::isfinite((*h)(1));
}

}  // namespace

void FoeEstimatorOptions::Check() const {
  if (!(outlier_percentile >= 50.0 && outlier_percentile <= 100.0)) {
    throw std::invalid_argument("FoeEstimatorOptions.outlier_percentile must be in [50, 100]");
  }
  if (iterations < 1) throw std::invalid_argument("FoeEstimatorOptions.iterations must be >= 1");
  if (!(min_flow_px >= 0.0)) {
    throw std::invalid_argument("FoeEstimatorOptions.min_flow_px must be >= 0");
  }
  if (min_vectors < 3) throw std::invalid_argument("FoeEstimatorOptions.min_vectors must be >= 3");
  if (!(min_reciprocal_condition > 0.0 && min_reciprocal_condition < 1.0)) {
    throw std::invalid_argument("FoeEstimatorOptions.min_reciprocal_condition must be in (0, 1)");
  }
  if (!(max_distance_in_extents >= 1.0)) {
    throw std::invalid_argument("FoeEstimatorOptions.max_distance_in_extents must be >= 1");
  }
}

void FoeLineSystem::Add(const Eigen::Vector2d& normal, double offset, double weight) {
  C.noalias() += weight * normal * normal.transpose();
  gamma.noalias() += weight * offset * normal;
  ++n;
}

bool FoeLineSystem::Solve(double min_reciprocal_condition, Eigen::Vector2d* h) const {
  return Solve2x2(C, gamma, min_reciprocal_condition, h);
}

double FoeLineSystem::ReciprocalCondition() const {
  const double tr = C.trace();
  if (!(tr > 0.0)) return 0.0;
  const double det = C.determinant();
  const double disc = std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  const double l_max = 0.5 * tr + disc;
  const double l_min = std::max(0.0, 0.5 * tr - disc);
  return l_max > 0.0 ? l_min / l_max : 0.0;
}

std::vector<double> LeaveOneOutDistances(const std::vector<Eigen::Vector2d>& normals,
                                         const std::vector<double>& offsets,
                                         const std::vector<double>& weights,
                                         const std::vector<int>& subset,
                                         double min_reciprocal_condition) {
  FoeLineSystem full;
  auto w = [&weights](int i) { return weights.empty() ? 1.0 : weights[i]; };
  for (int i : subset) full.Add(normals[i], offsets[i], w(i));
  std::vector<double> distances(subset.size(), kInf);
  for (size_t k = 0; k < subset.size(); ++k) {
    const int j = subset[k];
    // Rank-1 downdate: C_-j = C - n_j n_j^T, gamma_-j = gamma - b_j n_j.
    const Eigen::Matrix2d C = full.C - w(j) * normals[j] * normals[j].transpose();
    const Eigen::Vector2d g = full.gamma - w(j) * offsets[j] * normals[j];
    Eigen::Vector2d h;
    if (Solve2x2(C, g, min_reciprocal_condition, &h)) {
      distances[k] = std::abs(normals[j].dot(h) - offsets[j]);
    }
  }
  return distances;
}

FoeEstimate EstimateFoe(const std::vector<Eigen::Vector2d>& p0,
                        const std::vector<Eigen::Vector2d>& p1,
                        const FoeEstimatorOptions& options) {
  options.Check();
  if (p0.size() != p1.size()) throw std::invalid_argument("EstimateFoe: p0 and p1 differ in size");
  const int n = static_cast<int>(p0.size());
  FoeEstimate est;
  est.used.assign(n, false);
  est.inlier.assign(n, false);
  est.loo_distance.assign(n, 0.0);

  // Work in coordinates centred on the mean start point: the downdated 2x2 systems then stay
  // well scaled whatever the image size.
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  std::vector<int> subset;
  subset.reserve(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d d = p1[i] - p0[i];
    if (!p0[i].allFinite() || !p1[i].allFinite()) continue;
    if (!(d.norm() >= options.min_flow_px) || d.norm() == 0.0) continue;
    subset.push_back(i);
    centre += p0[i];
  }
  est.num_used = static_cast<int>(subset.size());
  for (int i : subset) est.used[i] = true;
  if (est.num_used < options.min_vectors) {
    est.failure_reason = est.num_used == 0 && n > 0
                             ? "near-zero flow: no vector is long enough"
                             : "too few flow vectors (" + std::to_string(est.num_used) + " < " +
                                   std::to_string(options.min_vectors) + ")";
    return est;
  }
  centre /= static_cast<double>(subset.size());

  // Line of vector i: unit normal n_i perpendicular to its direction, offset b_i = n_i . r_i
  // (paper eqs. 1-2 with |alpha| = 1).
  std::vector<Eigen::Vector2d> normals(n, Eigen::Vector2d::Zero());
  std::vector<double> offsets(n, 0.0);
  std::vector<double> weights(n, 1.0);
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(kInf), hi = -lo;
  for (int i : subset) {
    const Eigen::Vector2d flow = p1[i] - p0[i];
    const Eigen::Vector2d d = flow.normalized();
    normals[i] = Eigen::Vector2d(-d.y(), d.x());
    if (options.weighting == FoeEstimatorOptions::Weighting::kFlowMagnitudeSquared) {
      weights[i] = flow.squaredNorm();
    }
    offsets[i] = normals[i].dot(p0[i] - centre);
    lo = lo.cwiseMin(p0[i]);
    hi = hi.cwiseMax(p0[i]);
  }

  for (int round = 0; round < options.iterations; ++round) {
    const std::vector<double> dist =
        LeaveOneOutDistances(normals, offsets, weights, subset, options.min_reciprocal_condition);
    for (size_t k = 0; k < subset.size(); ++k) est.loo_distance[subset[k]] = dist[k];
    const double threshold = Percentile(dist, options.outlier_percentile);
    std::vector<int> kept;
    kept.reserve(subset.size());
    for (size_t k = 0; k < subset.size(); ++k) {
      // Strictly above the percentile is an outlier ("beyond the 90th percentile").
      if (dist[k] <= threshold) kept.push_back(subset[k]);
    }
    if (static_cast<int>(kept.size()) < options.min_vectors) break;  // keep the last good set
    subset.swap(kept);
  }

  FoeLineSystem system;
  for (int i : subset) system.Add(normals[i], offsets[i], weights[i]);
  est.reciprocal_condition = system.ReciprocalCondition();
  Eigen::Vector2d h;
  if (!system.Solve(options.min_reciprocal_condition, &h)) {
    est.failure_reason = "flow lines are (nearly) parallel: FOE at infinity (ill-conditioned C)";
    return est;
  }
  const double extent = std::max((hi - lo).norm(), 1.0);
  if (h.norm() > options.max_distance_in_extents * extent) {
    est.failure_reason = "FOE too far outside the image: lines nearly parallel";
    return est;
  }
  est.foe = h + centre;
  double sq = 0.0;
  int toward = 0;
  for (int i : subset) {
    est.inlier[i] = true;
    const double r = normals[i].dot(h) - offsets[i];
    sq += r * r;  // unweighted: a distance in pixels
    // A vector pointing toward the FOE means contraction.
    if ((p1[i] - p0[i]).dot(est.foe - p0[i]) > 0.0) ++toward;
  }
  est.num_inliers = static_cast<int>(subset.size());
  est.rms_distance_px = std::sqrt(sq / est.num_inliers);
  est.contracting = 2 * toward > est.num_inliers;
  est.success = true;
  return est;
}

}  // namespace foeground
