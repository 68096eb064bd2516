#include "foeground/detect/geometric_classifier.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

namespace foeground {
namespace {

// A world with exact truth: camera 1.5 m above a flat road (world: x right, y down, z forward,
// road at y = +1.5), yawing at `yaw_rate` rad/frame while driving at `speed_kmh` along its
// heading, 20 fps. Point sets: road, a parked car's side (static, closer than the road behind
// it), a lead car moving with us at 95 % of our speed, a pedestrian crossing at 1.5 m/s.
struct World {
  Camera camera;
  double height = 1.5, fps = 20.0, speed_kmh = 40.0, yaw_rate = 0.0;
  enum Kind {
    kRoad,
    kParked,
    kLead,
    kPedestrian,
    kOncoming,
    kCanopy,
    kAttached,
    kLeadTop,
    kFar,
    kSmall,
    kOvertaking
  };
  static constexpr int kNumKinds = 11;
  struct Point {
    Eigen::Vector3d X;  // world position at frame 0
    Kind kind;
  };
  std::vector<Point> points;
  // Static vertical faces that hide what is behind them (a parked van): x range, top above the
  // road (m) and depth.
  struct StaticFace {
    double x_lo, x_hi, top, z;
  };
  std::vector<StaticFace> static_faces;

  // with_oncoming: also an oncoming car in the other lane, its front face 30 m ahead at frame 0,
  // driving toward us as fast as we drive.
  // with_canopy: a static tree canopy 4.5..6 m above the road ahead (18..26 m), overhanging it;
  // with_attached: points fixed to the camera (a reflection in the windshield) 3 m ahead,
  // 0.4..0.6 m below it. Both are added after the others, from their own random stream.
  // with_lead_top: the lead car's top, 1.45..1.75 m above the road (above the camera: at and
  // above the horizon), and static background 60 m ahead beside it (5..8 m to either side,
  // 0.8..2.5 m up), from a third stream.
  // with_small: a 0.25 m cube 8 m ahead (at frame 0) and 2 m to the left, 0.2..0.45 m above the
  // road, crossing like the pedestrian (a ball, a small animal), from a fourth stream.
  // with_overtaking: four corners of a car overtaking us in the left lane at 1.6 times our speed,
  // 0.8 m above the road, 5.8..9.5 m ahead at frame 0, 44 px apart in the image (a car's side
  // panels have no corners between).
  explicit World(bool with_oncoming = false, bool with_canopy = false, bool with_attached = false,
                 bool with_lead_top = false, bool with_small = false,
                 bool with_overtaking = false) {
    camera.width = 1280;
    camera.height = 720;
    camera.K << 900, 0, 640, 0, 900, 380, 0, 0, 1;
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    // The road ends at the kerb where the car is parked (x = 3.5): road points beyond it would
    // be seen through the parked car, which no camera does and which the object-depth test
    // (a point seen above visible road stands behind it) rightly relies on.
    for (int i = 0; i < 700; ++i) {
      points.push_back({{-7 + 10.4 * u(rng), height, 4 + 50 * u(rng)}, kRoad});
    }
    for (int i = 0; i < 60; ++i) {  // parked car: side face at x = 3.5, 8..12 m, 0.3..1.4 m up
      points.push_back({{3.5, height - 0.3 - 1.1 * u(rng), 8 + 4 * u(rng)}, kParked});
    }
    for (int i = 0; i < 60; ++i) {  // lead car: back face 15 m ahead
      points.push_back({{-0.9 + 1.8 * u(rng), height - 0.3 - 1.1 * u(rng), 15.0}, kLead});
    }
    for (int i = 0; i < 40; ++i) {  // pedestrian 10 m ahead, crossing right to left
      points.push_back(
          {{2.0 + 0.4 * u(rng), height - 1.7 * u(rng), 10.0 + 0.3 * u(rng)}, kPedestrian});
    }
    for (int i = 0; with_oncoming && i < 60; ++i) {
      points.push_back({{-3.2 + 1.8 * u(rng), height - 0.3 - 1.1 * u(rng), 30.0}, kOncoming});
    }
    std::mt19937 rng2(5);
    for (int i = 0; with_canopy && i < 80; ++i) {
      points.push_back(
          {{-4.0 + 6.0 * u(rng2), height - 4.5 - 1.5 * u(rng2), 18.0 + 8.0 * u(rng2)}, kCanopy});
    }
    for (int i = 0; with_attached && i < 30; ++i) {
      points.push_back({{-1.0 + 2.0 * u(rng2), 0.4 + 0.2 * u(rng2), 3.0}, kAttached});
    }
    std::mt19937 rng3(6);
    for (int i = 0; with_lead_top && i < 30; ++i) {
      points.push_back({{-0.9 + 1.8 * u(rng3), height - 1.45 - 0.3 * u(rng3), 15.0}, kLeadTop});
    }
    for (int i = 0; with_lead_top && i < 40; ++i) {
      const double side = i % 2 ? 1.0 : -1.0;
      points.push_back({{side * (5.0 + 3.0 * u(rng3)), height - 0.8 - 1.7 * u(rng3), 60.0}, kFar});
    }
    for (const double column : {300.0, 344.0, 388.0, 432.0}) {
      if (!with_overtaking) break;
      const double x = -2.2, z = -x * 900.0 / (640.0 - column);
      points.push_back({{x, height - 0.8, z}, kOvertaking});
    }
    std::mt19937 rng4(7);
    for (int i = 0; with_small && i < 12; ++i) {
      points.push_back(
          {{-2.0 + 0.25 * u(rng4), height - 0.2 - 0.25 * u(rng4), 8.0 + 0.25 * u(rng4)}, kSmall});
    }
  }

  double Step() const { return speed_kmh / 3.6 / fps; }

  // Camera pose at frame t: position and world->camera rotation.
  void Pose(int t, Eigen::Vector3d* c, Eigen::Matrix3d* R_cw) const {
    double yaw = 0.0;
    Eigen::Vector3d pos = Eigen::Vector3d::Zero();
    for (int k = 0; k < t; ++k) {
      pos += Step() * Eigen::Vector3d(std::sin(yaw), 0, std::cos(yaw));
      yaw += yaw_rate;
    }
    *c = pos;
    *R_cw = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix().transpose();
  }

  Eigen::Vector3d Position(const Point& p, int t) const {
    switch (p.kind) {
      case kLead:
      case kLeadTop:
        return p.X + Eigen::Vector3d(0, 0, 0.95 * Step() * t);
      case kPedestrian:
      case kSmall:
        return p.X + Eigen::Vector3d(-1.5 / fps * t, 0, 0);
      case kOncoming:
        return p.X - Eigen::Vector3d(0, 0, Step() * t);
      case kOvertaking:
        return p.X + Eigen::Vector3d(0, 0, 1.6 * Step() * t);
      case kAttached: {  // X is in the camera frame
        Eigen::Vector3d c;
        Eigen::Matrix3d R_cw;
        Pose(t, &c, &R_cw);
        return c + R_cw.transpose() * p.X;
      }
      default:
        return p.X;
    }
  }

  std::optional<Eigen::Vector2d> Project(const Point& p, int t) const {
    Eigen::Vector3d c;
    Eigen::Matrix3d R;
    Pose(t, &c, &R);
    const Eigen::Vector3d Xc = R * (Position(p, t) - c);
    if (Xc.z() < 1.0) return std::nullopt;
    const Eigen::Vector3d q = camera.K * Xc;
    const Eigen::Vector2d px = q.head<2>() / q.z();
    if (px.x() < 0 || px.y() < 0 || px.x() >= 1280 || px.y() >= 720) return std::nullopt;
    return px;
  }

  // The back faces of the lead and the oncoming car at frame t, as image rectangles (from the
  // road up to the car's top, moving with the car) and camera depths: no camera sees the road
  // through a car, and the object tests rightly rely on that.
  struct Occluder {
    Eigen::Vector2d top_left, bottom_right;  // pixels
    double depth;                            // camera z, metres
  };
  std::vector<Occluder> Occluders(int t) const {
    struct Face {
      Kind kind;
      double x_lo, x_hi, top, z;
    };
    bool has_lead = false, has_top = false, has_oncoming = false;
    for (const Point& q : points) {
      has_lead = has_lead || q.kind == kLead;
      has_top = has_top || q.kind == kLeadTop;
      has_oncoming = has_oncoming || q.kind == kOncoming;
    }
    std::vector<Face> faces;
    if (has_lead) faces.push_back({kLead, -0.9, 0.9, has_top ? 1.75 : 1.4, 15.0});
    if (has_oncoming) faces.push_back({kOncoming, -3.2, -1.4, 1.4, 30.0});
    for (const StaticFace& f : static_faces) faces.push_back({kParked, f.x_lo, f.x_hi, f.top, f.z});
    Eigen::Vector3d c;
    Eigen::Matrix3d R;
    Pose(t, &c, &R);
    std::vector<Occluder> out;
    for (const Face& f : faces) {
      const Eigen::Vector3d a = R * (Position({{f.x_lo, height - f.top, f.z}, f.kind}, t) - c);
      const Eigen::Vector3d b = R * (Position({{f.x_hi, height, f.z}, f.kind}, t) - c);
      if (a.z() < 1.0) continue;
      out.push_back({(camera.K * a).hnormalized(), (camera.K * b).hnormalized(), a.z()});
    }
    return out;
  }

