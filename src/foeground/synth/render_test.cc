#include "foeground/synth/render.h"

#include <algorithm>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "foeground/synth/synth.h"

namespace foeground::synth {
namespace {

SynthSequence Sequence(const std::string& scenario, int w, int h, int frames = 60) {
  SynthOptions o;
  o.scenario = scenario;
  o.width = w;
  o.height = h;
  o.frames = frames;
  return SynthSequence(o);
}

// The true flow of a static point is its projection into both camera poses: casting the
// reprojected pixel in the next frame must land on the same world point.
TEST(FrameRenderer, StaticPointsReprojectOntoThemselves) {
  for (const std::string scenario : {"straight", "curve", "bumpy", "reverse"}) {
    const SynthSequence seq = Sequence(scenario, 320, 180);
    const FrameRenderer r0 = seq.Renderer(10), r1 = seq.Renderer(11);
    int checked = 0;
    for (int y = 2; y < 180; y += 7) {
      for (int x = 3; x < 320; x += 11) {
        const RayHit h0 = r0.Cast(Eigen::Vector2d(x, y));
        if (h0.kind == HitKind::kSky || h0.object_id >= 0) continue;
        const Eigen::Vector3d c0 = r0.pose().ToCamera(h0.point);
        EXPECT_NEAR((seq.camera().Project(c0) - Eigen::Vector2d(x, y)).norm(), 0.0, 1e-7);
        EXPECT_NEAR(c0.z(), h0.t, 1e-7);  // t is the depth
        const Eigen::Vector3d c1 = r1.pose().ToCamera(h0.point);
        if (c1.z() <= 0.1) continue;
        const Eigen::Vector2d p1 = seq.camera().Project(c1);
        if (p1.x() < 0 || p1.y() < 0 || p1.x() > 319 || p1.y() > 179) continue;
        const RayHit h1 = r1.Cast(p1);
        // Skip points that became occluded (by a moving object or a nearer static box).
        if (h1.t < c1.z() - 1e-4) continue;
        EXPECT_NEAR((h1.point - h0.point).norm(), 0.0, 1e-6) << scenario << " " << x << "," << y;
        ++checked;
      }
    }
    EXPECT_GT(checked, 300) << scenario;
  }
}

// The textures are world-fixed and smooth enough for Lucas-Kanade: tracked static features
// follow the true (projected) flow to a fraction of a pixel.
TEST(FrameRenderer, LucasKanadeTracksStaticTextureAlongTheTrueFlow) {
  for (const std::string scenario : {"straight", "curve"}) {
    const SynthSequence seq = Sequence(scenario, 480, 270);
    const SynthFrame f0 = seq.Render(20), f1 = seq.Render(21);
    const FrameRenderer r0 = seq.Renderer(20), r1 = seq.Renderer(21);
    cv::Mat g0, g1;
    cv::cvtColor(f0.image, g0, cv::COLOR_BGR2GRAY);
    cv::cvtColor(f1.image, g1, cv::COLOR_BGR2GRAY);
    // Only features on static structure, away from moving objects.
    cv::Mat allowed = f0.groundtruth == 0;
    cv::erode(allowed, allowed, cv::Mat(), cv::Point(-1, -1), 6);
    std::vector<cv::Point2f> p0, p1;
    cv::goodFeaturesToTrack(g0, p0, 400, 0.01, 6, allowed);
    ASSERT_GT(p0.size(), 150u) << scenario;
    std::vector<unsigned char> status;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(g0, g1, p0, p1, status, err, cv::Size(21, 21), 3);
    std::vector<double> errors;
    int ground = 0;
    for (size_t i = 0; i < p0.size(); ++i) {
      if (!status[i]) continue;
      const RayHit h = r0.Cast(Eigen::Vector2d(p0[i].x, p0[i].y));
      if (h.kind == HitKind::kSky || h.object_id >= 0) continue;
      const Eigen::Vector3d c1 = r1.pose().ToCamera(h.point);
      if (c1.z() < 0.5) continue;
      // Features at depth discontinuities mix two motions; keep those whose neighbourhood
      // lies on one surface.
      const RayHit hx = r0.Cast(Eigen::Vector2d(p0[i].x + 4, p0[i].y + 4));
      const RayHit hy = r0.Cast(Eigen::Vector2d(p0[i].x - 4, p0[i].y - 4));
      if (hx.box != h.box || hy.box != h.box || hx.kind != h.kind || hy.kind != h.kind) continue;
      const Eigen::Vector2d truth = seq.camera().Project(c1);
      // Large displacements near the car come with strong local expansion, which breaks LK's
      // translational model whatever the texture; they test the tracker, not the renderer.
      if ((truth - Eigen::Vector2d(p0[i].x, p0[i].y)).norm() > 12.0) continue;
      errors.push_back((truth - Eigen::Vector2d(p1[i].x, p1[i].y)).norm());
      ground += h.kind == HitKind::kGround;
    }
    ASSERT_GT(errors.size(), 100u) << scenario;
    EXPECT_GT(ground, 20) << scenario;
    std::sort(errors.begin(), errors.end());
    // Measured: median 0.11-0.15 px, 90th percentile ~0.6 px (sensor noise, lane-line
    // aperture, expansion). A texture not fixed to the world errs by the whole flow (pixels).
    EXPECT_LT(errors[errors.size() / 2], 0.25) << scenario;
    EXPECT_LT(errors[errors.size() * 9 / 10], 1.0) << scenario;
  }
}

// The culled renderer's object ids equal a brute-force cast of every pixel centre, and the
// 255 area of the ground truth is exactly the number of pixels whose ray hits a mover.
TEST(FrameRenderer, MaskIsExactlyThePixelsWhoseRayHitsAMovingObject) {
  for (const std::string scenario : {"straight", "crossing", "overtake", "stop-and-go"}) {
    const SynthSequence seq = Sequence(scenario, 160, 90);
    bool centre_checked = false;
    for (int frame : {0, 30, 59}) {
      const FrameRenderer r = seq.Renderer(frame);
      const cv::Mat ids = r.RenderObjectIds();
      const cv::Mat gt = GroundTruthMask(ids);
      int hits = 0, mismatches = 0;
      for (int y = 0; y < 90; ++y) {
        for (int x = 0; x < 160; ++x) {
          const RayHit h = r.Cast(Eigen::Vector2d(x, y));
          const int expected = h.object_id >= 0 ? h.object_id : 0;
          hits += expected > 0;
          mismatches += ids.at<int>(y, x) != expected;
        }
      }
      EXPECT_EQ(mismatches, 0) << scenario << " frame " << frame;
      EXPECT_EQ(cv::countNonZero(gt == 255), hits) << scenario << " frame " << frame;
      // The projected centre of a visible moving box is 255.
      for (const Box& b : r.boxes()) {
        if (b.object_id < 0) continue;
        const Eigen::Vector3d c = r.pose().ToCamera(b.center);
        if (c.z() < 1.0) continue;
        const Eigen::Vector2d p = seq.camera().Project(c);
        const int x = static_cast<int>(std::lround(p.x())),
                  y = static_cast<int>(std::lround(p.y()));
        if (x < 0 || y < 0 || x >= 160 || y >= 90) continue;
        if (r.Cast(Eigen::Vector2d(x, y)).object_id != b.object_id) continue;  // occluded
        EXPECT_EQ(gt.at<unsigned char>(y, x), 255);
        centre_checked = true;
      }
      EXPECT_EQ(gt.at<unsigned char>(0, 80), 0);  // top centre: sky
    }
    EXPECT_TRUE(centre_checked) << scenario;
  }
}

TEST(GroundTruthMask, MarksAOnePixelUnknownRingOutsideObjects) {
  cv::Mat ids(10, 12, CV_32S, cv::Scalar(0));
  ids(cv::Rect(4, 3, 3, 3)).setTo(2);
  ids.at<int>(9, 11) = 5;  // corner: ring clipped by the border
  const cv::Mat gt = GroundTruthMask(ids);
  EXPECT_EQ(cv::countNonZero(gt == 255), 10);
  EXPECT_EQ(cv::countNonZero(gt == 170), 16 + 3);
  EXPECT_EQ(cv::countNonZero(gt == 0), 120 - 10 - 19);
  EXPECT_EQ(gt.at<unsigned char>(2, 3), 170);
  EXPECT_EQ(gt.at<unsigned char>(1, 3), 0);
}

TEST(FrameRenderer, SensorNoiseIsSeededAndOptional) {
  SynthOptions o;
  o.width = 96;
  o.height = 54;
  const SynthSequence seq(o);
  const FrameRenderer r = seq.Renderer(3);
  const cv::Mat a = r.RenderImage(1), b = r.RenderImage(1), c = r.RenderImage(2);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_INF), 0.0);
  o.render.noise_sigma = 0.0;
  const SynthSequence clean(o);
  const FrameRenderer rc = clean.Renderer(3);
  EXPECT_EQ(cv::norm(rc.RenderImage(1), rc.RenderImage(2), cv::NORM_INF), 0.0);
  // Noise of sigma 1 moves pixels by a few grey levels at most.
  EXPECT_LT(cv::norm(a, rc.RenderImage(1), cv::NORM_INF), 6.0);
}

TEST(RenderOptions, CheckNamesTheField) {
  RenderOptions o;
  o.supersample = 0;
  try {
    o.Check();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("supersample"), std::string::npos);
  }
}

}  // namespace
}  // namespace foeground::synth
