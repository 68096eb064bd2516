#include "foeground/estimators/ego_motion.h"

#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <Eigen/LU>

namespace foeground {
namespace {

// Static points 4..40 m ahead seen by a camera (f = 800, 1280x720) that moves by `c` (frame t-1
// coordinates) and rotates by `R`, with pixel noise; a fraction of independently moving points.
struct Pairs {
  std::vector<Eigen::Vector2d> p0, p1;
  std::vector<bool> moving;
};

Eigen::Matrix3d TestK() {
  Eigen::Matrix3d K;
  K << 800, 0, 640, 0, 800, 360, 0, 0, 1;
  return K;
}

Pairs MakePairs(const Eigen::Matrix3d& R, const Eigen::Vector3d& c, double noise_px, unsigned seed,
                double mover_fraction = 0.1, int n = 400) {
  const Eigen::Matrix3d K = TestK();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-10, 10), uy(-4, 1.5), uz(4, 40);
  std::normal_distribution<double> noise(0.0, noise_px);
  Pairs p;
  while (static_cast<int>(p.p0.size()) < n) {
    const Eigen::Vector3d X(ux(rng), uy(rng), uz(rng));
    const bool moving =
        mover_fraction > 0 && p.p0.size() % static_cast<size_t>(1.0 / mover_fraction) == 0;
    const Eigen::Vector3d Xm = moving ? X + Eigen::Vector3d(0.8, 0, -0.5) : X;
    const Eigen::Vector3d X1 = R * (Xm - c);
    if (X1.z() < 1.0) continue;
    const Eigen::Vector3d a = K * X, b = K * X1;
    const Eigen::Vector2d q0 = a.head<2>() / a.z(), q1 = b.head<2>() / b.z();
    if (q0.x() < 0 || q0.y() < 0 || q0.x() > 1280 || q0.y() > 720) continue;
    p.p0.push_back(q0 + Eigen::Vector2d(noise(rng), noise(rng)));
    p.p1.push_back(q1 + Eigen::Vector2d(noise(rng), noise(rng)));
    p.moving.push_back(moving);
  }
  return p;
}

TEST(EgoMotion, ForwardDrivingWithYaw) {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(1.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d c(0.05, 0.0, 1.0);
  for (unsigned seed = 1; seed <= 8; ++seed) {
    for (double movers : {0.0, 0.1}) {
      const Pairs p = MakePairs(R, c, 0.3, seed, movers);
      const EgoMotion m = EstimateEgoMotion(TestK(), p.p0, p.p1, EgoMotionOptions());
      ASSERT_TRUE(m.success) << m.failure_reason;
      EXPECT_FALSE(m.stationary);
      EXPECT_FALSE(m.reversing);
      EXPECT_LT(Eigen::AngleAxisd(m.R.transpose() * R).angle(), 0.05 * M_PI / 180.0);
      ASSERT_TRUE(m.foe.has_value());
      const Eigen::Vector2d true_foe(640 + 800 * 0.05, 360);
      // Within 4 sigma of the estimate's own covariance (Mahalanobis distance, 2 dof:
      // P(> 4) = exp(-8) = 3e-4), and that covariance is small: a few pixels.
      const Eigen::Vector2d e = *m.foe - true_foe;
      EXPECT_LT(std::sqrt(e.dot(m.foe_covariance.inverse() * e)), 4.0) << m.foe->transpose();
      EXPECT_LT(std::sqrt(m.foe_covariance.trace()), 5.0);
      int movers_in = 0;
      for (size_t i = 0; i < p.p0.size(); ++i) movers_in += p.moving[i] && m.inlier[i];
      EXPECT_LT(movers_in, 10);
    }
  }
}

TEST(EgoMotion, StoppedVehicleIsStationary) {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.2 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Pairs p = MakePairs(R, Eigen::Vector3d::Zero(), 0.15, 2);
  const EgoMotion m = EstimateEgoMotion(TestK(), p.p0, p.p1, EgoMotionOptions());
  ASSERT_TRUE(m.success);
  EXPECT_TRUE(m.stationary);
  EXPECT_FALSE(m.foe.has_value());
  EXPECT_LT(Eigen::AngleAxisd(m.R.transpose() * R).angle(), 0.02 * M_PI / 180.0);
  ASSERT_TRUE(m.rotation_only_R.has_value());
  EXPECT_TRUE(m.rotation_only_R->isApprox(m.R));
}

// A panning camera that shifts 2 cm sideways per frame (hand-held): the pure-rotation fit is
// reported even though the camera is not stationary, and its rotation is the pan's (to 0.1 deg:
// the far points, which the parallax hardly moves, decide it). The essential matrix's FOE is not
// determined here: the pan trades against a sideways translation (bas-relief ambiguity), and
// across seeds the FOE lands anywhere from inside the image (sigma 4-13 px) to 1e4 px out. The
// classifier falls back on the rotation when the FOE's sigma says so
// (GeometricClassifierOptions::max_foe_sigma_px).
TEST(EgoMotion, PanReportsItsPureRotationFit) {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(1.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (unsigned seed = 1; seed <= 10; ++seed) {
    const Pairs p = MakePairs(R, Eigen::Vector3d(0.02, 0, 0), 0.3, seed);
    const EgoMotion m = EstimateEgoMotion(TestK(), p.p0, p.p1, EgoMotionOptions());
    ASSERT_TRUE(m.success) << m.failure_reason;
    EXPECT_FALSE(m.stationary) << seed;
    ASSERT_TRUE(m.rotation_only_R.has_value());
    EXPECT_LT(Eigen::AngleAxisd(m.rotation_only_R->transpose() * R).angle(), 0.1 * M_PI / 180.0)
        << seed;
  }
}

TEST(EgoMotion, ReversingIsAFocusOfContraction) {
  const Pairs p = MakePairs(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -0.5), 0.2, 3);
  const EgoMotion m = EstimateEgoMotion(TestK(), p.p0, p.p1, EgoMotionOptions());
  ASSERT_TRUE(m.success);
  EXPECT_TRUE(m.reversing);
  ASSERT_TRUE(m.foe.has_value());
  EXPECT_LT((*m.foe - Eigen::Vector2d(640, 360)).norm(), 5.0);
}

TEST(EgoMotion, DerotateRemovesRotation) {
  const Eigen::Matrix3d K = TestK();
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.03, Eigen::Vector3d(0.2, 1, 0).normalized()).toRotationMatrix();
  const Eigen::Vector3d X(1.0, -0.5, 10.0);
  const Eigen::Vector3d a = K * X, b = K * (R * X);
  EXPECT_NEAR((Derotate(K, K.inverse(), R, b.head<2>() / b.z()) - a.head<2>() / a.z()).norm(), 0.0,
              1e-9);
}

// RadialResidual's closed-form gradient against central differences of the residual itself
// (de-rotating with Derotate), for vectors near and far from the FOE (both sides of the 20 px
// floor) and rotations small and large. Steps 1e-6 rad / 1e-4 px: the differences' truncation
// error is ~1e-12 relative, their rounding ~1e-16 / 1e-6 = 1e-10, so 1e-6 relative is ample.
TEST(EgoMotion, RadialResidualGradientMatchesCentralDifferences) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> px(0.0, 1280.0);
  const Eigen::Matrix3d K = TestK(), K_inv = K.inverse();
  for (int trial = 0; trial < 200; ++trial) {
    const double angle = trial % 2 == 0 ? 0.01 * g(rng) : 0.2 * g(rng);
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(angle, Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized())
            .toRotationMatrix();
    const Eigen::Vector2d foe(640 + 30 * g(rng), 360 + 30 * g(rng));
    const Eigen::Vector2d p0 = trial % 4 == 1 ? foe + Eigen::Vector2d(5 * g(rng), 5 * g(rng))
                                              : Eigen::Vector2d(px(rng), px(rng) * 0.5625);
    const Eigen::Vector2d p1 = p0 + Eigen::Vector2d(8 * g(rng), 8 * g(rng));
    const Eigen::Vector3d u = K_inv * p1.homogeneous();
    auto residual = [&](const Eigen::Matrix<double, 5, 1>& v) {
      const Eigen::Vector3d w = v.head<3>();
      const Eigen::Matrix3d Rv =
          w.norm() > 0 ? Eigen::Matrix3d(Eigen::AngleAxisd(w.norm(), w / w.norm()) * R) : R;
      const Eigen::Vector2d d = Derotate(K, K_inv, Rv, p1) - p0;
      return RadialResidual(K * Rv.transpose(), u, p0, d, v.tail<2>(), nullptr);
    };
    Eigen::Matrix<double, 5, 1> x0;
    x0 << 0, 0, 0, foe.x(), foe.y();
    Eigen::Matrix<double, 1, 5> J;
    const double r = RadialResidual(K * R.transpose(), u, p0, Derotate(K, K_inv, R, p1) - p0,
                                    foe, &J);
    EXPECT_DOUBLE_EQ(r, residual(x0));
    const double steps[5] = {1e-6, 1e-6, 1e-6, 1e-4, 1e-4};
    for (int j = 0; j < 5; ++j) {
      Eigen::Matrix<double, 5, 1> xp = x0, xm = x0;
      xp(j) += steps[j];
      xm(j) -= steps[j];
      const double numeric = (residual(xp) - residual(xm)) / (2 * steps[j]);
      EXPECT_NEAR(J(j), numeric, 1e-6 * (1.0 + std::abs(numeric))) << "trial " << trial << " j " << j;
    }
  }
}

