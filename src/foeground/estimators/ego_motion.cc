#include "foeground/estimators/ego_motion.h"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <opencv2/calib3d.hpp>

#include "foeground/core/cpu_features.h"

namespace foeground {

void EgoMotionOptions::Check() const {
  auto fail = [](const char* f, const char* why) {
    throw std::invalid_argument(std::string("EgoMotionOptions.") + f + " " + why);
  };
  if (!(ransac_threshold_px > 0.0)) fail("ransac_threshold_px", "must be > 0");
  if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0)) {
    fail("ransac_confidence", "must be in (0, 1)");
  }
  if (ransac_max_iterations < 1) fail("ransac_max_iterations", "must be >= 1");
  if (!(stationary_threshold_px > 0.0)) fail("stationary_threshold_px", "must be > 0");
  if (!(stationary_inlier_fraction > 0.0 && stationary_inlier_fraction <= 1.0)) {
    fail("stationary_inlier_fraction", "must be in (0, 1]");
  }
  if (min_points < 8) fail("min_points", "must be >= 8");
  if (!(max_rotation_deg > 0.0 && max_rotation_deg <= 180.0)) {
    fail("max_rotation_deg", "must be in (0, 180]");
  }
  if (refinement_iterations < 0) fail("refinement_iterations", "must be >= 0");
  if (!(refinement_huber_px > 0.0)) fail("refinement_huber_px", "must be > 0");
  if (!(max_refinement_shift_px > 0.0)) fail("max_refinement_shift_px", "must be > 0");
}

Eigen::Vector2d Derotate(const Eigen::Matrix3d& K, const Eigen::Matrix3d& K_inv,
                         const Eigen::Matrix3d& R, const Eigen::Vector2d& p1) {
  const Eigen::Vector3d q = K * (R.transpose() * (K_inv * p1.homogeneous()));
  return q.head<2>() / q.z();
}

void DerotationInput::Resize(size_t n) {
  for (std::vector<double>* v : {&ux, &uy, &uz, &px, &py}) v->resize(n);
}