  // Whether point p, at frame t, lies behind one of that frame's occluders.
  bool Hidden(const Point& p, int t, const std::vector<Occluder>& occluders) const {
    Eigen::Vector3d c;
    Eigen::Matrix3d R;
    Pose(t, &c, &R);
    const Eigen::Vector3d X = R * (Position(p, t) - c);
    const Eigen::Vector2d px = (camera.K * X).hnormalized();
    for (const Occluder& o : occluders) {
      if (X.z() > o.depth && px.x() >= o.top_left.x() && px.x() <= o.bottom_right.x() &&
          px.y() >= o.top_left.y() && px.y() <= o.bottom_right.y()) {
        return true;
      }
    }
    return false;
  }

  std::vector<FlowVector> Vectors(int t, std::vector<Kind>* kinds, std::mt19937* rng) const {
    std::normal_distribution<double> noise(0.0, 0.2);
    std::vector<FlowVector> v;
    kinds->clear();
    const std::vector<Occluder> before = Occluders(t - 1), now = Occluders(t);
    for (size_t i = 0; i < points.size(); ++i) {
      const auto a = Project(points[i], t - 1), b = Project(points[i], t);
      if (!a || !b) continue;
      const Kind k = points[i].kind;
      const bool is_static = k == kRoad || k == kParked || k == kCanopy || k == kFar;
      if (is_static && (Hidden(points[i], t - 1, before) || Hidden(points[i], t, now))) continue;
      FlowVector f;
      f.track_id = static_cast<std::int64_t>(i);
      f.p0 = *a + Eigen::Vector2d(noise(*rng), noise(*rng));
      f.p1 = *b + Eigen::Vector2d(noise(*rng), noise(*rng));
      v.push_back(f);
      kinds->push_back(points[i].kind);
    }
    return v;
  }
};

struct Tally {
  int n[World::kNumKinds] = {}, moving[World::kNumKinds] = {}, outlier[World::kNumKinds] = {};
  double Fraction(World::Kind k) const { return n[k] ? static_cast<double>(moving[k]) / n[k] : -1; }
};

Tally Count(const FrameResult& r, const std::vector<World::Kind>& kinds) {
  Tally t;
  for (size_t i = 0; i < kinds.size(); ++i) {
    ++t.n[kinds[i]];
    t.moving[kinds[i]] += r.labels[i] == VectorLabel::kMoving;
    t.outlier[kinds[i]] += r.labels[i] == VectorLabel::kOutlier;
  }
  return t;
}

// The most vectors of `kind` whose frame-t end lies in one of the report's group boxes.
int LargestGroup(const GeometricReport& rep, const FrameResult& r,
                 const std::vector<World::Kind>& kinds, World::Kind kind) {
  int largest = 0;
  for (const TrackGroup& g : rep.track_groups) {
    int in = 0;
    for (size_t i = 0; i < kinds.size(); ++i) {
      const cv::Point p(cvRound(r.vectors[i].p1.x()), cvRound(r.vectors[i].p1.y()));
      in +=
          kinds[i] == kind && (g.box + cv::Size(1, 1)).contains(p);  // boundingRect: far edges out
    }
    largest = std::max(largest, in);
  }
  return largest;
}

GeometricClassifierOptions SparseOnly() {
  GeometricClassifierOptions o;
  o.dense = false;  // no images in this test
  return o;
}

// A fresh classifier over frames 1..frames of `w` (sparse only, no images), the vectors'
// noise drawn from `seed`: the last frame's result, and in *kinds the kind of each of its
// vectors. height_known = false: the classifier is not told the camera height.
FrameResult Simulate(const World& w, const GeometricClassifierOptions& o, unsigned seed, int frames,
                     std::vector<World::Kind>* kinds, bool height_known = true) {
  GeometricClassifier c(w.camera, height_known ? std::optional<double>(w.height) : std::nullopt,
                        w.fps, {1280, 720}, o);
  std::mt19937 rng(seed);
  FrameResult r;
  for (int t = 1; t <= frames; ++t) r = c.Classify(t, w.Vectors(t, kinds, &rng), {}, {});
  return r;
}

void RunAndCheck(const World& w) {
  std::vector<World::Kind> kinds;
  const FrameResult r = Simulate(w, SparseOnly(), 9, 8, &kinds);
  ASSERT_TRUE(r.foe.has_value()) << r.note;
  ASSERT_TRUE(r.speed_kmh.has_value()) << r.note;
  // The scale comes from the road only and is exact (no linearisation): within 3 %.
  EXPECT_NEAR(*r.speed_kmh, w.speed_kmh, 0.03 * w.speed_kmh);
  const Tally tally = Count(r, kinds);
  EXPECT_LT(tally.Fraction(World::kRoad), 0.02);
  // Closer than the road but static: the paper's model flags it, the ground bound must not.
  EXPECT_LT(tally.Fraction(World::kParked), 0.05);
  // Moving with us: near-zero flow where the road flows fast. Decidable only well below the
  // horizon: near it the road's own flow is below noise. The road flows ~ v^2 step / (f h) at
  // v px below the horizon, so the bound's deficit (70 % of it, the margin) is 1.0 px per frame
  // at v = 60 px here: 3 noise sigmas in a single frame. Above that the dense mask and the
  // object region carry the detection.
  // Crossing: flow off the radial lines, except along the horizon row where crossing motion is
  // itself radial.
  const double horizon = r.foe->y();
  int low[World::kNumKinds] = {}, low_moving[World::kNumKinds] = {};
  for (size_t i = 0; i < kinds.size(); ++i) {
    if (r.vectors[i].p0.y() < horizon + 60.0) continue;
    ++low[kinds[i]];
    low_moving[kinds[i]] += r.labels[i] == VectorLabel::kMoving;
  }
  ASSERT_GT(low[World::kLead], 5);
  ASSERT_GT(low[World::kPedestrian], 5);
  EXPECT_GT(low_moving[World::kLead], 0.9 * low[World::kLead]);
  EXPECT_GT(low_moving[World::kPedestrian], 0.9 * low[World::kPedestrian]);
  EXPECT_GT(tally.Fraction(World::kLead), 0.25);
  EXPECT_GT(tally.Fraction(World::kPedestrian), 0.75);
  // Both movers become objects.
  int lead_boxes = 0;
  for (const DetectedObject& o : r.objects) {
    for (size_t i = 0; i < kinds.size(); ++i) {
      if (kinds[i] == World::kLead &&
          o.box.contains(cv::Point(cvRound(r.vectors[i].p1.x()), cvRound(r.vectors[i].p1.y())))) {
        ++lead_boxes;
        break;
      }
    }
  }
  EXPECT_GE(lead_boxes, 1);
}

TEST(GeometricClassifier, StraightRoadLeadCarPedestrianParkedCar) {
  World w;
  RunAndCheck(w);
}

TEST(GeometricClassifier, TurningDoesNotBreakIt) {
  World w;
  w.yaw_rate = 10.0 * M_PI / 180.0 / w.fps;  // 10 deg/s
  RunAndCheck(w);
}

// An oncoming car's flow is radial and faster than the road behind it: only the object-depth
// test sees it. At 21-30 m and 95 px from the FOE it flows about 2.5 px/frame faster than a
// static point standing there, while the bound is loose by the gap to the road track below
// (here at most a few metres) plus the 30 % margin: a margin of several noise sigmas per frame.
TEST(GeometricClassifier, OncomingCarIsCaughtByObjectDepth) {
  World w(/*with_oncoming=*/true);
  std::vector<World::Kind> kinds;
  const FrameResult r = Simulate(w, SparseOnly(), 11, 8, &kinds);
  ASSERT_TRUE(r.foe.has_value()) << r.note;
  const Tally tally = Count(r, kinds);
  ASSERT_GT(tally.n[World::kOncoming], 20);
  EXPECT_GT(tally.Fraction(World::kOncoming), 0.8);
  EXPECT_LT(tally.Fraction(World::kParked), 0.05);
  EXPECT_LT(tally.Fraction(World::kRoad), 0.02);

  // With the test off, the same car passes as static structure closer than the road.
  GeometricClassifierOptions off = SparseOnly();
  off.object_depth_band_px = 0.0;
  const FrameResult r_off = Simulate(w, off, 11, 8, &kinds);
  EXPECT_LT(Count(r_off, kinds).Fraction(World::kOncoming), 0.2);
}

// A van parked 40 m ahead, just right of the FOE (its back face 0.8..2.0 m to the right, 2.5 m
// high), at 80 km/h. Its lower body's tracks (0.8..1.0 m up, 11-20 px below the horizon over
// the 8 frames) flow 1-2 px a frame and the road at their pixels, about three times as deep,
// 0.3-0.6 px: the road-like test's 2 noise sigmas (0.7 px) admit them as road. Bounded by the
// road's rate there, the van's upper body (1.4..2.4 m up) flowed too fast for a static point
// and was called oncoming (24 of its 30 tracks, measured with the road's rate alone); where the
// road's own flow is within 2 sigmas of zero the bound takes the track's measured rate when it
// is faster (the parked van on `curve` seed 1).
TEST(GeometricClassifier, ParkedVanNearTheFoeIsNotOncoming) {
  World w;
  w.speed_kmh = 80.0;
  // Without the lead car, which would hide the van's lower body.
  w.points.erase(std::remove_if(w.points.begin(), w.points.end(),
                                [](const World::Point& p) { return p.kind == World::kLead; }),
                 w.points.end());
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 12; ++i) {  // lower body
    w.points.push_back({{0.8 + 1.2 * u(rng), w.height - 0.8 - 0.2 * u(rng), 40.0}, World::kParked});
  }
  const size_t upper = w.points.size();
  for (int i = 0; i < 30; ++i) {
    w.points.push_back({{0.8 + 1.2 * u(rng), w.height - 1.4 - 1.0 * u(rng), 40.0}, World::kParked});
  }
  w.static_faces.push_back({0.8, 2.0, 2.5, 40.01});  // just behind its own points
  std::vector<World::Kind> kinds;
  const FrameResult r = Simulate(w, SparseOnly(), 13, 8, &kinds);
  ASSERT_TRUE(r.foe.has_value()) << r.note;
  int n_upper = 0, moving_upper = 0;
  for (size_t i = 0; i < r.vectors.size(); ++i) {
    const auto id = static_cast<size_t>(r.vectors[i].track_id);
    if (id < upper || id >= upper + 30) continue;
    ++n_upper;
    moving_upper += r.labels[i] == VectorLabel::kMoving;
  }
  ASSERT_GT(n_upper, 20);
  EXPECT_LE(moving_upper, 1) << "of " << n_upper;
  EXPECT_LT(Count(r, kinds).Fraction(World::kRoad), 0.02);
}

// Road tracks at an occlusion edge: for four frames a mover passing beside them drags their LK
// windows along (their flow is the road's plus 5 px to the right, toward the FOE: many sigmas
// a frame), then they fall back onto the road. What the mover did is not evidence about the
// road they sit on afterwards: at their flow's jump the summed evidence restarts
// (track_jump_sigmas), and the log-odds' own memory (decay 0.7 from their clamp of 6, -1 a
// frame for a static vector) lets them go within a few frames. Without the
// restart their sums, many sigmas a frame for four frames, decay by only 0.85 a frame and
// keep them moving (measured at frame 10, four frames after: 2 of 177 moving with the restart,
// 176 without).
TEST(GeometricClassifier, TracksDraggedByAPassingMoverAreStaticOnceTheyFallOff) {
  const World w;
  const int kFrames = 10;
  for (const bool restart : {true, false}) {
    GeometricClassifierOptions o = SparseOnly();
    if (!restart) o.track_jump_sigmas = 0.0;
    GeometricClassifier c(w.camera, w.height, w.fps, {1280, 720}, o);
    std::mt19937 rng(14);
    std::vector<World::Kind> kinds;
    std::vector<bool> dragged(w.points.size(), false);
    int n_dragged = 0;
    FrameResult r;
    int moving_at_burst_end = 0;
    for (int t = 1; t <= kFrames; ++t) {
      std::vector<FlowVector> v = w.Vectors(t, &kinds, &rng);
      if (t == 1) {  // the road tracks in a patch 20-60 px below the horizon, left of the FOE
        for (size_t i = 0; i < v.size(); ++i) {
          const Eigen::Vector2d& p = v[i].p0;
          if (kinds[i] == World::kRoad && p.x() > 430 && p.x() < 580 && p.y() > 400 &&
              p.y() < 440) {
            dragged[static_cast<size_t>(v[i].track_id)] = true;
            ++n_dragged;
          }
        }
      }
      for (FlowVector& f : v) {
        if (t >= 3 && t <= 6 && dragged[static_cast<size_t>(f.track_id)]) {
          f.p1 += Eigen::Vector2d(5.0, 0.0);
        }
      }
      r = c.Classify(t, v, {}, {});
      if (t == 6) {
        for (size_t i = 0; i < r.vectors.size(); ++i) {
          moving_at_burst_end += dragged[static_cast<size_t>(r.vectors[i].track_id)] &&
                                 r.labels[i] == VectorLabel::kMoving;
        }
      }
    }
    ASSERT_GE(n_dragged, 8);
    // While dragged they are movers either way.
    EXPECT_GE(moving_at_burst_end, 0.9 * n_dragged) << "restart " << restart;
    int n = 0, moving = 0;
    for (size_t i = 0; i < r.vectors.size(); ++i) {
      if (!dragged[static_cast<size_t>(r.vectors[i].track_id)]) continue;
      ++n;
      moving += r.labels[i] == VectorLabel::kMoving;
    }
    ASSERT_GE(n, 8);
    std::printf("[ dragged  ] restart %d: %d of %d moving at frame %d (4 frames after)\n",
                static_cast<int>(restart), moving, n, kFrames);
    if (restart) {
      EXPECT_LE(moving, 0.1 * n);
    } else {
      EXPECT_GE(moving, 0.5 * n);
    }
    // The pedestrian, which moves throughout, keeps its label either way.
    EXPECT_GT(Count(r, kinds).Fraction(World::kPedestrian), 0.75) << "restart " << restart;
  }
}

// A canopy overhanging the road is seen above road points that are far behind it: a static
// point "standing" there would flow slower than the road point, the canopy flows several times
// faster. At the road point's depth it would be 15+ m above the road: no vehicle, so the
// object-depth test must leave it alone (object_depth_max_height_m), and with the height cap
// lifted it would flag it.
TEST(GeometricClassifier, OverhangingCanopyIsNotAnOncomingObject) {
  World w(/*with_oncoming=*/true, /*with_canopy=*/true);
  for (const bool capped : {true, false}) {
    GeometricClassifierOptions o = SparseOnly();
    if (!capped) o.object_depth_max_height_m = 1e9;
    std::vector<World::Kind> kinds;
    const FrameResult r = Simulate(w, o, 12, 8, &kinds);
    ASSERT_TRUE(r.foe.has_value()) << r.note;
    const Tally tally = Count(r, kinds);
    ASSERT_GT(tally.n[World::kCanopy], 40);
    if (capped) {
      EXPECT_LT(tally.Fraction(World::kCanopy), 0.05);
      EXPECT_GT(tally.Fraction(World::kOncoming), 0.8);  // the car still is one
    } else {
      EXPECT_GT(tally.Fraction(World::kCanopy), 0.5);
    }
  }
}

// Points fixed to the camera (a windshield reflection) have zero flow where the road streams
// past at ~9 px per frame (40 km/h, 150 px below the horizon): outliers, not the "slower than
// the road" movers the ground bound alone would make of them.
TEST(GeometricClassifier, CameraFixedPointsAreOutliersNotMovers) {
  World w(/*with_oncoming=*/false, /*with_canopy=*/false, /*with_attached=*/true);
  for (const bool rule : {true, false}) {
    GeometricClassifierOptions o = SparseOnly();
    if (!rule) o.attached_min_road_flow_px = 1e9;
    std::vector<World::Kind> kinds;
    const FrameResult r = Simulate(w, o, 13, 8, &kinds);
    ASSERT_TRUE(r.speed_kmh.has_value()) << r.note;
    EXPECT_NEAR(*r.speed_kmh, w.speed_kmh, 0.03 * w.speed_kmh);
    const Tally tally = Count(r, kinds);
    ASSERT_EQ(tally.n[World::kAttached], 30);
    if (rule) {
      EXPECT_EQ(tally.moving[World::kAttached], 0);
      // Outliers, but for the odd one near the FOE's column where the road there flows less
      // than attached_min_road_flow_px (still not moving: the ground bound forgives it too).
      EXPECT_GE(tally.outlier[World::kAttached], 27);
      EXPECT_GT(tally.Fraction(World::kLead), 0.25);  // the lead car is not one of them
    } else {
      EXPECT_GT(tally.Fraction(World::kAttached), 0.9);
    }
  }
}

// A hood in view: 1500 points fixed to the camera, 0.6..0.9 m below it and 2.5..3.5 m ahead (in
// the image they lie where the road 4..9 m ahead is, inside the road region that gives the
// scale), twice the road's 700. Their zero flow is the median of the road region's samples,
// and without still_min_frames the speed reads near zero; a track that has stayed put for
// still_min_frames frames no longer counts as road, and from then on the speed is the road's.
TEST(GeometricClassifier, TracksFixedToTheCameraDoNotSetTheSpeed) {
  World w;
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 1500; ++i) {
    w.points.push_back({{-2.0 + 4.0 * u(rng), 0.6 + 0.3 * u(rng), 2.5 + u(rng)}, World::kAttached});
  }
  for (const bool rule : {true, false}) {
    GeometricClassifierOptions o = SparseOnly();
    if (!rule) o.still_min_frames = 0;
    std::vector<World::Kind> kinds;
    const FrameResult r = Simulate(w, o, 17, 10, &kinds);
    ASSERT_TRUE(r.speed_kmh.has_value()) << r.note;
    std::printf("[ rule %d   ] speed %.2f km/h (true %.0f)\n", rule, *r.speed_kmh, w.speed_kmh);
    if (rule) {
      EXPECT_NEAR(*r.speed_kmh, w.speed_kmh, 0.03 * w.speed_kmh);
    } else {
      EXPECT_LT(*r.speed_kmh, 0.5 * w.speed_kmh);
    }
  }
}