TEST(EgoMotion, TooFewPointsFailsWithReason) {
  const EgoMotion m = EstimateEgoMotion(TestK(), {{1, 2}}, {{1, 3}}, EgoMotionOptions());
  EXPECT_FALSE(m.success);
  EXPECT_FALSE(m.failure_reason.empty());
}

// DerotateMany gives Derotate's values bit for bit, with AVX2 and without, over random
// intrinsics (with skew), rotations (small and arbitrary), pixels near and far from the
// principal point, and every remainder of its blocks of four.
TEST(EgoMotion, DerotateManyIsDerotateBitForBit) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> px(-200.0, 1500.0);
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::Matrix3d K;
    K << 700 + 50 * g(rng), 0.5 * g(rng), 640 + 20 * g(rng), 0, 700 + 50 * g(rng),
        360 + 20 * g(rng), 0, 0, 1;
    const Eigen::Matrix3d K_inv = K.inverse();
    const double angle = trial % 2 == 0 ? 0.02 * g(rng) : 3.0 * g(rng);
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(angle, Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized())
            .toRotationMatrix();
    const int n = trial % 13;
    DerotationInput in;
    in.Resize(n);
    std::vector<Eigen::Vector2d> p0(n), p1(n);
    for (int k = 0; k < n; ++k) {
      p0[k] = Eigen::Vector2d(px(rng), px(rng));
      p1[k] = p0[k] + Eigen::Vector2d(5 * g(rng), 5 * g(rng));
      in.Set(k, K_inv * p1[k].homogeneous(), p0[k]);
    }
    for (bool avx2 : {true, false}) {
      std::vector<Eigen::Vector2d> d;
      DerotateMany(K, R, in, &d, avx2);
      ASSERT_EQ(d.size(), static_cast<size_t>(n));
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector2d expected = Derotate(K, K_inv, R, p1[k]) - p0[k];
        EXPECT_EQ(d[k].x(), expected.x()) << "trial " << trial << " k " << k << " avx2 " << avx2;
        EXPECT_EQ(d[k].y(), expected.y()) << "trial " << trial << " k " << k << " avx2 " << avx2;
      }
    }
  }
}

}  // namespace
}  // namespace foeground
