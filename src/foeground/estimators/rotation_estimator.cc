#include "foeground/estimators/rotation_estimator.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#endif

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>

#include "foeground/core/cpu_features.h"

namespace foeground {

void RotationEstimatorOptions::Check() const {
  if (!(inlier_angle_rad > 0.0)) {
    throw std::invalid_argument("RotationEstimatorOptions.inlier_angle_rad must be > 0");
  }
  if (iterations < 1)
    throw std::invalid_argument("RotationEstimatorOptions.iterations must be >= 1");
}

void BearingPairs::Assign(const std::vector<Eigen::Vector3d>& u0,
                          const std::vector<Eigen::Vector3d>& u1) {
  if (u0.size() != u1.size()) throw std::invalid_argument("BearingPairs::Assign: sizes differ");
  const size_t n = u0.size();
  for (std::vector<double>* v : {&x0, &y0, &z0, &x1, &y1, &z1}) v->resize(n);
  for (size_t i = 0; i < n; ++i) {
    x0[i] = u0[i].x();
    y0[i] = u0[i].y();
    z0[i] = u0[i].z();
    x1[i] = u1[i].x();
    y1[i] = u1[i].y();
    z1[i] = u1[i].z();
  }
}

namespace {

// Pairs a block of the count covers between checks of whether `need` is still reachable.
constexpr int kBlock = 64;

// (R u0_i) . u1_i in Eigen's order (see CountRotationInliers); this file is compiled with
// -ffp-contract=off, so no multiply-add is fused.
inline double RotatedDot(const BearingPairs& p, const Eigen::Matrix3d& R, int i) {
  const double x = p.x0[i], y = p.y0[i], z = p.z0[i];
  const double a0 = (R(0, 0) * x + R(0, 1) * y) + R(0, 2) * z;
  const double a1 = (R(1, 0) * x + R(1, 1) * y) + R(1, 2) * z;
  const double a2 = (R(2, 2) * z + R(2, 1) * y) + R(2, 0) * x;
  return (a0 * p.x1[i] + a1 * p.y1[i]) + a2 * p.z1[i];
}

// Counts the inliers among pairs [begin, end), one at a time.
int CountRange(const BearingPairs& p, const Eigen::Matrix3d& R, double cos_thr, int begin, int end,
               std::vector<int>* inliers) {
  int count = 0;
  for (int i = begin; i < end; ++i) {
    if (RotatedDot(p, R, i) >= cos_thr) {
      ++count;
      if (inliers) inliers->push_back(i);
    }
  }
  return count;
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define FOEGROUND_ROTATION_AVX2 1
// Four pairs at a time, [begin, begin + 4 * blocks).
__attribute__((target("avx2"))) int CountRangeAvx2(const BearingPairs& p, const Eigen::Matrix3d& R,
                                                   double cos_thr, int begin, int blocks,
                                                   std::vector<int>* inliers) {
  const __m256d r00 = _mm256_set1_pd(R(0, 0)), r01 = _mm256_set1_pd(R(0, 1)),
                r02 = _mm256_set1_pd(R(0, 2)), r10 = _mm256_set1_pd(R(1, 0)),
                r11 = _mm256_set1_pd(R(1, 1)), r12 = _mm256_set1_pd(R(1, 2)),
                r20 = _mm256_set1_pd(R(2, 0)), r21 = _mm256_set1_pd(R(2, 1)),
                r22 = _mm256_set1_pd(R(2, 2)), thr = _mm256_set1_pd(cos_thr);
  int count = 0;
  for (int b = 0; b < blocks; ++b) {
    const int i = begin + 4 * b;
    const __m256d x = _mm256_loadu_pd(&p.x0[i]), y = _mm256_loadu_pd(&p.y0[i]),
                  z = _mm256_loadu_pd(&p.z0[i]);
    const __m256d a0 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(r00, x), _mm256_mul_pd(r01, y)),
                                     _mm256_mul_pd(r02, z));
    const __m256d a1 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(r10, x), _mm256_mul_pd(r11, y)),
                                     _mm256_mul_pd(r12, z));
    const __m256d a2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(r22, z), _mm256_mul_pd(r21, y)),
                                     _mm256_mul_pd(r20, x));
    const __m256d d = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a0, _mm256_loadu_pd(&p.x1[i])),
                                                  _mm256_mul_pd(a1, _mm256_loadu_pd(&p.y1[i]))),
                                    _mm256_mul_pd(a2, _mm256_loadu_pd(&p.z1[i])));
    const int mask = _mm256_movemask_pd(_mm256_cmp_pd(d, thr, _CMP_GE_OQ));
    count += __builtin_popcount(mask);
    if (inliers && mask) {
      for (int k = 0; k < 4; ++k) {
        if (mask & (1 << k)) inliers->push_back(i + k);
      }
    }
  }
  return count;
}