// The top of the lead car (95 % of our speed, 15 m ahead) is at and above the horizon: no test
// bounds a static point's depth there and its flow (~0.15 px/frame of expansion) is what far
// background could have. Its lower body is moving by the ground bound; the top fits the
// body's flow field and joins it (object extent, join_gate). Static background 60 m ahead beside
// the car is outside its columns and, where near them, flows ~0.6 px/frame more than the car's
// field predicts there: it stays out. Without the join, the top is never moving and the body's
// upper rows (a few pixels below the horizon, where the ground bound is skipped) neither.
TEST(GeometricClassifier, TopOfALeadCarJoinsItsBodyNotTheBackgroundBesideIt) {
  World w(/*with_oncoming=*/false, /*with_canopy=*/false, /*with_attached=*/false,
          /*with_lead_top=*/true);
  for (const bool join : {true, false}) {
    GeometricClassifierOptions o = SparseOnly();
    if (!join) o.join_gate = 0.0;
    std::vector<World::Kind> kinds;
    const FrameResult r = Simulate(w, o, 14, 8, &kinds);
    ASSERT_TRUE(r.foe.has_value()) << r.note;
    const Tally tally = Count(r, kinds);
    ASSERT_GT(tally.n[World::kLeadTop], 20);
    ASSERT_GT(tally.n[World::kFar], 30);
    std::printf("[ join %d ] lead %.2f top %.2f far %.2f road %.3f parked %.2f\n", join,
                tally.Fraction(World::kLead), tally.Fraction(World::kLeadTop),
                tally.Fraction(World::kFar), tally.Fraction(World::kRoad),
                tally.Fraction(World::kParked));
    EXPECT_LT(tally.Fraction(World::kRoad), 0.02);
    EXPECT_LT(tally.Fraction(World::kParked), 0.05);
    EXPECT_LT(tally.Fraction(World::kFar), 0.1);
    if (join) {
      // Measured 1.00; 0.67 while tracks within min_foe_distance_px of the FOE (outliers:
      // no direction) could not join, and a third of this top is that close to it.
      EXPECT_GT(tally.Fraction(World::kLeadTop), 0.9);
      EXPECT_GT(tally.Fraction(World::kLead), 0.8);  // the body's upper rows join too
    } else {
      EXPECT_LT(tally.Fraction(World::kLeadTop), 0.2);
    }
  }
}

