#include "foeground/synth/truth.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "foeground/synth/synth.h"

namespace foeground::synth {
namespace {

Camera TestCamera() { return SynthCamera(960, 540, 20.0, 1.5); }

TEST(TrueFoe, IsTheProjectionOfTheTranslationInThePreviousCameraFrame) {
  const Camera cam = TestCamera();
  Pose prev;
  prev.R_wc =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  prev.t_wc = {4.0, -2.0, 1.5};
  const Eigen::Vector3d t_cam(0.1, -0.05, 0.5);  // mostly forward in camera prev
  Pose cur = prev;
  cur.t_wc = prev.t_wc + prev.R_wc * t_cam;
  cur.R_wc = prev.R_wc * Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY()).toRotationMatrix();
  bool reverse = true;
  const auto foe = TrueFoe(cam, prev, cur, &reverse);
  ASSERT_TRUE(foe.has_value());
  EXPECT_FALSE(reverse);
  EXPECT_NEAR(foe->x(), cam.cx() + cam.fx() * 0.2, 1e-9);
  EXPECT_NEAR(foe->y(), cam.cy() - cam.fy() * 0.1, 1e-9);
  // Backwards: the same line, flagged as a focus of contraction.
  cur.t_wc = prev.t_wc - prev.R_wc * t_cam;
  const auto foc = TrueFoe(cam, prev, cur, &reverse);
  ASSERT_TRUE(foc.has_value());
  EXPECT_TRUE(reverse);
  EXPECT_NEAR((*foc - *foe).norm(), 0.0, 1e-9);
  // Under 1 mm: undefined.
  cur.t_wc = prev.t_wc + Eigen::Vector3d(0.0004, 0.0004, 0.0);
  EXPECT_FALSE(TrueFoe(cam, prev, cur, &reverse).has_value());
}

TEST(Truth, JsonRoundTrips) {
  FrameTruth t;
  t.frame = 7;
  t.has_camera = true;
  t.camera.R_wc << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  t.camera.t_wc = {1.25, -1.75, 1.5};
  t.foe = Eigen::Vector2d(479.5, 216.25);
  t.reverse = false;
  t.speed_kmh = 40.0;
  t.yaw_rate_dps = -1.5;
  t.objects = {{3, 10, 20, 30, 40}, {5, 0, 1, 2, 3}};
  const FrameTruth u = TruthFromJson(nlohmann::json::parse(TruthToJson(t).dump()));
  EXPECT_EQ(u.frame, 7);
  EXPECT_TRUE(u.has_camera);
  EXPECT_EQ(u.camera.R_wc, t.camera.R_wc);
  EXPECT_EQ(u.camera.t_wc, t.camera.t_wc);
  ASSERT_TRUE(u.foe.has_value());
  EXPECT_EQ(*u.foe, *t.foe);
  EXPECT_EQ(*u.speed_kmh, 40.0);
  EXPECT_EQ(*u.yaw_rate_dps, -1.5);
  ASSERT_EQ(u.objects.size(), 2u);
  EXPECT_EQ(u.objects[0].id, 3);
  EXPECT_EQ(u.objects[0].h, 40);
  // Null FOE and missing optional fields.
  const FrameTruth v = TruthFromJson(nlohmann::json::parse(R"({"frame": 0, "foe": null})"));
  EXPECT_FALSE(v.foe.has_value());
  EXPECT_FALSE(v.has_camera);
  EXPECT_FALSE(v.speed_kmh.has_value());
  EXPECT_THROW(TruthFromJson(nlohmann::json::parse(R"({"foe": null})")), std::runtime_error);
  EXPECT_THROW(TruthFromJson(nlohmann::json::parse(R"({"frame": 1, "foe": [1]})")),
               std::runtime_error);
}

TEST(Truth, ReadJsonlReportsTheBadLine) {
  const std::string path = std::string(FOEGROUND_BINARY_DIR) + "/truth_test_bad.jsonl";
  {
    std::ofstream out(path);
    out << R"({"frame": 0, "foe": null})"
        << "\n\n"
        << "{not json\n";
  }
  try {
    ReadTruthJsonl(path);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":3:"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
  EXPECT_THROW(ReadTruthJsonl(path), std::runtime_error);
}

TEST(VisibleObjectBoxes, BoundsEachIdsPixels) {
  cv::Mat ids(20, 30, CV_32S, cv::Scalar(0));
  ids(cv::Rect(5, 6, 4, 3)).setTo(9);
  ids.at<int>(15, 20) = 9;  // same object, disjoint piece (seen around an occluder)
  ids(cv::Rect(0, 0, 2, 2)).setTo(1);
  const auto boxes = VisibleObjectBoxes(ids);
  ASSERT_EQ(boxes.size(), 2u);
  EXPECT_EQ(boxes[0].id, 1);
  EXPECT_EQ(boxes[0].w, 2);
  EXPECT_EQ(boxes[1].id, 9);
  EXPECT_EQ(boxes[1].x, 5);
  EXPECT_EQ(boxes[1].y, 6);
  EXPECT_EQ(boxes[1].w, 16);
  EXPECT_EQ(boxes[1].h, 10);
}

}  // namespace
}  // namespace foeground::synth
