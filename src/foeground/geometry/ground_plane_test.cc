#include "foeground/geometry/ground_plane.h"

#include <cmath>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace foeground {
namespace {

Camera TestCamera() {
  Camera c;
  c.width = 1280;
  c.height = 720;
  c.K << 1000.0, 0, 640.0, 0, 1000.0, 360.0, 0, 0, 1;
  return c;
}

// World frame: x right, y down, z forward along the road; road is y = +h below the camera
// centre at the origin. The camera is pitched down by `pitch` and yawed by `yaw` relative to the
// road; the vehicle moves along world z. Projection is written out independently of the class.
struct World {
  double h = 1.5, pitch = 0.05, yaw = 0.08;
  Eigen::Matrix3d R_cw() const {  // world -> camera rotation
    return (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
            Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()))
        .toRotationMatrix()
        .transpose();
  }
  Eigen::Vector2d Project(const Camera& c, const Eigen::Vector3d& Xw, double z_cam) const {
    const Eigen::Vector3d Xc = R_cw() * (Xw - Eigen::Vector3d(0, 0, z_cam));
    const Eigen::Vector3d p = c.K * Xc;
    return p.head<2>() / p.z();
  }
  Eigen::Vector2d Foe(const Camera& c) const {
    const Eigen::Vector3d p = c.K * (R_cw() * Eigen::Vector3d::UnitZ());
    return p.head<2>() / p.z();
  }
};

TEST(GroundPlane, ExactFlowEqualsProjectingMovedPoint) {
  const Camera c = TestCamera();
  const World w;
  const double step = 0.7;
  const auto plane = GroundPlane::FromFoe(c, w.Foe(c), w.h);
  ASSERT_TRUE(plane.has_value());
  for (const Eigen::Vector3d Xw : {Eigen::Vector3d(-3.0, 1.5, 9.0), Eigen::Vector3d(2.0, 1.5, 25.0),
                                   Eigen::Vector3d(0.5, 1.5, 6.0)}) {
    const Eigen::Vector2d p0 = w.Project(c, Xw, 0.0);
    const Eigen::Vector2d p1 = w.Project(c, Xw, step);
    const auto flow = plane->ExactFlow(c, p0, step);
    ASSERT_TRUE(flow.has_value());
    EXPECT_NEAR((*flow - (p1 - p0)).norm(), 0.0, 1e-9) << Xw.transpose();
    EXPECT_GT(plane->BelowHorizonPx(c, p0), 0.0);
  }
  // A point above the horizon (a building at camera height - 3 m) does not hit the road.
  const Eigen::Vector2d sky = w.Project(c, Eigen::Vector3d(0, -3.0, 20.0), 0.0);
  EXPECT_FALSE(plane->ExactFlow(c, sky, step).has_value());
  EXPECT_LT(plane->BelowHorizonPx(c, sky), 0.0);
  // The horizon passes through the FOE.
  EXPECT_NEAR(plane->BelowHorizonPx(c, w.Foe(c)), 0.0, 1e-9);
}

// BelowHorizonPx is the signed pixel distance to the horizon line, also for a camera with
// skew and unequal focal lengths: checked against the line through two horizon pixels (points
// whose ray is parallel to the road), by plain 2D geometry.
TEST(GroundPlane, BelowHorizonIsThePixelDistanceToTheHorizonLine) {
  Camera c;
  c.width = 1280;
  c.height = 720;
  c.K << 910, 3.5, 652, 0, 870, 371, 0, 0, 1;
  GroundPlane plane;
  plane.normal = Eigen::Vector3d(0.05, 0.98, 0.15).normalized();
  // Horizon pixels: n . Backproject(u, v) = 0, linear in v for a given u.
  auto horizon_v = [&](double u) {
    const double a = plane.normal.dot(c.Backproject({u, 0.0}));
    const double b = plane.normal.dot(c.Backproject({u, 1.0})) - a;
    return -a / b;
  };
  const Eigen::Vector2d h0(100.0, horizon_v(100.0)), h1(1100.0, horizon_v(1100.0));
  EXPECT_NEAR(plane.BelowHorizonPx(c, h0), 0.0, 1e-9);
  EXPECT_NEAR(plane.BelowHorizonPx(c, h1), 0.0, 1e-9);
  const Eigen::Vector2d along = (h1 - h0).normalized();
  for (const Eigen::Vector2d p : {Eigen::Vector2d(640, 600), Eigen::Vector2d(30, 200),
                                  Eigen::Vector2d(1250, 20), Eigen::Vector2d(700, 380)}) {
    const Eigen::Vector2d r = p - h0;
    const double distance = std::abs(r.x() * along.y() - r.y() * along.x());
    EXPECT_NEAR(std::abs(plane.BelowHorizonPx(c, p)), distance, 1e-9) << p.transpose();
    // Below the horizon (on the road's side: the ray meets the plane) is positive.
    EXPECT_EQ(plane.BelowHorizonPx(c, p) > 0.0, plane.Intersect(c, p).has_value()) << p.transpose();
  }
}