// The aperture problem: tracks on a building's vertical outline (static, 6 m right of us,
// 30..40 m ahead, 0..8 m up) slide along it, here 0.8 px down every frame, so their flow is
// off the radial line by most of that. With their windows' aperture (elongated along y, as the
// tracker measures on such an edge) the direction test expects that noise, up to the cap, and
// fewer of them read as moving than as corners (identity aperture); with a large cap, none.
// The rest of the world is unaffected either way.
TEST(GeometricClassifier, TracksSlidingAlongAnEdgeAreNotMovingGivenTheirAperture) {
  const World w;
  std::vector<World::Point> edge;
  std::mt19937 rng_edge(8);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 30; ++i) {
    edge.push_back(
        {{6.0, w.height - 8.0 * u(rng_edge), 30.0 + 10.0 * u(rng_edge)}, World::kParked});
  }
  Eigen::Matrix2d along_y;
  along_y << 1.0, 0.0, 0.0, 40.0;
  // Moving edge tracks per configuration: as corners, with their aperture at the default cap
  // (2), with a cap of 30.
  int moving_of[3] = {};
  for (int config = 0; config < 3; ++config) {
    const bool with_aperture = config > 0;
    GeometricClassifierOptions o = SparseOnly();
    if (config == 2) o.aperture_max_inflation = 30.0;
    GeometricClassifier c(w.camera, w.height, w.fps, {1280, 720}, o);
    std::mt19937 rng(9);
    std::vector<World::Kind> kinds;
    FrameResult r;
    size_t first_edge = 0;
    for (int t = 1; t <= 10; ++t) {
      std::vector<FlowVector> v = w.Vectors(t, &kinds, &rng);
      first_edge = v.size();
      for (size_t j = 0; j < edge.size(); ++j) {
        const auto a = w.Project(edge[j], t - 1), b = w.Project(edge[j], t);
        if (!a || !b) continue;
        FlowVector f;
        f.track_id = 100000 + static_cast<std::int64_t>(j);
        f.p0 = *a;
        f.p1 = *b + Eigen::Vector2d(0.0, 0.8);
        if (with_aperture) f.aperture = along_y;
        v.push_back(f);
      }
      r = c.Classify(t, v, {}, {});
    }
    ASSERT_TRUE(r.foe.has_value()) << r.note;
    int n = 0, moving = 0;
    for (size_t i = first_edge; i < r.vectors.size(); ++i) {
      ++n;
      moving += r.labels[i] == VectorLabel::kMoving;
    }
    ASSERT_GT(n, 20);
    const Tally tally = Count(r, kinds);
    std::printf("[ aperture ] %-8s edge moving %d / %d, road %.3f, lead %.2f\n",
                config == 0 ? "off" : (config == 1 ? "cap 2" : "cap 30"), moving, n,
                tally.Fraction(World::kRoad), tally.Fraction(World::kLead));
    moving_of[config] = moving;
    // Measured 21 / 30 off (the slide is off the radial line by 0.8 px times the sine of the
    // angle between the radial line and the edge: least for the edge points farthest above
    // and below the horizon), 7 / 30 at the default cap, 0 / 30 at 30.
    if (config == 0) EXPECT_GE(moving, 0.6 * n);
    if (config == 1) EXPECT_LE(moving, 0.35 * n);
    if (config == 2) EXPECT_LE(moving, 0.1 * n);
    EXPECT_LT(tally.Fraction(World::kRoad), 0.02);
    EXPECT_GT(tally.Fraction(World::kLead), 0.25);
  }
  // The larger the cap, the fewer slid tracks read as moving.
  EXPECT_LT(moving_of[1], moving_of[0]);
  EXPECT_LE(moving_of[2], moving_of[1]);
}

// The lead car (15 m ahead at 95 % of our speed, its top joined by the object extent) flows a
// fraction of a pixel per frame: far, and small in the image. Its hull is its region; fixed 8 px
// discs around its outermost tracks lay a halo of background around it. Measured: 613 px off
// the 11660 px face with fixed discs (5 %), none with flow-scaled ones.
TEST(GeometricClassifier, SlowFarObjectsMaskIsNotAHalo) {
  const World w(/*with_oncoming=*/false, /*with_canopy=*/false, /*with_attached=*/false,
                /*with_lead_top=*/true);
  for (const bool scaled : {true, false}) {
    GeometricClassifierOptions o = SparseOnly();
    if (!scaled) o.mask_radius_flow_fraction = 0.0;
    std::vector<World::Kind> kinds;
    const int frames = 8;
    const FrameResult r = Simulate(w, o, 15, frames, &kinds);
    const std::vector<World::Occluder> faces = w.Occluders(frames);
    ASSERT_FALSE(faces.empty());
    const cv::Rect face(
        cv::Point(cvRound(faces[0].top_left.x()), cvRound(faces[0].top_left.y())),
        cv::Point(cvRound(faces[0].bottom_right.x()), cvRound(faces[0].bottom_right.y())));
    const cv::Rect around =
        (face + cv::Size(80, 80) - cv::Point(40, 40)) & cv::Rect(0, 0, r.mask.cols, r.mask.rows);
    const int on_face = cv::countNonZero(r.mask(face));
    const int off_face = cv::countNonZero(r.mask(around)) - on_face;
    std::printf("[ scaled %d ] face %d px, mask on it %d px, off it %d px\n", scaled, face.area(),
                on_face, off_face);
    EXPECT_GT(on_face, 0.6 * face.area());  // the car is found either way
    if (scaled) {
      EXPECT_LT(off_face, 0.01 * face.area());
    } else {
      EXPECT_GT(off_face, 0.03 * face.area());
    }
  }
}