#endif

}  // namespace

int CountRotationInliers(const BearingPairs& pairs, const Eigen::Matrix3d& R, double cos_threshold,
                         int need, std::vector<int>* inliers, bool use_avx2) {
  const int n = pairs.size();
  if (inliers) {
    inliers->clear();
    need = 0;
  }
#if FOEGROUND_ROTATION_AVX2
  const bool avx2 = use_avx2 && CpuHasAvx2();
#else
  const bool avx2 = false;
  (void)use_avx2;
#endif
  int count = 0;
  for (int begin = 0; begin < n; begin += kBlock) {
    // Fewer than `need` reachable with every pair left an inlier: not worth finishing.
    if (need > 0 && count + (n - begin) < need) return count;
    const int end = std::min(n, begin + kBlock);
    int done = begin;
#if FOEGROUND_ROTATION_AVX2
    if (avx2) {
      const int blocks = (end - begin) / 4;
      count += CountRangeAvx2(pairs, R, cos_threshold, begin, blocks, inliers);
      done = begin + 4 * blocks;
    }
#else
    (void)avx2;
#endif
    count += CountRange(pairs, R, cos_threshold, done, end, inliers);
  }
  return count;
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

bool TwoPointRotation(const Eigen::Vector3d& a1, const Eigen::Vector3d& a2,
                      const Eigen::Vector3d& b1, const Eigen::Vector3d& b2, Eigen::Matrix3d* R) {
  const Eigen::Vector3d ap = a1 + a2, am = a1 - a2, bp = b1 + b2, bm = b1 - b2;
  const double nap = ap.norm(), nam = am.norm(), nbp = bp.norm(), nbm = bm.norm();
  constexpr double kMin = 1e-9;
  if (!(nap > kMin && nam > kMin && nbp > kMin && nbm > kMin)) return false;
  const Eigen::Vector3d ea = ap / nap, fa = am / nam, eb = bp / nbp, fb = bm / nbm;
  *R = eb * ea.transpose() + fb * fa.transpose() + eb.cross(fb) * ea.cross(fa).transpose();
  return true;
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
  BearingPairs pairs;
  pairs.Assign(u0, u1);
  std::mt19937 rng(options.seed);
  std::vector<int> best;
  best.reserve(n);  // holds up to n indices: one allocation, not one per doubling
  // The no-rotation hypothesis competes too.
  CountRotationInliers(pairs, Eigen::Matrix3d::Identity(), cos_thr, 0, &best);
  for (int it = 0; it < options.iterations; ++it) {
    const int i = static_cast<int>(rng() % n);
    const int j = static_cast<int>(rng() % n);
    if (i == j || std::abs(u0[i].dot(u0[j])) > 0.99999) continue;  // too close: ill-posed
    Eigen::Matrix3d R;
    if (!TwoPointRotation(u0[i], u0[j], u1[i], u1[j], &R)) {
      const int pair[2] = {i, j};  // not a vector: no allocation per hypothesis
      R = KabschRotation(u0, u1, pair, 2);
    }
    // Only a hypothesis with more inliers than the best replaces it: counted in full (with its
    // indices) only then.
    const int need = static_cast<int>(best.size()) + 1;
    if (CountRotationInliers(pairs, R, cos_thr, need) >= need) {
      CountRotationInliers(pairs, R, cos_thr, 0, &best);
    }
  }
  if (best.size() < 2) {
    est.failure_reason = "no rotation explains two or more correspondences";
    return est;
  }
  // Two refinement rounds on the consensus set.
  for (int round = 0; round < 2; ++round) {
    est.R = KabschRotation(u0, u1, best);
    CountRotationInliers(pairs, est.R, cos_thr, 0, &best);
    if (best.size() < 2) break;
  }
  for (int i : best) est.inlier[i] = true;
  est.num_inliers = static_cast<int>(best.size());
  est.inlier_fraction = static_cast<double>(est.num_inliers) / n;
  est.success = true;
  return est;
}

}  // namespace foeground
