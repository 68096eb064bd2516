#include "foeground/estimators/rotation_estimator.h"

#include <random>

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

}  // namespace
}  // namespace foeground