// A near object is large in the image and its few tracks lie far apart: the overtaking car's
// four corners are 41.6-42.8 px apart after one frame, flowing 7-19 px per frame toward the FOE
// while the background flows away from it. With a fixed 40 px link radius no two of them link
// and the car has no group (no hull, no mask region); linked within 4 x their residual flow
// (cluster_radius_flow_fraction), the four are one group.
TEST(GeometricClassifier, NearObjectsTracksLinkOverTheirSize) {
  const World w(false, false, false, false, false, /*with_overtaking=*/true);
  for (const bool scaled : {true, false}) {
    GeometricClassifierOptions o = SparseOnly();
    if (!scaled) {
      o.cluster_radius_flow_fraction = 0.0;
      o.cluster_radius_metric_m = 0.0;
    }
    GeometricClassifier c(w.camera, w.height, w.fps, {1280, 720}, o);
    std::mt19937 rng(21);
    std::vector<World::Kind> kinds;
    GeometricReport rep;
    const FrameResult r = c.Classify(1, w.Vectors(1, &kinds, &rng), {}, {}, &rep);
    const Tally tally = Count(r, kinds);
    ASSERT_EQ(tally.n[World::kOvertaking], 4);
    EXPECT_EQ(tally.moving[World::kOvertaking], 4) << "scaled " << scaled;
    const int largest = LargestGroup(rep, r, kinds, World::kOvertaking);
    std::printf("[ scaled %d ] overtaking car: %d of 4 tracks in one group\n", scaled, largest);
    EXPECT_EQ(largest, scaled ? 4 : 0);
  }
}

// A near car passing us fast (its back 4 m ahead at frame 0, drawing away at twice our speed
// relative to us: 1.11 m per frame), seen by six tracks on its back, 0.6 m apart and 0.5 and
// 1.1 m above the road (105 px apart in the image). Its de-rotated flow is a contraction about
// the FOE, d = tau (p - FOE), tau = -0.22 per frame: 44-110 px per frame, and 29-30 px apart
// between neighbouring tracks, beyond the plain test's 1.5 + 0.25 x the larger flow (17-29 px
// for those pairs): the plain test forms no group of three (mask_min_tracks), so the car would
// have no hull and no region. The expansion test (cluster_expansion) links all six: what one
// contraction explains is within noise of their flow differences.
TEST(GeometricClassifier, ANearCarsTracksLinkByOneExpansion) {
  World w;
  std::vector<World::Point> points;
  for (const World::Point& p : w.points) {
    if (p.kind == World::kRoad) points.push_back(p);
  }
  for (const double x : {-2.0, -1.4, -0.8}) {
    for (const double up : {0.5, 1.1}) points.push_back({{x, w.height - up, 4.0}, World::kFar});
  }
  w.points = points;
  // The six points move with the passing car: kFar is static in World, so the vectors are made
  // here, the car's points at 3x our speed.
  auto vectors = [&](std::vector<bool>* car, std::mt19937* rng) {
    std::normal_distribution<double> noise(0.0, 0.2);
    std::vector<FlowVector> v;
    car->clear();
    for (size_t i = 0; i < w.points.size(); ++i) {
      const World::Point& p = w.points[i];
      const bool on_car = p.kind == World::kFar;
      const double ahead = on_car ? 3.0 * w.Step() : 0.0;
      auto project = [&](int t) -> std::optional<Eigen::Vector2d> {
        const Eigen::Vector3d X = p.X + Eigen::Vector3d(0, 0, ahead * t - w.Step() * t);
        if (X.z() < 1.0) return std::nullopt;
        const Eigen::Vector2d px = (w.camera.K * X).hnormalized();
        if (px.x() < 0 || px.y() < 0 || px.x() >= 1280 || px.y() >= 720) return std::nullopt;
        return px;
      };
      const auto a = project(0), b = project(1);
      if (!a || !b) continue;
      FlowVector f;
      f.track_id = static_cast<std::int64_t>(i);
      f.p0 = *a + Eigen::Vector2d(noise(*rng), noise(*rng));
      f.p1 = *b + Eigen::Vector2d(noise(*rng), noise(*rng));
      v.push_back(f);
      car->push_back(on_car);
    }
    return v;
  };
  for (const bool expansion : {true, false}) {
    GeometricClassifierOptions o = SparseOnly();
    o.cluster_expansion = expansion;
    GeometricClassifier c(w.camera, w.height, w.fps, {1280, 720}, o);
    std::mt19937 rng(25);
    std::vector<bool> car;
    GeometricReport rep;
    const FrameResult r = c.Classify(1, vectors(&car, &rng), {}, {}, &rep);
    ASSERT_TRUE(r.foe.has_value());
    int n = 0, moving = 0;
    for (size_t i = 0; i < car.size(); ++i) {
      n += car[i];
      moving += car[i] && r.labels[i] == VectorLabel::kMoving;
    }
    ASSERT_EQ(n, 6);
    ASSERT_EQ(moving, 6) << "expansion " << expansion;  // flowing toward the FOE
    int largest = 0;                                    // the most car tracks in one group's box
    for (const TrackGroup& g : rep.track_groups) {
      int in = 0;
      for (size_t i = 0; i < car.size(); ++i) {
        const cv::Point p(cvRound(r.vectors[i].p1.x()), cvRound(r.vectors[i].p1.y()));
        in += car[i] && (g.box + cv::Size(1, 1)).contains(p);
      }
      largest = std::max(largest, in);
    }
    std::printf("[ expansion %d ] passing car: %d of 6 tracks in one group\n", expansion, largest);
    if (expansion) {
      EXPECT_EQ(largest, 6);
    } else {
      EXPECT_LT(largest, 6);
    }
  }
}

// A car keeping about our speed has almost no residual flow, so its link radius stays at
// cluster_radius_px. Seen by three tracks low on its back (0.35 m above the road, 15 m ahead,
// 0.75 m apart: 45 px in the image; within the support rule's 50 px, so they keep their
// labels), no two are within 40 px, and without the metric span no group of three forms: its
// mask would be three discs or nothing. The span of 1.5 m at the road's depth at their pixels
// (69 px below the horizon, road 19.6 m ahead: 69 px) links them into one group.
TEST(GeometricClassifier, ACarsFewTracksLinkOverItsWidthInMetres) {
  World w;
  std::vector<World::Point> points;
  for (const World::Point& p : w.points) {
    if (p.kind != World::kLead) points.push_back(p);
  }
  for (const double x : {-0.75, 0.0, 0.75})
    points.push_back({{x, w.height - 0.35, 15.0}, World::kLead});
  w.points = points;
  for (const double span : {1.5, 0.0}) {
    GeometricClassifierOptions o = SparseOnly();
    o.cluster_radius_metric_m = span;
    GeometricClassifier c(w.camera, w.height, w.fps, {1280, 720}, o);
    std::mt19937 rng(23);
    std::vector<World::Kind> kinds;
    GeometricReport rep;
    FrameResult r;
    for (int t = 1; t <= 10; ++t) r = c.Classify(t, w.Vectors(t, &kinds, &rng), {}, {}, &rep);
    const Tally tally = Count(r, kinds);
    ASSERT_EQ(tally.n[World::kLead], 3);
    ASSERT_EQ(tally.moving[World::kLead], 3) << "span " << span;  // the ground bound finds them
    const int largest = LargestGroup(rep, r, kinds, World::kLead);
    std::printf("[ span %.1f ] lead car: %d of 3 tracks in one group\n", span, largest);
    EXPECT_EQ(largest, span > 0.0 ? 3 : 0);
  }
}

// A car keeping about our speed, 15 m ahead, seen by three tracks at each of its back corners
// (0.75-0.9 m either side of its centre, 0.35 and 0.6 m above the road) and none on the blank
// tailgate between: the two corners' nearest tracks are 1.5 m apart, 90 px in the image,
// beyond their link radius (1.5 m at the road's depth at their pixels, 69 px), so the mask's
// groups are the two corners. The bridge (cluster_bridge_factor 1.5: up to 103 px) joins them
// when the line between them is clear of static tracks and without texture: the hull then
// covers the tailgate. Not over texture (the same scene with textured frames), not past a
// static track between the two (a post 14 m ahead, in front of the car). The tracker's
// attention groups are the two corners in every case.
TEST(GeometricClassifier, ACarsBlankTailgateIsBridgedNotTexturedGroundOrAStaticTrack) {
  World base;
  std::vector<World::Point> points;
  for (const World::Point& p : base.points) {
    if (p.kind != World::kLead) points.push_back(p);
  }
  for (const double side : {-1.0, 1.0}) {
    points.push_back({{side * 0.9, base.height - 0.35, 15.0}, World::kLead});
    points.push_back({{side * 0.75, base.height - 0.35, 15.0}, World::kLead});
    points.push_back({{side * 0.9, base.height - 0.6, 15.0}, World::kLead});
  }
  cv::Mat flat(720, 1280, CV_8UC1, cv::Scalar(128)), textured(720, 1280, CV_8UC1);
  cv::randu(textured, 0, 256);
  enum Case { kFlat, kTextured, kPost, kOff };
  for (const Case test : {kFlat, kTextured, kPost, kOff}) {
    World w = base;
    w.points = points;
    // The post, 0.5 m high: behind the car until frame 8, in front of it (14.0 m ahead, 0.7 m
    // before the tailgate, between its rows of tracks in the image) at frame 10; in the other
    // cases far behind it, hidden.
    w.points.push_back({{0.0, w.height - 0.5, test == kPost ? 19.55 : 40.0}, World::kFar});
    GeometricClassifierOptions o;
    o.refine_masks = false;  // the hulls themselves, not the colour cut of them
    o.fill_holes = false;
    if (test == kOff) o.cluster_bridge_factor = 1.0;
    GeometricClassifier c(w.camera, w.height, w.fps, {1280, 720}, o);
    const cv::Mat& image = test == kTextured ? textured : flat;
    std::mt19937 rng(27);
    std::vector<World::Kind> kinds;
    GeometricReport rep;
    FrameResult r;
    for (int t = 1; t <= 10; ++t) {
      r = c.Classify(t, w.Vectors(t, &kinds, &rng), image, image, &rep);
    }
    const Tally tally = Count(r, kinds);
    ASSERT_EQ(tally.n[World::kLead], 6);
    ASSERT_EQ(tally.moving[World::kLead], 6) << "case " << test;  // the ground bound
    ASSERT_EQ(tally.n[World::kFar], test == kPost ? 1 : 0);
    ASSERT_EQ(tally.moving[World::kFar], 0);
    // The tailgate's centre, between the two rows of tracks.
    double y_low = 0.0, y_high = 1e9;
    for (size_t i = 0; i < kinds.size(); ++i) {
      if (kinds[i] != World::kLead) continue;
      y_low = std::max(y_low, r.vectors[i].p1.y());
      y_high = std::min(y_high, r.vectors[i].p1.y());
    }
    const cv::Point middle(640, cvRound(0.5 * (y_low + y_high)));
    const bool covered = r.mask.at<unsigned char>(middle) > 0;
    std::printf("[ case %d ] tailgate centre %s\n", test, covered ? "in the mask" : "not in it");
    EXPECT_EQ(covered, test == kFlat) << "case " << test;
    // Attention: the two corners, bridged or not.
    EXPECT_EQ(LargestGroup(rep, r, kinds, World::kLead), 3) << "case " << test;
  }
}

