#include "foeground/detect/paper_classifier.h"

#include <random>

#include "foeground/estimators/statistics.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace foeground {
namespace {

// A camera 1.5 m above a flat road, pitched down 3 degrees, driving straight at `speed_kmh` at
// 20 fps. Road points are seen in both frames; a "lead car" 12 m ahead moving with us at
// nearly our speed has near-zero flow where the road below it flows fast.
struct Scene {
  Camera camera;
  double height = 1.5, pitch = 3.0 * M_PI / 180.0, fps = 20.0, speed_kmh = 36.0;
  std::vector<FlowVector> vectors;
  std::vector<bool> moving;
  Eigen::Vector2d foe;

  Eigen::Matrix3d R_cw() const {
    return Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()).toRotationMatrix().transpose();
  }
  Eigen::Vector2d Project(const Eigen::Vector3d& Xw, double z_cam) const {
    const Eigen::Vector3d p = camera.K * (R_cw() * (Xw - Eigen::Vector3d(0, 0, z_cam)));
    return p.head<2>() / p.z();
  }
  bool Inside(const Eigen::Vector2d& p) const {
    return p.x() >= 0 && p.y() >= 0 && p.x() < 1280 && p.y() < 720;
  }

  explicit Scene(double noise_px, unsigned seed = 1, double speed = 36.0) : speed_kmh(speed) {
    camera.width = 1280;
    camera.height = 720;
    camera.K << 1000, 0, 640, 0, 1000, 360, 0, 0, 1;
    camera.camera_height_m = height;
    camera.fps = fps;
    const double step = speed_kmh / 3.6 / fps;
    const Eigen::Vector3d f = camera.K * (R_cw() * Eigen::Vector3d::UnitZ());
    foe = f.head<2>() / f.z();
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> ux(-8, 8), uz(4, 40);
    std::normal_distribution<double> noise(0.0, noise_px);
    int id = 0;
    while (vectors.size() < 600) {
      const Eigen::Vector3d Xw(ux(rng), height, uz(rng));
      const Eigen::Vector2d a = Project(Xw, 0.0), b = Project(Xw, step);
      if (!Inside(a) || !Inside(b)) continue;
      FlowVector v;
      v.track_id = id++;
      v.p0 = a + Eigen::Vector2d(noise(rng), noise(rng));
      v.p1 = b + Eigen::Vector2d(noise(rng), noise(rng));
      vectors.push_back(v);
      moving.push_back(false);
    }
    // Lead car: back face 1.8 m wide, 0.3-1.5 m above the road, 12 m ahead, moving at 95 % of
    // our speed (relative motion 5 %).
    std::uniform_real_distribution<double> cx(-0.9, 0.9), cy(height - 1.5, height - 0.3);
    for (int i = 0; i < 40; ++i) {
      const Eigen::Vector3d Xw(cx(rng), cy(rng), 12.0);
      FlowVector v;
      v.track_id = id++;
      v.p0 = Project(Xw, 0.0);
      v.p1 = Project(Xw + Eigen::Vector3d(0, 0, 0.95 * step), step);
      vectors.push_back(v);
      moving.push_back(true);
    }
  }
};

