#include "foeground/estimators/homography_estimator.h"

#include <random>
#include <stdexcept>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace foeground {
namespace {

// The image motion of a plane 8 m in front of a camera (f = 800, 1280x720) that rotates 1 deg
// about its vertical axis and moves 0.2 m sideways: H = K (R + t n^T / d) K^-1.
Eigen::Matrix3d TruePlaneHomography() {
  Eigen::Matrix3d K;
  K << 800, 0, 640, 0, 800, 360, 0, 0, 1;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d::UnitY()).matrix();
  const Eigen::Vector3d t(0.2, 0.0, 0.0), normal(0.0, 0.0, 1.0);
  const Eigen::Matrix3d H = K * (R + t * normal.transpose() / 8.0) * K.inverse();
  return H / H(2, 2);
}

TEST(HomographyEstimator, RecoversAPlanesMotionWithOutliers) {
  const Eigen::Matrix3d H = TruePlaneHomography();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(0.0, 1280.0), uy(0.0, 720.0);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<Eigen::Vector2d> from, to;
  for (int i = 0; i < 400; ++i) {
    const Eigen::Vector2d p(ux(rng), uy(rng));
    Eigen::Vector2d q = ApplyHomography(H, p) + Eigen::Vector2d(noise(rng), noise(rng));
    if (i % 5 == 0) q += Eigen::Vector2d(6.0, -4.0);  // 20 % movers, 7 px off
    from.push_back(p);
    to.push_back(q);
  }
  const HomographyEstimate e = EstimateHomography(from, to, HomographyEstimatorOptions());
  ASSERT_TRUE(e.success) << e.failure_reason;
  for (int i = 0; i < 400; i += 5) EXPECT_FALSE(e.inlier[i]) << i;
  // 320 inliers with 0.3 px noise: the fitted H transfers points to within about
  // 0.3 sqrt(8 / 320) ~ 0.05 px of the true H; 0.2 px bounds it at every pixel of the image.
  EXPECT_GT(e.num_inliers, 0.9 * 320);
  for (double x : {0.0, 640.0, 1279.0}) {
    for (double y : {0.0, 360.0, 719.0}) {
      const Eigen::Vector2d p(x, y);
      EXPECT_LT((ApplyHomography(e.H, p) - ApplyHomography(H, p)).norm(), 0.2) << x << "," << y;
    }
  }
  EXPECT_NEAR(e.H(2, 2), 1.0, 1e-12);
}

TEST(HomographyEstimator, DegenerateInputFailsWithAReason) {
  std::vector<Eigen::Vector2d> from, to;
  for (int i = 0; i < 5; ++i) {
    from.emplace_back(i, i);
    to.emplace_back(i, i);
  }
  HomographyEstimate e = EstimateHomography(from, to, HomographyEstimatorOptions());
  EXPECT_FALSE(e.success);
  EXPECT_NE(e.failure_reason.find("too few"), std::string::npos);
  // 30 points on one line: no homography is determined.
  from.clear();
  to.clear();
  for (int i = 0; i < 30; ++i) {
    from.emplace_back(10.0 * i, 5.0 * i);
    to.emplace_back(10.0 * i + 1.0, 5.0 * i);
  }
  e = EstimateHomography(from, to, HomographyEstimatorOptions());
  EXPECT_FALSE(e.success);
  EXPECT_FALSE(e.failure_reason.empty());
}

TEST(HomographyEstimator, MirroredImageIsNotACameraMotion) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0.0, 500.0);
  std::vector<Eigen::Vector2d> from, to;
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector2d p(u(rng), u(rng));
    from.push_back(p);
    to.emplace_back(500.0 - p.x(), p.y());
  }
  const HomographyEstimate e = EstimateHomography(from, to, HomographyEstimatorOptions());
  EXPECT_FALSE(e.success);
}

TEST(HomographyEstimator, RejectsBadOptions) {
  HomographyEstimatorOptions o;
  o.threshold_px = 0.0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = HomographyEstimatorOptions();
  o.min_inliers = 3;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = HomographyEstimatorOptions();
  o.confidence = 1.0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  EXPECT_THROW(EstimateHomography({{0, 0}}, {}, HomographyEstimatorOptions()),
               std::invalid_argument);
}

}  // namespace
}  // namespace foeground