// A lone mover: a far pedestrian 30 m ahead, 4 m to the left, walking left at 1.5 m/s, seen by a
// single track (a sparse front end's density), 2.3 px per frame across the radial line, 66 px
// or more from any other mover. Its evidence saturates within a few frames, and with
// support_exempts_saturated it keeps its label; without, the support rule reports it static.
// A bad match that lasts two frames (a fresh track 6 px off its road neighbour's flow in frames
// 6 and 7, then lost: an occlusion edge) is still reported static: two frames of evidence do
// not saturate.
TEST(GeometricClassifier, SaturatedLoneMoverKeepsItsLabelALoneGlitchDoesNot) {
  const World w;
  constexpr std::int64_t kWalker = 1000000, kGlitch = 1000001;
  auto project = [&](const Eigen::Vector3d& X, int t) {
    Eigen::Vector3d c;
    Eigen::Matrix3d R;
    w.Pose(t, &c, &R);
    return Eigen::Vector2d((w.camera.K * (R * (X - c))).hnormalized());
  };
  auto walker = [&](int t) {
    return Eigen::Vector3d(-4.0 - 1.5 / w.fps * t, w.height - 1.0, 30.0);
  };
  for (const bool exempt : {true, false}) {
    GeometricClassifierOptions o = SparseOnly();
    o.support_exempts_saturated = exempt;
    GeometricClassifier c(w.camera, w.height, w.fps, {1280, 720}, o);
    std::mt19937 rng(31);
    std::normal_distribution<double> noise(0.0, 0.2);
    std::vector<World::Kind> kinds;
    std::int64_t glitch_id = -1;
    for (int t = 1; t <= 10; ++t) {
      std::vector<FlowVector> v = w.Vectors(t, &kinds, &rng);
      FlowVector f;
      f.track_id = kWalker;
      f.p0 = project(walker(t - 1), t - 1) + Eigen::Vector2d(noise(rng), noise(rng));
      f.p1 = project(walker(t), t) + Eigen::Vector2d(noise(rng), noise(rng));
      v.push_back(f);
      size_t glitch = v.size();
      if (t == 6 || t == 7) {  // a bad match beside a road track, 6 px across its radial line
        for (size_t i = 0; i + 1 < v.size(); ++i) {
          // At frame 6 the first road track well below the horizon on the left, away from every
          // mover; at frame 7 the same track.
          if (glitch_id < 0 && kinds[i] == World::kRoad && v[i].p0.y() > 500 && v[i].p0.y() < 560 &&
              v[i].p0.x() < 400) {
            glitch_id = v[i].track_id;
          }
          if (v[i].track_id == glitch_id) glitch = i;
        }
        ASSERT_LT(glitch, v.size() - 1) << "no road track for the glitch at frame " << t;
        FlowVector g = v[glitch];
        g.track_id = kGlitch;
        const Eigen::Vector2d radial = (g.p0 - Eigen::Vector2d(640, 380)).normalized();
        g.p1 += 6.0 * Eigen::Vector2d(-radial.y(), radial.x());
        v.insert(v.end() - 1, g);
        glitch = v.size() - 2;
      }
      GeometricReport rep;
      const FrameResult r = c.Classify(t, v, {}, {}, &rep);
      const VectorLabel walker_label = r.labels.back();
      // The glitch is a clear outlier: one frame's log-odds, 0.8 (z - 2.5) (FrameLogOdds), above
      // the hysteresis' on = 1.5, so that it is moving before the support rule. It is reported
      // static all the same: two frames do not saturate a fresh track's log-odds.
      if (t == 6 || t == 7) EXPECT_GT(rep.z[glitch], 2.5 + 1.5 / 0.8) << "frame " << t;
      if (t == 6 || t == 7) {
        EXPECT_NE(r.labels[glitch], VectorLabel::kMoving) << "frame " << t << " exempt " << exempt;
      }
      if (t == 10) {
        std::printf("[ exempt %d ] lone walker p_moving %.3f, label %s\n", exempt,
                    r.p_moving.back(), LabelName(walker_label));
        // Its evidence is clear either way; the support rule caps a dropped mover's at 0.5.
        EXPECT_GT(r.p_moving.back(), exempt ? 0.99 : 0.49);
        EXPECT_LE(r.p_moving.back(), exempt ? 1.0 : 0.5);
        EXPECT_EQ(walker_label, exempt ? VectorLabel::kMoving : VectorLabel::kStatic);
      }
    }
  }
}

// Frame 1, the first with flow: every track is new, and one frame's evidence takes a single
// track past the hysteresis only at z > 4.4. The lead car, slower than us by 5 %, is below its
// ground bound by a few sigmas per track (the crossing pedestrian, far off its radial lines, is
// moving on each track's own evidence). Tracks that agree with one another add their evidence
// (new_track_min_group): most of the lead car's tracks are moving from their first vector, and
// no road or parked-car track is. A lead car seen by two new tracks alone is left to each
// track's own evidence (fewer than new_track_min_group).
TEST(GeometricClassifier, NewTracksThatAgreeAreMovingFromTheirFirstVector) {
  const World w;
  struct Case {
    double lead, pedestrian, road, parked;
  };
  auto frame1 = [&](int group, size_t keep_leads) {
    GeometricClassifierOptions o = SparseOnly();
    o.new_track_min_group = group;
    GeometricClassifier c(w.camera, w.height, w.fps, {1280, 720}, o);
    std::mt19937 rng(9);
    std::vector<World::Kind> kinds;
    std::vector<FlowVector> v = w.Vectors(1, &kinds, &rng);
    std::vector<FlowVector> kept;
    std::vector<World::Kind> kept_kinds;
    size_t leads = 0;
    for (size_t i = 0; i < v.size(); ++i) {
      if (kinds[i] == World::kLead && ++leads > keep_leads) continue;
      kept.push_back(v[i]);
      kept_kinds.push_back(kinds[i]);
    }
    const FrameResult r = c.Classify(1, kept, {}, {});
    const Tally t = Count(r, kept_kinds);
    for (size_t i = 0; i < kept.size(); ++i) {
      if (r.labels[i] == VectorLabel::kMoving) {
        EXPECT_GE(r.p_moving[i], 1.0 / (1.0 + std::exp(-o.evidence.on)) - 1e-12);
      }
    }
    return Case{t.Fraction(World::kLead), t.Fraction(World::kPedestrian), t.Fraction(World::kRoad),
                t.Fraction(World::kParked)};
  };
  const Case off = frame1(0, 1000), on = frame1(3, 1000);
  std::printf(
      "[ frame 1  ] moving fraction lead %.2f -> %.2f, pedestrian %.2f -> %.2f, road %.3f "
      "-> %.3f, parked %.3f -> %.3f\n",
      off.lead, on.lead, off.pedestrian, on.pedestrian, off.road, on.road, off.parked, on.parked);
  EXPECT_LT(off.lead, 0.3);
  EXPECT_GT(on.lead, 0.8);
  EXPECT_GT(on.pedestrian, 0.9);
  EXPECT_LE(on.road, off.road);
  EXPECT_LE(on.parked, off.parked);
  EXPECT_LT(on.road, 0.02);
  EXPECT_LT(on.parked, 0.05);
  // Two lead-car tracks: each on its own evidence, with or without the rule.
  const Case two_off = frame1(0, 2), two_on = frame1(3, 2);
  EXPECT_EQ(two_on.lead, two_off.lead);
}