TEST(PaperClassifier, FoeSpeedAndLeadCarOnSyntheticRoad) {
  const Scene s(0.2);
  PaperClassifierOptions o;
  PaperClassifierReport report;
  const PaperClassifier c(s.camera, s.height, s.fps, {1280, 720}, o);
  const FrameResult r = c.Classify(s.vectors, &report);
  std::printf(
      "paper: foe err %.2f px, speed %.2f km/h (true %.1f), model R^2 %.3f median rel %.3f\n",
      r.foe ? (*r.foe - s.foe).norm() : -1.0, r.speed_kmh.value_or(-1), s.speed_kmh,
      report.model.r_squared, report.model.relative_error_median);
  ASSERT_TRUE(r.foe.has_value()) << r.note;
  EXPECT_LT((*r.foe - s.foe).norm(), 5.0);
  ASSERT_TRUE(r.speed_kmh.has_value());
  // The paper's plane fit misses the (near-quadratic) road flow, so its median ratio is biased
  // by the median of exact / fitted flow at the road points it samples. This scene's road points
  // are uniform in 3D, so most lie near the horizon, where the plane fit overshoots. Beyond that
  // bias the estimate must be right to within a few per cent (perspective term 36 vs 50 km/h,
  // noise).
  std::vector<double> fit_ratio;
  for (size_t i = 0; i < s.vectors.size(); ++i) {
    if (s.moving[i]) continue;
    const Eigen::Vector2d p = s.vectors[i].p0;
    const double m = report.model.Predict(p);
    const auto exact = report.model.plane.ExactFlow(s.camera, p, report.model.step_m);
    if (m >= o.min_model_flow_px && exact) fit_ratio.push_back(exact->norm() / m);
  }
  const double bias = Median(fit_ratio);
  EXPECT_NEAR(*r.speed_kmh / s.speed_kmh, bias, 0.06 * bias) << "bias " << bias;
  EXPECT_LT(bias, 1.0);  // the paper's speed reads low on this camera
  int lead_moving = 0, road_static = 0, road = 0;
  for (size_t i = 0; i < s.vectors.size(); ++i) {
    if (s.moving[i]) {
      lead_moving += r.labels[i] == VectorLabel::kMoving;
    } else {
      ++road;
      road_static += r.labels[i] == VectorLabel::kStatic;
    }
  }
  // The paper's test catches the lower part of the car; near the horizon the modelled road flow
  // is itself below the absolute threshold, so the car's top passes as static (a weakness the
  // default mode fixes with the ground-plane bound).
  EXPECT_GE(lead_moving, 28);
  EXPECT_GT(road_static, 0.6 * road);  // the linear model misfits part of the road
  EXPECT_FALSE(r.objects.empty());
  EXPECT_EQ(r.mask.size(), cv::Size(1280, 720));
  EXPECT_EQ(
      r.mask.at<unsigned char>(cvRound(s.vectors.back().p1.y()), cvRound(s.vectors.back().p1.x())),
      255);
}

TEST(PaperClassifier, SpeedScalesWithTrueSpeed) {
  // Doubling the true speed must double the estimate, up to the perspective term the paper
  // ignores: flow grows as step / (Z - step), so doubling the step s multiplies a road point's
  // flow by 2 (Z - s) / (Z - 2 s), between 2 (Z -> inf) and its value at the nearest road
  // point of the scene (Z = 4 m).
  const Scene slow(0.0, 2, 30.0), fast(0.0, 2, 60.0);
  const PaperClassifier c(slow.camera, slow.height, slow.fps, {1280, 720},
                          PaperClassifierOptions());
  const FrameResult a = c.Classify(slow.vectors), b = c.Classify(fast.vectors);
  ASSERT_TRUE(a.speed_kmh.has_value());
  ASSERT_TRUE(b.speed_kmh.has_value());
  const double s = 30.0 / 3.6 / 20.0, z_min = 4.0;
  EXPECT_GT(*b.speed_kmh / *a.speed_kmh, 2.0);
  EXPECT_LT(*b.speed_kmh / *a.speed_kmh, 2.0 * (z_min - s) / (z_min - 2.0 * s));
}

TEST(PaperClassifier, NoHeightMeansNoSpeedButLabels) {
  const Scene s(0.2);
  const PaperClassifier c(s.camera, std::nullopt, s.fps, {1280, 720}, PaperClassifierOptions());
  const FrameResult r = c.Classify(s.vectors);
  EXPECT_TRUE(r.foe.has_value());
  EXPECT_FALSE(r.speed_kmh.has_value());
  EXPECT_NE(r.note.find("height"), std::string::npos);
  EXPECT_GT(r.Count(VectorLabel::kMoving), 30);
}

TEST(PaperClassifier, NoVectorsIsDegenerateNotACrash) {
  const Scene s(0.0);
  const PaperClassifier c(s.camera, s.height, s.fps, {1280, 720}, PaperClassifierOptions());
  const FrameResult r = c.Classify({});
  EXPECT_FALSE(r.foe.has_value());
  EXPECT_FALSE(r.speed_kmh.has_value());
  EXPECT_FALSE(r.note.empty());
  EXPECT_EQ(cv::countNonZero(r.mask), 0);
}

}  // namespace
}  // namespace foeground
