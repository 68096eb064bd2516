#include "foeground/estimators/rotation_estimator.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace foeground {
namespace {

TEST(RotationEstimator, RecoversRotationWithOutliers) {
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.1, 1.0, 0.05).normalized())).toRotationMatrix();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  std::normal_distribution<double> noise(0.0, 2e-4);
  std::vector<Eigen::Vector3d> b0, b1;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d b(u(rng), u(rng), 1.0);
    b0.push_back(b);
    Eigen::Vector3d r = R * b.normalized();
    if (i % 5 == 0) r = (r + Eigen::Vector3d(0.05, 0.0, 0.0)).normalized();  // 20 % movers
    b1.push_back(r + Eigen::Vector3d(noise(rng), noise(rng), 0.0));
  }
  const RotationEstimate e = EstimateRotation(b0, b1, RotationEstimatorOptions());
  ASSERT_TRUE(e.success);
  // 240 inliers with 2e-4 rad noise: the rotation is determined to ~2e-4 / sqrt(240) ~ 1e-5 rad.
  const double err = Eigen::AngleAxisd(e.R.transpose() * R).angle();
  EXPECT_LT(err, 1e-4);
  EXPECT_NEAR(e.inlier_fraction, 0.8, 0.03);
  for (int i = 0; i < 300; i += 5) EXPECT_FALSE(e.inlier[i]);
}

TEST(RotationEstimator, TranslationLeavesParallaxUnexplained) {
  // Points at 3..30 m seen before and after 1 m of forward motion: no rotation fits most of them.
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-0.5, 0.5), z(3.0, 30.0);
  std::vector<Eigen::Vector3d> b0, b1;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d X = Eigen::Vector3d(u(rng), u(rng), 1.0) * z(rng);
    b0.push_back(X);
    b1.push_back(X - Eigen::Vector3d(0, 0, 1.0));
  }
  const RotationEstimate e = EstimateRotation(b0, b1, RotationEstimatorOptions());
  ASSERT_TRUE(e.success);
  EXPECT_LT(e.inlier_fraction, 0.5);
}

// CountRotationInliers decides as Eigen's (R * u0).dot(u1) >= threshold does, bit for bit, with
// AVX2 and without: over random rotations (small, as between frames, and arbitrary) and
// bearings with thresholds at the dot products' own values, where the last bit decides. Its
// early stop returns a count below `need` exactly when the full count is below it.
TEST(RotationEstimator, InlierCountIsEigensBitForBit) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> small(-0.05, 0.05);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial * 7 % 301;  // sizes that leave every remainder of the blocks
    Eigen::Matrix3d R;
    if (trial % 2 == 0) {
      R = Eigen::AngleAxisd(small(rng), Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized())
              .toRotationMatrix();
    } else {
      R = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
    }
    std::vector<Eigen::Vector3d> u0(n), u1(n);
    for (int i = 0; i < n; ++i) {
      u0[i] = Eigen::Vector3d(g(rng), g(rng), 1.0 + std::abs(g(rng))).normalized();
      const Eigen::Vector3d jitter(small(rng) * 0.01, small(rng) * 0.01, 0.0);
      u1[i] = (i % 3 == 0 ? Eigen::Vector3d(g(rng), g(rng), 1.0) : R * u0[i] + jitter).normalized();
    }
    BearingPairs pairs;
    pairs.Assign(u0, u1);
    // Thresholds: one pair's own dot product (ties decide), and its neighbours in the last bit.
    const double d = (R * u0[n / 2]).dot(u1[n / 2]);
    for (double thr : {d, std::nextafter(d, 2.0), std::nextafter(d, -2.0), std::cos(5e-4)}) {
      std::vector<int> expected;
      for (int i = 0; i < n; ++i) {
        if ((R * u0[i]).dot(u1[i]) >= thr) expected.push_back(i);
      }
      const int e = static_cast<int>(expected.size());
      for (bool avx2 : {true, false}) {
        std::vector<int> got;
        EXPECT_EQ(CountRotationInliers(pairs, R, thr, 0, &got, avx2), e) << trial;
        EXPECT_EQ(got, expected) << "trial " << trial << " avx2 " << avx2;
        EXPECT_EQ(CountRotationInliers(pairs, R, thr, 0, nullptr, avx2), e);
        for (int need : {1, e, e + 1, n}) {
          const int c = CountRotationInliers(pairs, R, thr, need, nullptr, avx2);
          EXPECT_EQ(c >= need, e >= need) << "trial " << trial << " need " << need;
          EXPECT_LE(c, e);
        }
      }
    }
  }
}

// The closed form is Kabsch's rotation of the pair: random pairs, both at wide and at narrow
// angles (~0.06 degrees apart; the RANSAC rejects pairs closer than 0.26), with noise so that
// the two angles differ. The rotation about the pair's bisector is fixed by a1 - a2 alone, to
// ~eps / |a1 - a2|^2 by either method (measured up to 1.2e-8 at ~1e-3 rad apart): tolerance
// 1e-12 + 1e-14 / |a1 - a2|^2.
TEST(RotationEstimator, TwoPointRotationIsKabschOfThePair) {
  std::mt19937 rng(21);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Matrix3d R_true =
        Eigen::AngleAxisd(0.3 * g(rng), Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized())
            .toRotationMatrix();
    const Eigen::Vector3d a1 = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const double spread = trial % 2 == 0 ? 1.0 : 1e-3;
    const Eigen::Vector3d a2 = (a1 + spread * Eigen::Vector3d(g(rng), g(rng), g(rng))).normalized();
    const Eigen::Vector3d b1 =
        (R_true * a1 + 1e-4 * Eigen::Vector3d(g(rng), g(rng), g(rng))).normalized();
    const Eigen::Vector3d b2 =
        (R_true * a2 + 1e-4 * Eigen::Vector3d(g(rng), g(rng), g(rng))).normalized();
    Eigen::Matrix3d R;
    ASSERT_TRUE(TwoPointRotation(a1, a2, b1, b2, &R));
    const std::vector<Eigen::Vector3d> b0v = {a1, a2}, b1v = {b1, b2};
    const Eigen::Matrix3d K = KabschRotation(b0v, b1v, std::vector<int>{0, 1});
    EXPECT_LT((R - K).norm(), 1e-12 + 1e-14 / (a1 - a2).squaredNorm()) << trial;
    EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-11) << trial;
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12) << trial;
  }
  Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  EXPECT_FALSE(TwoPointRotation(x, x, x, x, &R));
  EXPECT_TRUE(R.isZero());
}

}  // namespace
}  // namespace foeground