// Object size in metres where the road gives the depth. By the last frame the pedestrian
// (0.4 x 1.7 m = 0.7 m^2) is 5.6 m away and an object; the 0.25 m cube (0.06 m^2) is 3.6 m away,
// where its mask region with the discs (measured: a 101 x 104 px box, so at most 0.17 m^2 at
// that depth) is far above the 600 px of the pixel rule, which alone keeps it, and below 0.5 m^2.
TEST(GeometricClassifier, ObjectsNearTheCameraAreSizedInMetres) {
  World w(false, false, false, false, /*with_small=*/true);
  auto contains = [&](const FrameResult& r, const std::vector<World::Kind>& kinds,
                      World::Kind kind) {
    for (const DetectedObject& o : r.objects) {
      for (size_t i = 0; i < kinds.size(); ++i) {
        const cv::Point p(cvRound(r.vectors[i].p1.x()), cvRound(r.vectors[i].p1.y()));
        if (kinds[i] == kind && r.labels[i] == VectorLabel::kMoving && o.box.contains(p)) {
          return true;
        }
      }
    }
    return false;
  };
  std::vector<World::Kind> kinds;
  const FrameResult r = Simulate(w, SparseOnly(), 12, 8, &kinds);
  const Tally tally = Count(r, kinds);
  ASSERT_GT(tally.n[World::kSmall], 5);
  ASSERT_GT(tally.Fraction(World::kSmall), 0.8);  // its tracks are moving ...
  EXPECT_TRUE(contains(r, kinds, World::kPedestrian));
  EXPECT_FALSE(contains(r, kinds, World::kSmall));  // ... but it is no object
  GeometricClassifierOptions pixels_only = SparseOnly();
  pixels_only.min_object_area_m2 = 0.0;
  const FrameResult p = Simulate(w, pixels_only, 12, 8, &kinds);
  EXPECT_TRUE(contains(p, kinds, World::kSmall));
  EXPECT_TRUE(contains(p, kinds, World::kPedestrian));
  // Beyond object_metric_max_distance_m the pixel rule decides: at 3 m the cube, 3.6 m away, is
  // an object again.
  GeometricClassifierOptions nearer = SparseOnly();
  nearer.object_metric_max_distance_m = 3.0;
  const FrameResult q = Simulate(w, nearer, 12, 8, &kinds);
  EXPECT_TRUE(contains(q, kinds, World::kSmall));
}

// mask_objects_only: the 0.25 m cube's region (no object: below 0.5 m^2) leaves the published
// mask, the pedestrian's stays, and every foreground pixel is in an object's box; without the
// option the cube's region is in the mask. Labels and objects are the same either way.
TEST(GeometricClassifier, PublishedMaskHoldsOnlyItsObjects) {
  World w(false, false, false, false, /*with_small=*/true);
  std::vector<World::Kind> kinds;
  GeometricClassifierOptions all = SparseOnly();
  all.mask_objects_only = false;
  const FrameResult only = Simulate(w, SparseOnly(), 12, 8, &kinds);
  const FrameResult full = Simulate(w, all, 12, 8, &kinds);
  // Mask pixels at the ends of a kind's moving tracks.
  auto at = [&](const FrameResult& r, World::Kind kind) {
    int n = 0;
    for (size_t i = 0; i < kinds.size(); ++i) {
      if (kinds[i] != kind || r.labels[i] != VectorLabel::kMoving) continue;
      n += r.mask.at<unsigned char>(cvRound(r.vectors[i].p1.y()), cvRound(r.vectors[i].p1.x())) > 0;
    }
    return n;
  };
  ASSERT_EQ(only.labels, full.labels);
  ASSERT_EQ(only.objects.size(), full.objects.size());
  for (size_t k = 0; k < only.objects.size(); ++k) {
    EXPECT_EQ(only.objects[k].box, full.objects[k].box);
    EXPECT_EQ(only.objects[k].id, full.objects[k].id);
  }
  EXPECT_GT(at(full, World::kSmall), 5);
  EXPECT_EQ(at(only, World::kSmall), 0);
  EXPECT_GT(at(only, World::kPedestrian), 5);
  EXPECT_EQ(at(only, World::kPedestrian), at(full, World::kPedestrian));
  cv::Mat outside = only.mask.clone();
  for (const DetectedObject& o : only.objects) outside(o.box).setTo(0);
  EXPECT_EQ(cv::countNonZero(outside), 0);
  EXPECT_GT(cv::countNonZero(full.mask), cv::countNonZero(only.mask));
  EXPECT_EQ(cv::countNonZero(full.mask & ~only.mask),
            cv::countNonZero(full.mask) - cv::countNonZero(only.mask));
}

// Size hysteresis (object_keep_area_fraction): the pedestrian's region shrinks when the
// tracks on its upper half are lost (frames 9-10; at 10 km/h, so that it hardly grows as we
// approach). Below the size a new object needs but above half of it, it stays an object, with
// its id, while it overlaps its box of the frame before; without the hysteresis it drops out;
// the same small region is no object for a classifier that did not see it before. The
// threshold is set between the two measured region sizes.
TEST(GeometricClassifier, ShrinkingObjectsKeepTheirIdNewSmallOnesAreDropped) {
  World w;
  w.speed_kmh = 10.0;
  double cut_y = 1e9;  // image row: from frame 9 the pedestrian's tracks above it are lost
  struct Frame {
    FrameResult r;
    std::vector<World::Kind> kinds;  // of r.vectors
  };
  auto run = [&](const GeometricClassifierOptions& o, int first, std::vector<Frame>* out) {
    GeometricClassifier c(w.camera, w.height, w.fps, {1280, 720}, o);
    std::mt19937 rng(3);
    std::vector<World::Kind> kinds;
    out->clear();
    for (int t = 1; t <= 10; ++t) {
      std::vector<FlowVector> v = w.Vectors(t, &kinds, &rng);
      if (t < first) continue;
      Frame f;
      std::vector<FlowVector> kept;
      for (size_t i = 0; i < v.size(); ++i) {
        if (t >= 9 && kinds[i] == World::kPedestrian && v[i].p1.y() < cut_y) continue;
        kept.push_back(v[i]);
        f.kinds.push_back(kinds[i]);
      }
      f.r = c.Classify(t, kept, {}, {});
      out->push_back(std::move(f));
    }
  };
  // The pedestrian's object (the one whose box holds most of its tracks' ends): its id and the
  // area of the mask in its box; 0 without one.
  auto pedestrian = [](const Frame& f, int* id) {
    int best = 0, area = 0;
    for (const DetectedObject& o : f.r.objects) {
      int in = 0;
      for (size_t i = 0; i < f.kinds.size(); ++i) {
        const cv::Point p(cvRound(f.r.vectors[i].p1.x()), cvRound(f.r.vectors[i].p1.y()));
        in += f.kinds[i] == World::kPedestrian && o.box.contains(p);
      }
      if (in <= best) continue;
      best = in;
      *id = o.id;
      area = cv::countNonZero(f.r.mask(o.box));
    }
    return area;
  };
  GeometricClassifierOptions o = SparseOnly();
  o.min_object_area_m2 = 0.0;  // the pixel rule only
  o.min_object_area_px = 0;
  std::vector<Frame> r;
  run(o, 1, &r);
  int id = -1;
  ASSERT_GT(pedestrian(r[7], &id), 0);
  for (const DetectedObject& b : r[7].r.objects) {
    if (b.id == id) cut_y = b.box.y + 0.5 * b.box.height;
  }
  run(o, 1, &r);
  const int full = pedestrian(r[7], &id), half = pedestrian(r[9], &id);
  std::printf("[ pedestrian ] region %d px in frame 8, %d px in frame 10\n", full, half);
  ASSERT_GT(full, 0);
  ASSERT_GT(half, 0.6 * 0.5 * full);  // a threshold between them leaves room both ways
  ASSERT_LT(half, 0.8 * full);
  o.min_object_area_px = (full + half) / 2;
  o.object_keep_area_fraction = 0.5;
  run(o, 1, &r);
  int id8 = -1, id10 = -2;
  EXPECT_GT(pedestrian(r[7], &id8), 0);
  EXPECT_GT(pedestrian(r[9], &id10), 0);
  EXPECT_EQ(id8, id10);
  o.object_keep_area_fraction = 1.0;
  run(o, 1, &r);
  EXPECT_GT(pedestrian(r[7], &id8), 0);
  EXPECT_EQ(pedestrian(r[9], &id10), 0);
  o.object_keep_area_fraction = 0.5;
  run(o, 9, &r);  // a classifier that starts at frame 9 sees the small region only
  EXPECT_EQ(pedestrian(r.back(), &id10), 0);
}