namespace {

// One vector of DerotateMany, in Eigen's order (see the header).
inline Eigen::Vector2d DerotateOne(const Eigen::Matrix3d& K, const Eigen::Matrix3d& R,
                                   const DerotationInput& in, size_t k) {
  const double x = in.ux[k], y = in.uy[k], z = in.uz[k];
  const double v0 = (R(0, 0) * x + R(1, 0) * y) + R(2, 0) * z;  // (R^T u)_0
  const double v1 = (R(0, 1) * x + R(1, 1) * y) + R(2, 1) * z;
  const double v2 = (R(0, 2) * x + R(1, 2) * y) + R(2, 2) * z;
  const double q0 = (K(0, 0) * v0 + K(0, 1) * v1) + K(0, 2) * v2;
  const double q1 = (K(1, 0) * v0 + K(1, 1) * v1) + K(1, 2) * v2;
  const double q2 = (K(2, 2) * v2 + K(2, 1) * v1) + K(2, 0) * v0;
  return {q0 / q2 - in.px[k], q1 / q2 - in.py[k]};
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define FOEGROUND_DEROTATE_AVX2 1
// (a + b) + c.
__attribute__((target("avx2"), always_inline)) inline __m256d Sum3(__m256d a, __m256d b,
                                                                   __m256d c) {
  return _mm256_add_pd(_mm256_add_pd(a, b), c);
}

// Vectors [0, 4 * blocks) four at a time.
__attribute__((target("avx2"))) void DerotateAvx2(const Eigen::Matrix3d& K,
                                                  const Eigen::Matrix3d& R,
                                                  const DerotationInput& in, size_t blocks,
                                                  Eigen::Vector2d* d) {
  const __m256d r00 = _mm256_set1_pd(R(0, 0)), r10 = _mm256_set1_pd(R(1, 0)),
                r20 = _mm256_set1_pd(R(2, 0)), r01 = _mm256_set1_pd(R(0, 1)),
                r11 = _mm256_set1_pd(R(1, 1)), r21 = _mm256_set1_pd(R(2, 1)),
                r02 = _mm256_set1_pd(R(0, 2)), r12 = _mm256_set1_pd(R(1, 2)),
                r22 = _mm256_set1_pd(R(2, 2));
  const __m256d k00 = _mm256_set1_pd(K(0, 0)), k01 = _mm256_set1_pd(K(0, 1)),
                k02 = _mm256_set1_pd(K(0, 2)), k10 = _mm256_set1_pd(K(1, 0)),
                k11 = _mm256_set1_pd(K(1, 1)), k12 = _mm256_set1_pd(K(1, 2)),
                k20 = _mm256_set1_pd(K(2, 0)), k21 = _mm256_set1_pd(K(2, 1)),
                k22 = _mm256_set1_pd(K(2, 2));
  for (size_t blk = 0; blk < blocks; ++blk) {
    const size_t k = 4 * blk;
    const __m256d x = _mm256_loadu_pd(&in.ux[k]), y = _mm256_loadu_pd(&in.uy[k]),
                  z = _mm256_loadu_pd(&in.uz[k]);
    const __m256d v0 = Sum3(_mm256_mul_pd(r00, x), _mm256_mul_pd(r10, y), _mm256_mul_pd(r20, z));
    const __m256d v1 = Sum3(_mm256_mul_pd(r01, x), _mm256_mul_pd(r11, y), _mm256_mul_pd(r21, z));
    const __m256d v2 = Sum3(_mm256_mul_pd(r02, x), _mm256_mul_pd(r12, y), _mm256_mul_pd(r22, z));
    const __m256d q0 = Sum3(_mm256_mul_pd(k00, v0), _mm256_mul_pd(k01, v1), _mm256_mul_pd(k02, v2));
    const __m256d q1 = Sum3(_mm256_mul_pd(k10, v0), _mm256_mul_pd(k11, v1), _mm256_mul_pd(k12, v2));
    const __m256d q2 = Sum3(_mm256_mul_pd(k22, v2), _mm256_mul_pd(k21, v1), _mm256_mul_pd(k20, v0));
    const __m256d dx = _mm256_sub_pd(_mm256_div_pd(q0, q2), _mm256_loadu_pd(&in.px[k]));
    const __m256d dy = _mm256_sub_pd(_mm256_div_pd(q1, q2), _mm256_loadu_pd(&in.py[k]));
    // Interleave to (x, y) pairs: lanes (0 1) and (2 3) of the unpacked halves.
    const __m256d lo = _mm256_unpacklo_pd(dx, dy);  // x0 y0 x2 y2
    const __m256d hi = _mm256_unpackhi_pd(dx, dy);  // x1 y1 x3 y3
    double* out = d[k].data();
    _mm256_storeu_pd(out, _mm256_permute2f128_pd(lo, hi, 0x20));      // x0 y0 x1 y1
    _mm256_storeu_pd(out + 4, _mm256_permute2f128_pd(lo, hi, 0x31));  // x2 y2 x3 y3
  }
}

#endif

}  // namespace

void DerotateMany(const Eigen::Matrix3d& K, const Eigen::Matrix3d& R, const DerotationInput& in,
                  std::vector<Eigen::Vector2d>* d, bool use_avx2) {
  const size_t n = in.size();
  d->resize(n);
  size_t done = 0;
#if FOEGROUND_DEROTATE_AVX2
  if (use_avx2 && CpuHasAvx2()) {
    DerotateAvx2(K, R, in, n / 4, d->data());
    done = n / 4 * 4;
  }
#else
  (void)use_avx2;
#endif
  for (size_t k = done; k < n; ++k) (*d)[k] = DerotateOne(K, R, in, k);
}

namespace {

// RadialResidual's gradient from the parts RefineJointly keeps: rho = p0 - foe, its floored
// length, the de-rotated flow d and the residual r. j: rotation (3), FOE (2).
// d depends on w through q = K R^T exp(-w) u ~ K R^T (u + u x w): dq/dw = M [u]x with
// M = K R^T, and dr/dq = dr/dd dd/dq = g^T. So dr/dw = g^T M [u]x, i.e. (M^T g) x u.
// rho = p0 - foe; beyond the floor the length depends on the FOE too.
inline void RadialGradient(const Eigen::Matrix3d& M, double ux, double uy, double uz, double rho_x,
                           double rho_y, double length, double dx, double dy, double r,
                           double j[5]) {
  const double q0 = M(0, 0) * ux + M(0, 1) * uy + M(0, 2) * uz;
  const double q1 = M(1, 0) * ux + M(1, 1) * uy + M(1, 2) * uz;
  const double q2 = M(2, 0) * ux + M(2, 1) * uy + M(2, 2) * uz;
  const double s = 1.0 / (length * q2);
  const double g0 = -rho_y * s, g1 = rho_x * s, g2 = (rho_y * q0 - rho_x * q1) * s / q2;
  const double h0 = M(0, 0) * g0 + M(1, 0) * g1 + M(2, 0) * g2;
  const double h1 = M(0, 1) * g0 + M(1, 1) * g1 + M(2, 1) * g2;
  const double h2 = M(0, 2) * g0 + M(1, 2) * g1 + M(2, 2) * g2;
  j[0] = h1 * uz - h2 * uy;  // h x u
  j[1] = h2 * ux - h0 * uz;
  j[2] = h0 * uy - h1 * ux;
  const double inv_l = 1.0 / length;
  j[3] = -dy * inv_l;
  j[4] = dx * inv_l;
  if (length > 20.0) {  // |rho| = length
    const double t = r * inv_l * inv_l;
    j[3] += t * rho_x;
    j[4] += t * rho_y;
  }
}

}  // namespace

double RadialResidual(const Eigen::Matrix3d& KRt, const Eigen::Vector3d& bearing,
                      const Eigen::Vector2d& p0, const Eigen::Vector2d& d,
                      const Eigen::Vector2d& foe, Eigen::Matrix<double, 1, 5>* jacobian) {
  const Eigen::Vector2d rho = p0 - foe;
  const double length = std::max(rho.norm(), 20.0);
  const double r = (rho.x() * d.y() - rho.y() * d.x()) / length;
  if (jacobian) {
    double j[5];
    RadialGradient(KRt, bearing.x(), bearing.y(), bearing.z(), rho.x(), rho.y(), length, d.x(),
                   d.y(), r, j);
    for (int k = 0; k < 5; ++k) (*jacobian)(k) = j[k];
  }
  return r;
}

namespace {

// RefineJointly's residuals at one parameter vector, with their two parts: the de-rotated
// flows (which depend on the rotation only) and the radial directions and floored lengths
// (the FOE only).
struct RefinementEval {
  std::vector<Eigen::Vector2d> d, radial;
  std::vector<double> length;
  Eigen::VectorXd r;
};

}  // namespace

// Joint Levenberg-Marquardt refinement of rotation and FOE from m->R, m->foe and m->inlier
// (see the header), with one re-selection of inliers over all vectors.
void RefineJointly(const Eigen::Matrix3d& K, const Eigen::Matrix3d& K_inv,
                   const std::vector<Eigen::Vector2d>& p0, const std::vector<Eigen::Vector2d>& p1,
                   const EgoMotionOptions& options, EgoMotion* m_out) {
  EgoMotion& m = *m_out;
  const int n = static_cast<int>(p0.size());
  // Two rounds: the essential matrix's inlier set is biased toward its own (coupled) solution,
  // so after the first round inliers are re-selected by the refined geometric residual over all
  // vectors, and the refinement runs again.
  using Eval = RefinementEval;
  Eval evals[2];            // the current parameters, a step tried
  DerotationInput bearing;  // K^-1 p1 and p0 of the inliers
  for (int round = 0; round < 2 && m.foe && options.refinement_iterations > 0; ++round) {
    std::vector<int> idx;
    idx.reserve(n);  // one allocation, not one per doubling
    for (int i = 0; i < n; ++i) {
      if (m.inlier[i]) idx.push_back(i);
    }
    if (static_cast<int>(idx.size()) < options.min_points) break;
    Eigen::Matrix<double, 5, 1> x;
    x << 0, 0, 0, m.foe->x(), m.foe->y();  // rotation increment (axis-angle) on top of R, FOE
    // The current rotation; x's rotation part is an increment on top of it, folded into it at
    // every accepted step.
    Eigen::Matrix3d R0 = m.R;
    // The residuals split into a part of the rotation alone (the de-rotated flow d) and one of
    // the FOE alone (the radial direction and its floored length); the bearings K^-1 p1 are
    // made once.
    const size_t num = idx.size();
    bearing.Resize(num);
    for (size_t k = 0; k < num; ++k) {
      bearing.Set(k, K_inv * p1[idx[k]].homogeneous(), p0[idx[k]]);
    }
    auto rotation_of = [&](const Eigen::Matrix<double, 5, 1>& v) {
      const Eigen::Vector3d w = v.head<3>();
      const double angle = w.norm();
      const Eigen::Matrix3d dR = angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix()
                                           : Eigen::Matrix3d::Identity();
      return Eigen::Matrix3d(dR * R0);
    };
    auto foe_part = [&](const Eigen::Vector2d& foe, std::vector<Eigen::Vector2d>* radial,
                        std::vector<double>* length) {
      radial->resize(num);
      length->resize(num);
      for (size_t k = 0; k < num; ++k) {
        (*radial)[k] = p0[idx[k]] - foe;
        // The floor keeps points next to the FOE, whose radial direction is undefined, from
        // dominating.
        (*length)[k] = std::max((*radial)[k].norm(), 20.0);
      }
    };
    // Distance of the de-rotated end from the line through p0 and the FOE.
    auto combine = [&](const Eval& rot, const Eval& foe, Eigen::VectorXd* r) {
      r->resize(static_cast<Eigen::Index>(num));
      for (size_t k = 0; k < num; ++k) {
        const Eigen::Vector2d& d = rot.d[k];
        const Eigen::Vector2d& radial = foe.radial[k];
        (*r)(static_cast<Eigen::Index>(k)) =
            (radial.x() * d.y() - radial.y() * d.x()) / foe.length[k];
      }
    };
    // The rotation part, the de-rotated flow, is DerotateMany's (Derotate(K, K_inv, R, p1) - p0).
    auto evaluate = [&](const Eigen::Matrix<double, 5, 1>& v, Eval* e) {
      DerotateMany(K, rotation_of(v), bearing, &e->d);
      foe_part(v.tail<2>(), &e->radial, &e->length);
      combine(*e, *e, &e->r);
    };
    double lambda = 1e-3;
    Eval& cur = evals[0];
    Eval& tried = evals[1];
    evaluate(x, &cur);
    auto cost = [&](const Eigen::VectorXd& res) {
      double c = 0.0;  // Huber
      const double h = options.refinement_huber_px;
      for (Eigen::Index k = 0; k < res.size(); ++k) {
        const double a = std::abs(res(k));
        c += a <= h ? 0.5 * a * a : h * (a - 0.5 * h);
      }
      return c;
    };
    double c = cost(cur.r);
    Eigen::Matrix<double, 5, 5> H_last = Eigen::Matrix<double, 5, 5>::Zero();
    for (int it = 0; it < options.refinement_iterations; ++it) {
      const Eigen::VectorXd& r = cur.r;
      // Gauss-Newton system of the Huber loss (IRLS weights) with the closed-form gradient of
      // each residual (RadialResidual) at the current rotation R0, x's rotation part being 0.
      const Eigen::Matrix3d KRt = K * R0.transpose();
      // The 15 distinct entries of H (upper triangle, row by row) and g, summed in scalars.
      double hs[15] = {}, gs[5] = {};
      const double huber = options.refinement_huber_px;
      for (size_t k = 0; k < num; ++k) {
        const double rk = r(static_cast<Eigen::Index>(k));
        double j[5];
        RadialGradient(KRt, bearing.ux[k], bearing.uy[k], bearing.uz[k], cur.radial[k].x(),
                       cur.radial[k].y(), cur.length[k], cur.d[k].x(), cur.d[k].y(), rk, j);
        const double a = std::abs(rk);
        const double wk = a <= huber ? 1.0 : huber / a;
        for (int p = 0, e = 0; p < 5; ++p) {
          const double wj = wk * j[p];
          gs[p] += wj * rk;
          for (int q = p; q < 5; ++q, ++e) hs[e] += wj * j[q];
        }
      }
      Eigen::Matrix<double, 5, 5> H;
      Eigen::Matrix<double, 5, 1> g;
      for (int p = 0, e = 0; p < 5; ++p) {
        g(p) = gs[p];
        for (int q = p; q < 5; ++q, ++e) H(p, q) = H(q, p) = hs[e];
      }
      H_last = H;
      bool improved = false;
      for (int tries = 0; tries < 6 && !improved; ++tries) {
        Eigen::Matrix<double, 5, 5> A = H;
        A.diagonal() *= (1.0 + lambda);
        const Eigen::Matrix<double, 5, 1> dx = -A.ldlt().solve(g);
        if (!dx.allFinite()) break;
        const Eigen::Matrix<double, 5, 1> x_try = x + dx;
        evaluate(x_try, &tried);
        const double c_try = cost(tried.r);
        if (c_try < c) {
          // Re-based: the rotation moves into R0, so the next linearisation is again at 0.
          R0 = rotation_of(x_try);
          x = x_try;
          x.head<3>().setZero();
          std::swap(cur, tried);
          improved = (c - c_try) > 1e-12 * c;
          c = c_try;
          lambda = std::max(1e-9, lambda * 0.3);
          if (!improved) break;
        } else {
          lambda *= 10.0;
        }
      }
      if (!improved) break;
    }
    const Eigen::VectorXd& r = cur.r;
    const Eigen::Vector2d foe = x.tail<2>();
    if ((foe - *m.foe).norm() <= options.max_refinement_shift_px && foe.allFinite()) {
      m.R = R0;
      m.foe = foe;
      const Eigen::Vector3d d = K_inv * foe.homogeneous();
      m.direction = (m.reversing ? -d : d).normalized();
    }
    m.rms_residual_px = std::sqrt(r.squaredNorm() / std::max<Eigen::Index>(1, r.size()));
    // Gauss-Newton covariance; the FOE block of the inverse marginalises the rotation.
    const Eigen::Matrix<double, 5, 5> cov =
        m.rms_residual_px * m.rms_residual_px * H_last.inverse();
    if (cov.allFinite()) m.foe_covariance = cov.bottomRightCorner<2, 2>();
    if (round == 0) {
      // Re-select: within 3 sigma of the refined model (sigma from the robust RMS, floored at
      // the RANSAC threshold / 3 so a perfect fit does not reject everything).
      const double thr = 3.0 * std::max(m.rms_residual_px, options.ransac_threshold_px / 3.0);
      const Eigen::Vector2d foe_now = *m.foe;
      int count = 0;
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector2d d = Derotate(K, K_inv, m.R, p1[i]) - p0[i];
        const Eigen::Vector2d radial = p0[i] - foe_now;
        const double res =
            (radial.x() * d.y() - radial.y() * d.x()) / std::max(radial.norm(), 20.0);
        // Static flow also points away from the FOE (toward it when reversing).
        const bool outward = (d.dot(radial) >= 0.0) != m.reversing || d.norm() < 0.5;
        m.inlier[i] = std::abs(res) <= thr && outward;
        count += m.inlier[i];
      }
      m.num_inliers = count;
    }
  }
}

