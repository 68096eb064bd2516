#include "foeground/synth/scene.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>
#include <Eigen/LU>

namespace foeground::synth {
namespace {

TEST(Road, ToRoadInvertsPointOnStraightAndCurvedRoads) {
  for (double curvature : {0.0, 0.0175, -0.02}) {
    Road road;
    road.curvature = curvature;
    for (double s : {-30.0, 0.0, 12.5, 80.0}) {
      for (double d : {-9.0, -1.75, 0.0, 4.6}) {
        double s2 = 0.0, d2 = 0.0;
        road.ToRoad(road.Point(s, d), &s2, &d2);
        EXPECT_NEAR(s2, s, 1e-9) << "curvature " << curvature;
        EXPECT_NEAR(d2, d, 1e-9) << "curvature " << curvature;
      }
    }
  }
}

TEST(Road, CurvedCentrelineHasUnitSpeedAndMatchingHeading) {
  Road road;
  road.curvature = 0.02;
  const double h = 1e-5;
  for (double s : {0.0, 30.0, 90.0}) {
    const Eigen::Vector2d tangent = (road.Point(s + h, 0) - road.Point(s - h, 0)) / (2 * h);
    EXPECT_NEAR(tangent.norm(), 1.0, 1e-6);
    EXPECT_NEAR(std::atan2(tangent.y(), tangent.x()), road.Heading(s), 1e-6);
  }
}

TEST(Scene, EgoDistanceIsTheIntegralOfSpeed) {
  const Scene scene = BuildScenario("stop-and-go", 1, 3.0);
  // Midpoint-rule integral with fine steps against the exact trapezoids.
  double s = 0.0;
  const int n = 30000;
  for (int i = 0; i < n; ++i) s += scene.EgoSpeed((i + 0.5) * 3.0 / n) * 3.0 / n;
  EXPECT_NEAR(scene.EgoS(3.0), s, 1e-6);
  EXPECT_DOUBLE_EQ(scene.EgoSpeed(1.5), 0.0);  // stopped in the middle
  EXPECT_GT(scene.EgoSpeed(0.0), 5.0);
  EXPECT_GT(scene.EgoSpeed(3.0), 4.0);
}

TEST(Scene, CameraLooksForwardSlightlyDownAtTheConfiguredHeight) {
  const Scene scene = BuildScenario("straight", 1, 3.0);
  const Pose pose = scene.CameraPose(0.0);
  EXPECT_NEAR((pose.R_wc.transpose() * pose.R_wc - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  EXPECT_NEAR(pose.R_wc.determinant(), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(pose.t_wc.z(), 1.5);
  const Eigen::Vector3d optical_axis = pose.R_wc.col(2);
  EXPECT_GT(optical_axis.x(), 0.99);  // forward along the road
  EXPECT_NEAR(std::asin(-optical_axis.z()) * 180.0 / 3.14159265358979, 4.0, 1e-9);
  // A far point straight ahead is above the image centre (camera pitched down).
  const Eigen::Vector3d far = pose.ToCamera(Eigen::Vector3d(1000, pose.t_wc.y(), 1.5));
  EXPECT_LT(far.y() / far.z(), 0.0);
  // Camera x points right = world -y.
  EXPECT_LT(pose.R_wc.col(0).y(), -0.99);
}

TEST(Scene, CurveYawRateIsTenDegreesPerSecond) {
  const Scene scene = BuildScenario("curve", 1, 3.0);
  const double rate = (scene.EgoYaw(2.0) - scene.EgoYaw(1.0)) * 180.0 / 3.14159265358979;
  EXPECT_NEAR(rate, 10.0, 1e-9);
}

TEST(Scene, BumpyOscillatesPitchAndRoll) {
  const Scene scene = BuildScenario("bumpy", 1, 3.0);
  double min_pitch = 1e9, max_pitch = -1e9;
  for (int i = 0; i < 60; ++i) {
    const Eigen::Vector3d axis = scene.CameraPose(i / 20.0).R_wc.col(2);
    const double pitch = std::asin(-axis.z()) * 180.0 / 3.14159265358979;
    min_pitch = std::min(min_pitch, pitch);
    max_pitch = std::max(max_pitch, pitch);
  }
  EXPECT_GT(max_pitch - min_pitch, 2.0);  // +-1.5 deg around 4 deg
  EXPECT_LT(max_pitch - min_pitch, 3.2);
}

TEST(Scene, SeedControlsClutterDeterministically) {
  const Scene a = BuildScenario("straight", 7, 3.0);
  const Scene b = BuildScenario("straight", 7, 3.0);
  const Scene c = BuildScenario("straight", 8, 3.0);
  ASSERT_EQ(a.static_boxes.size(), b.static_boxes.size());
  for (size_t i = 0; i < a.static_boxes.size(); ++i) {
    EXPECT_EQ(a.static_boxes[i].center, b.static_boxes[i].center);
    EXPECT_EQ(a.static_boxes[i].texture_seed, b.static_boxes[i].texture_seed);
  }
  bool differs = a.static_boxes.size() != c.static_boxes.size();
  for (size_t i = 0; !differs && i < a.static_boxes.size(); ++i) {
    differs = a.static_boxes[i].center != c.static_boxes[i].center;
  }
  EXPECT_TRUE(differs);
}

TEST(Scene, EveryScenarioHasMovingObjectsAndStaticClutter) {
  for (const std::string& name : ScenarioNames()) {
    const Scene s = BuildScenario(name, 1, 3.0);
    EXPECT_GE(s.objects.size(), 1u) << name;
    int parked = 0, poles = 0;
    for (const Box& b : s.static_boxes) {
      parked += b.material == Material::kCarBody;
      poles += b.material == Material::kPole;
    }
    EXPECT_GT(parked, 3) << name;
    EXPECT_GT(poles, 3) << name;
  }
  EXPECT_THROW(BuildScenario("no-such-scene", 1, 3.0), std::invalid_argument);
}

TEST(Rng, IsDeterministicAndUniformish) {
  Rng a(42), b(42);
  double mean = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const double u = a.Uniform(0.0, 1.0);
    EXPECT_EQ(u, b.Uniform(0.0, 1.0));
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    mean += u / 10000;
  }
  EXPECT_NEAR(mean, 0.5, 0.02);
}

}  // namespace
}  // namespace foeground::synth
