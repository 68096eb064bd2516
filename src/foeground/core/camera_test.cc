#include "foeground/core/camera.h"

#include <stdexcept>

#include <gtest/gtest.h>

namespace foeground {
namespace {

Camera UdacityLike() {
  Camera c;
  c.width = 1280;
  c.height = 720;
  c.K << 1157.0, 0, 666.0, 0, 1152.0, 389.0, 0, 0, 1;
  c.distortion = {-0.238, -0.085, -0.0008, -0.0001, 0.106};
  return c;
}

TEST(Camera, ProjectInvertsBackproject) {
  const Camera c = UdacityLike();
  const Eigen::Vector2d px(123.5, 456.25);
  const Eigen::Vector3d ray = c.Backproject(px);
  EXPECT_NEAR((c.Project(3.7 * ray) - px).norm(), 0.0, 1e-9);
}

TEST(Camera, UndistortInvertsDistort) {
  const Camera c = UdacityLike();
  // Corners are where the iterative undistortion converges worst; 0.01 px is far below the
  // tracker's noise.
  for (const Eigen::Vector2d ideal : {Eigen::Vector2d(640, 360), Eigen::Vector2d(50, 40),
                                      Eigen::Vector2d(1230, 690), Eigen::Vector2d(900, 100)}) {
    const Eigen::Vector2d observed = c.DistortPixel(ideal);
    EXPECT_NEAR((c.UndistortPixel(observed) - ideal).norm(), 0.0, 1e-2) << ideal.transpose();
  }
  // Barrel distortion (k1 < 0) pulls a corner pixel toward the centre.
  const Eigen::Vector2d corner(50, 40);
  EXPECT_LT((c.DistortPixel(corner) - Eigen::Vector2d(666, 389)).norm(),
            (corner - Eigen::Vector2d(666, 389)).norm());
}

TEST(Camera, NoDistortionIsIdentity) {
  Camera c = UdacityLike();
  c.distortion.clear();
  const Eigen::Vector2d p(10, 20);
  EXPECT_EQ(c.UndistortPixel(p), p);
  EXPECT_EQ(c.DistortPixel(p), p);
}

TEST(Camera, CheckRejectsImpossibleValues) {
  EXPECT_NO_THROW(UdacityLike().Check());
  Camera c = UdacityLike();
  c.K(0, 0) = -5;
  EXPECT_THROW(c.Check(), std::invalid_argument);
  c = UdacityLike();
  c.K(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(c.Check(), std::invalid_argument);
  c = UdacityLike();
  c.distortion = {0.1, 0.2, 0.3};
  EXPECT_THROW(c.Check(), std::invalid_argument);
  c = UdacityLike();
  c.camera_height_m = 0.0;
  EXPECT_THROW(c.Check(), std::invalid_argument);
  c.camera_height_m = 500.0;
  EXPECT_THROW(c.Check(), std::invalid_argument);
  c = UdacityLike();
  c.fps = -1;
  EXPECT_THROW(c.Check(), std::invalid_argument);
  try {
    c.Check();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fps"), std::string::npos);
  }
}

TEST(Camera, ApproximateCameraIsCentred) {
  const Camera c = Camera::Approximate(854, 480);
  EXPECT_DOUBLE_EQ(c.fx(), 854.0);
  EXPECT_DOUBLE_EQ(c.cx(), 426.5);
  EXPECT_DOUBLE_EQ(c.cy(), 239.5);
  EXPECT_NO_THROW(c.Check());
}

}  // namespace
}  // namespace foeground