TEST(GroundPlane, ReverseFlowContracts) {
  const Camera c = TestCamera();
  const World w;
  const auto plane = GroundPlane::FromFoe(c, w.Foe(c), w.h, /*contracting=*/true);
  ASSERT_TRUE(plane.has_value());
  const Eigen::Vector3d Xw(1.0, 1.5, 8.0);
  const Eigen::Vector2d p0 = w.Project(c, Xw, 0.0);
  const auto flow = plane->ExactFlow(c, p0, 0.5);
  ASSERT_TRUE(flow.has_value());
  EXPECT_NEAR((*flow - (w.Project(c, Xw, -0.5) - p0)).norm(), 0.0, 1e-9);
  EXPECT_GT(flow->dot(w.Foe(c) - p0), 0.0);  // toward the FOE
}

TEST(GroundPlane, VerticalFoeHasNoPlane) {
  const Camera c = TestCamera();
  EXPECT_FALSE(GroundPlane::FromFoe(c, Eigen::Vector2d(640, 1e9), 1.5).has_value());
}

TEST(GroundFlowModel, PaperRegressionAndItsError) {
  const Camera c = TestCamera();
  const World w;
  const double fps = 20.0;
  const GroundFlowModel m =
      SimulateGroundFlowModel(c, 1280, 720, w.Foe(c), false, w.h, fps, GroundFlowModelOptions());
  ASSERT_TRUE(m.success) << m.failure_reason;
  EXPECT_EQ(m.points.size(), 2000u);
  EXPECT_NEAR(m.step_m, 50.0 / 3.6 / fps, 1e-12);
  // Flow grows toward the bottom of the image: b2 > 0.
  EXPECT_GT(m.coefficients(2), 0.0);
  // Every simulated flow is the exact one.
  const auto plane = GroundPlane::FromFoe(c, w.Foe(c), w.h);
  for (size_t i = 0; i < m.points.size(); i += 97) {
    EXPECT_NEAR((*plane->ExactFlow(c, m.points[i], m.step_m) - m.flows[i]).norm(), 0.0, 1e-9);
  }
  // The paper's plane fit of a near-quadratic surface is only rough; R^2 well below 1 would
  // mean a broken simulation, a perfect one a broken test.
  EXPECT_GT(m.r_squared, 0.5);
  EXPECT_LT(m.r_squared, 0.999);
  EXPECT_GT(m.relative_error_median, 0.01);
}

TEST(GroundFlowModel, DoubleSpeedDoublesFlowUpToPerspective) {
  // Paper: "vectors at twice the velocity produce vectors at twice the magnitude". True only
  // to first order: flow = D step / (Z - step), so doubling step scales flow by
  // 2 (Z - s) / (Z - 2 s) = 2 (1 + s / (Z - 2 s)). Check that bound pointwise.
  const Camera c = TestCamera();
  const World w;
  const auto plane = GroundPlane::FromFoe(c, w.Foe(c), w.h);
  const double s = 50.0 / 3.6 / 20.0;
  for (const Eigen::Vector2d p : {Eigen::Vector2d(300, 700), Eigen::Vector2d(900, 500)}) {
    const double f1 = plane->ExactFlow(c, p, s)->norm();
    const double f2 = plane->ExactFlow(c, p, 2 * s)->norm();
    // Z: camera depth in units of the forward motion (the FOE offset scales by Z / (Z - s)).
    const double Z = plane->Intersect(c, p)->z() / plane->direction.z();
    EXPECT_NEAR(f2 / f1, 2.0 * (Z - s) / (Z - 2 * s), 1e-9);
    EXPECT_GT(f2 / f1, 2.0);
  }
}

TEST(GroundFlowModel, FailsWithoutRoadOrFps) {
  const Camera c = TestCamera();
  GroundFlowModelOptions o;
  EXPECT_FALSE(SimulateGroundFlowModel(c, 1280, 720, {640, 360}, false, 1.5, 0.0, o).success);
  // FOE far below the image: the horizon is below it, no road visible.
  const GroundFlowModel m = SimulateGroundFlowModel(c, 1280, 720, {640, 5000}, false, 1.5, 20, o);
  EXPECT_FALSE(m.success);
  EXPECT_FALSE(m.failure_reason.empty());
}

}  // namespace
}  // namespace foeground