// Each bad value is rejected by Check() with a message that names the field.
TEST(GeometricClassifier, RejectsBadMaskOptions) {
  using O = GeometricClassifierOptions;
  const struct {
    const char* field;
    std::function<void(O*)> set;
  } cases[] = {
      {"mask_radius_flow_fraction", [](O* o) { o->mask_radius_flow_fraction = -0.5; }},
      {"mask_radius_flow_fraction", [](O* o) { o->mask_radius_flow_fraction = std::nan(""); }},
      {"mask_max_radius_px", [](O* o) { o->mask_max_radius_px = -1; }},
      {"dense_grow_seed_min_z", [](O* o) { o->dense_grow_seed_min_z = -1.0; }},
      {"dense_support_flow_fraction", [](O* o) { o->dense_support_flow_fraction = -1.0; }},
      {"dense_support_flow_fraction",
       [](O* o) { o->dense_support_flow_fraction = std::numeric_limits<double>::infinity(); }},
      {"dense_support_max_px", [](O* o) { o->dense_support_max_px = -1; }},
      {"min_object_area_m2", [](O* o) { o->min_object_area_m2 = -1.0; }},
      {"object_metric_max_distance_m", [](O* o) { o->object_metric_max_distance_m = 0.0; }},
      {"min_object_moving_vectors", [](O* o) { o->min_object_moving_vectors = -1; }},
      {"object_keep_area_fraction", [](O* o) { o->object_keep_area_fraction = 0.0; }},
      {"object_keep_area_fraction", [](O* o) { o->object_keep_area_fraction = 1.5; }},
      {"max_foe_sigma_px", [](O* o) { o->max_foe_sigma_px = 0.0; }},
      {"cluster_radius_px", [](O* o) { o->cluster_radius_px = 0.0; }},
      {"cluster_radius_flow_fraction", [](O* o) { o->cluster_radius_flow_fraction = -1.0; }},
      {"cluster_max_radius_px", [](O* o) { o->cluster_max_radius_px = -1.0; }},
      {"cluster_expansion_min_flow_px", [](O* o) { o->cluster_expansion_min_flow_px = -1.0; }},
      {"cluster_expansion_min_flow_px",
       [](O* o) { o->cluster_expansion_min_flow_px = std::nan(""); }},
      {"carry_min_flow_rad", [](O* o) { o->carry_min_flow_rad = -0.001; }},
      {"carry_min_flow_rad",
       [](O* o) { o->carry_min_flow_rad = std::numeric_limits<double>::infinity(); }},
      {"carry_min_tracks", [](O* o) { o->carry_min_tracks = 1; }},
      {"carry_max_scale", [](O* o) { o->carry_max_scale = 1.0; }},
      {"carry_max_scale",
       [](O* o) { o->carry_max_scale = std::numeric_limits<double>::infinity(); }},
      {"carry_still_max_rotation_deg", [](O* o) { o->carry_still_max_rotation_deg = -0.1; }},
      {"carry_veto_radius_px", [](O* o) { o->carry_veto_radius_px = -1.0; }},
      {"carry_veto_radius_px", [](O* o) { o->carry_veto_radius_px = std::nan(""); }},
      {"cluster_bridge_factor", [](O* o) { o->cluster_bridge_factor = 0.5; }},
      {"cluster_bridge_factor",
       [](O* o) { o->cluster_bridge_factor = std::numeric_limits<double>::infinity(); }},
      {"cluster_bridge_clear_px", [](O* o) { o->cluster_bridge_clear_px = -1.0; }},
      {"cluster_bridge_flat_fraction", [](O* o) { o->cluster_bridge_flat_fraction = 1.5; }},
      {"cluster_bridge_flat_fraction",
       [](O* o) { o->cluster_bridge_flat_fraction = std::nan(""); }},
      {"support_radius_px", [](O* o) { o->support_radius_px = 0.0; }},
      {"new_track_min_group", [](O* o) { o->new_track_min_group = -1; }},
      {"new_track_min_log_odds", [](O* o) { o->new_track_min_log_odds = std::nan(""); }},
      {"new_track_min_sum",
       [](O* o) { o->new_track_min_sum = std::numeric_limits<double>::infinity(); }},
      {"still_min_frames", [](O* o) { o->still_min_frames = -1; }},
      {"track_jump_sigmas", [](O* o) { o->track_jump_sigmas = -1.0; }},
      {"track_jump_rel", [](O* o) { o->track_jump_rel = std::nan(""); }},
      {"still_max_displacement_px", [](O* o) { o->still_max_displacement_px = 0.0; }},
      {"threshold_px", [](O* o) { o->unobservable_homography.threshold_px = -1.0; }},
  };
  for (const auto& c : cases) {
    O o;
    c.set(&o);
    try {
      o.Check();
      ADD_FAILURE() << "accepted a bad " << c.field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.field), std::string::npos)
          << c.field << ": " << e.what();
    }
  }
}

TEST(GeometricClassifier, StoppedVehicleUsesStaticCameraLogic) {
  World w;
  w.speed_kmh = 0.0;
  std::vector<World::Kind> kinds;
  const FrameResult r = Simulate(w, SparseOnly(), 3, 4, &kinds);
  EXPECT_TRUE(r.stationary);
  EXPECT_FALSE(r.foe.has_value());
  ASSERT_TRUE(r.speed_kmh.has_value());
  EXPECT_NEAR(*r.speed_kmh, 0.0, 1e-9);
  const Tally tally = Count(r, kinds);
  EXPECT_GT(tally.Fraction(World::kPedestrian), 0.9);
  EXPECT_LT(tally.Fraction(World::kRoad), 0.02);
}

// When the FOE's covariance says the translation is not determined (a panning, hand-held
// camera: see EgoMotion.PanReportsItsPureRotationFit), the frame falls back on the residual of
// the dominant plane's homography with the static-camera logic. Forced here on the straight road
// (max_foe_sigma_px tiny) so that the truth is exact: the road is the dominant plane and stays
// static; the crossing pedestrian (6-7 px/frame off it) moves; no FOE, and no speed rather than a
// zero one. What stands off the plane reads as moving in this fallback (the parked car too).
TEST(GeometricClassifier, UnobservableTranslationFallsBackOnTheBackgroundHomography) {
  World w;
  GeometricClassifierOptions o = SparseOnly();
  o.max_foe_sigma_px = 1e-9;
  std::vector<World::Kind> kinds;
  const FrameResult r = Simulate(w, o, 7, 5, &kinds);
  EXPECT_NE(r.note.find("translation not observable"), std::string::npos) << r.note;
  EXPECT_FALSE(r.foe.has_value());
  EXPECT_FALSE(r.stationary);
  EXPECT_FALSE(r.speed_kmh.has_value());
  const Tally tally = Count(r, kinds);
  ASSERT_GT(tally.n[World::kRoad], 300);
  EXPECT_LT(tally.Fraction(World::kRoad), 0.02);
  EXPECT_GT(tally.Fraction(World::kPedestrian), 0.9);
  // The default threshold leaves this well-determined forward motion alone.
  const FrameResult normal = Simulate(w, SparseOnly(), 7, 5, &kinds);
  EXPECT_TRUE(normal.foe.has_value()) << normal.note;
}

TEST(GeometricClassifier, ReversingIsContracting) {
  World w;
  w.speed_kmh = -8.0;
  // No pedestrian here: one crossing toward the FOE while we back up slowly moves the way the
  // contraction does and biases the ego-motion (measured: 30 px FOE error at 8 km/h; see README
  // "Known weaknesses").
  std::vector<World::Point> keep;
  for (const auto& p : w.points) {
    if (p.kind != World::kPedestrian) keep.push_back(p);
  }
  w.points = keep;
  std::vector<World::Kind> kinds;
  const FrameResult r = Simulate(w, SparseOnly(), 5, 5, &kinds);
  ASSERT_TRUE(r.foe.has_value()) << r.note;
  EXPECT_TRUE(r.contracting);
  ASSERT_TRUE(r.speed_kmh.has_value());
  EXPECT_NEAR(*r.speed_kmh, 8.0, 0.1 * 8.0);  // speed is a magnitude
  EXPECT_LT(Count(r, kinds).Fraction(World::kRoad), 0.03);
}

TEST(GeometricClassifier, KnownSpeedEstimatesCameraHeight) {
  World w;
  GeometricClassifierOptions o = SparseOnly();
  o.known_speed_kmh = w.speed_kmh;
  std::vector<World::Kind> kinds;
  const FrameResult r = Simulate(w, o, 6, 5, &kinds, /*height_known=*/false);
  ASSERT_TRUE(r.estimated_camera_height_m.has_value());
  EXPECT_NEAR(*r.estimated_camera_height_m, w.height, 0.03 * w.height);
}

TEST(GeometricClassifier, NoVectorsIsDegenerateNotACrash) {
  const World w;
  GeometricClassifier c(w.camera, w.height, w.fps, {1280, 720}, SparseOnly());
  const FrameResult r = c.Classify(1, {}, {}, {});
  EXPECT_FALSE(r.foe.has_value());
  EXPECT_FALSE(r.speed_kmh.has_value());
  EXPECT_FALSE(r.note.empty());
  EXPECT_EQ(cv::countNonZero(r.mask), 0);
}

}  // namespace
}  // namespace foeground