EgoMotion EstimateEgoMotion(const Eigen::Matrix3d& K, const std::vector<Eigen::Vector2d>& p0,
                            const std::vector<Eigen::Vector2d>& p1, const EgoMotionOptions& options,
                            std::optional<Eigen::Vector2d> prior_foe) {
  options.Check();
  EgoMotion m;
  const int n = static_cast<int>(p0.size());
  m.inlier.assign(n, false);
  if (n < options.min_points) {
    m.failure_reason = "too few correspondences for ego-motion (" + std::to_string(n) + ")";
    return m;
  }
  const Eigen::Matrix3d K_inv = K.inverse();
  const double f = 0.5 * (K(0, 0) + K(1, 1));

  // 1. Stationary test: one rotation for (nearly) everything.
  std::vector<Eigen::Vector3d> b0(n), b1(n);
  for (int i = 0; i < n; ++i) {
    b0[i] = K_inv * p0[i].homogeneous();
    b1[i] = K_inv * p1[i].homogeneous();
  }
  RotationEstimatorOptions rot_opt;
  rot_opt.inlier_angle_rad = options.stationary_threshold_px / f;
  const RotationEstimate rot = EstimateRotation(b0, b1, rot_opt);
  m.rotation_only_fraction = rot.inlier_fraction;
  if (rot.success) m.rotation_only_R = rot.R;
  if (rot.success && rot.inlier_fraction >= options.stationary_inlier_fraction) {
    m.R = rot.R;
    m.stationary = true;
    m.inlier = rot.inlier;
    m.num_inliers = rot.num_inliers;
    m.success = true;
    return m;
  }

  // 2. Essential matrix (USAC MAGSAC++) and its decomposition.
  std::vector<cv::Point2d> c0(n), c1(n);
  for (int i = 0; i < n; ++i) {
    c0[i] = {p0[i].x(), p0[i].y()};
    c1[i] = {p1[i].x(), p1[i].y()};
  }
  cv::Mat Kcv(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) Kcv.at<double>(r, c) = K(r, c);
  }
  cv::Mat mask;
  int best_votes = -1;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  // MAGSAC++ first; plain RANSAC if it returns nothing plausible (it occasionally converges on
  // a wrong model when much of the scene is far away).
  for (const int method : {cv::USAC_MAGSAC, cv::RANSAC}) {
    cv::Mat E;
    try {
      E = cv::findEssentialMat(c0, c1, Kcv, method, options.ransac_confidence,
                               options.ransac_threshold_px, options.ransac_max_iterations, mask);
    } catch (const cv::Exception&) {
      continue;
    }
    if (E.empty() || E.rows < 3 || E.cols != 3 || mask.empty()) continue;
    // Decompose every returned E into its four (R, t) and vote by cheirality, but only among
    // rotations a vehicle can make in one frame: with a distant scene the cheirality vote is
    // weak and cv::recoverPose can pick a "twisted pair" solution rotated by tens of degrees.
    const double max_angle = options.max_rotation_deg * M_PI / 180.0;
    double best_angle = 0.0;
    best_votes = -1;
    for (int k = 0; k + 3 <= E.rows; k += 3) {
      cv::Mat R1, R2, tc;
      cv::decomposeEssentialMat(E.rowRange(k, k + 3), R1, R2, tc);
      for (const cv::Mat& Rc : {R1, R2}) {
        Eigen::Matrix3d R;
        for (int r = 0; r < 3; ++r) {
          for (int c = 0; c < 3; ++c) R(r, c) = Rc.at<double>(r, c);
        }
        const double angle = Eigen::AngleAxisd(R).angle();
        if (angle > max_angle) continue;
        const Eigen::Vector3d t0(tc.at<double>(0), tc.at<double>(1), tc.at<double>(2));
        for (double sign : {1.0, -1.0}) {
          const Eigen::Vector3d tt = sign * t0;
          int votes = 0;
          for (int i = 0; i < n; ++i) {
            if (!mask.at<unsigned char>(i)) continue;
            // Depths (l0, l1) with l1 b1 = l0 R b0 + t, least squares.
            Eigen::Matrix<double, 3, 2> A;
            A.col(0) = R * b0[i];
            A.col(1) = -b1[i];
            const Eigen::Vector2d l = (A.transpose() * A).ldlt().solve(-A.transpose() * tt);
            votes += (l(0) > 0.0 && l(1) > 0.0) ? 1 : 0;
          }
          if (votes > best_votes || (votes == best_votes && angle < best_angle)) {
            best_votes = votes;
            best_angle = angle;
            m.R = R;
            t = tt;
          }
        }
      }
    }
    if (best_votes >= options.min_points) break;
  }
  if (best_votes < options.min_points) {
    m.failure_reason = "no essential-matrix solution with a plausible rotation and points in front";
    return m;
  }
  m.direction = (-m.R.transpose() * t).normalized();
  m.reversing = m.direction.z() < 0.0;
  for (int i = 0; i < n; ++i) m.inlier[i] = mask.at<unsigned char>(i) != 0;
  m.num_inliers = best_votes;
  if (std::abs(m.direction.z()) > 1e-3) {
    const Eigen::Vector3d q = K * m.direction;
    m.foe = q.head<2>() / q.z();
  }

  // 3. Joint refinement, from the essential matrix's solution and, when given, from the
  // previous frame's FOE with the pure-rotation fit's R: the FOE moves little from frame to
  // frame, and when the scene is far or the motion slow the essential matrix alone can land on
  // the wrong side of the bas-relief ambiguity. The start that ends with more inliers wins.
  RefineJointly(K, K_inv, p0, p1, options, &m);
  if (prior_foe && prior_foe->allFinite() && m.foe && (*m.foe - *prior_foe).norm() > 10.0) {
    EgoMotion alt = m;
    alt.foe = *prior_foe;
    alt.R = rot.success ? rot.R : m.R;
    alt.inlier.assign(n, true);
    RefineJointly(K, K_inv, p0, p1, options, &alt);
    if (alt.num_inliers > m.num_inliers) {
      alt.direction = (K_inv * alt.foe->homogeneous()).normalized();
      if (alt.reversing) alt.direction = -alt.direction;
      m = alt;
    }
  }
  m.success = true;
  return m;
}

}  // namespace foeground
