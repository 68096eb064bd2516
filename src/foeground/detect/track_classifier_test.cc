#include "foeground/detect/track_classifier.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include <gtest/gtest.h>

#include "foeground/eval/metrics.h"
#include "foeground/synth/render.h"
#include "foeground/synth/synth.h"

namespace foeground {
namespace {

// ---------------------------------------------------------------------------------------------
// Synthetic tracks with exact truth: the 3D world of a synth scenario (road, static boxes,
// moving objects), seen by its camera, tracked by an ideal "front end" that seeds points where
// rays hit a surface, follows each surface point through the scenario's exact motion, loses it
// when it leaves the image or is occluded (ray cast), and otherwise reports it with Gaussian
// pixel noise, random dropouts (a missing frame within a track) and random track deaths.
// The image is cut into 16 x 9 cells (60 x 60 px at 960 x 540) and each frame tops every cell up
// to `tracks_per_cell` live tracks, as a grid-based tracker does.
struct SyntheticTracks {
  Camera camera;
  double height_m = 1.5, fps = 20.0;
  cv::Size size;
  std::vector<TrackFrame> frames;
  std::unordered_map<std::int64_t, bool> on_moving_object;  // truth per track
};

struct TrackSpec {
  std::int64_t id = 0;
  bool moving = false;
  Eigen::Vector3d point;  // world (static) or box-local (moving)
  int moving_box = -1;    // index into Scene::MovingBoxes(t)
  bool alive = true;
};

Eigen::Matrix3d Yaw(double yaw) {
  Eigen::Matrix3d R;
  R << std::cos(yaw), -std::sin(yaw), 0, std::sin(yaw), std::cos(yaw), 0, 0, 0, 1;
  return R;
}

SyntheticTracks MakeSyntheticTracks(const std::string& scenario, int num_frames,
                                    double noise_px = 0.2, double dropout = 0.05,
                                    double death = 0.02, std::uint64_t seed = 3,
                                    int tracks_per_cell = 6) {
  synth::SynthOptions so;
  so.scenario = scenario;
  so.frames = num_frames;
  so.seed = seed;
  const synth::SynthSequence seq(so);
  SyntheticTracks out;
  out.camera = seq.camera();
  out.height_m = seq.scene().camera_height_m;
  out.fps = so.fps;
  out.size = cv::Size(so.width, so.height);
  const int w = so.width, h = so.height;
  const size_t num_static = seq.scene().static_boxes.size();
  std::mt19937 rng(static_cast<unsigned>(seed));
  std::normal_distribution<double> noise(0.0, noise_px);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<TrackSpec> tracks;
  std::int64_t next_id = 100;  // ids need not start at 0
  constexpr int kCellsX = 16, kCellsY = 9;

  for (int f = 0; f < num_frames; ++f) {
    const synth::FrameRenderer renderer = seq.Renderer(f);
    const synth::Pose pose = renderer.pose();
    const std::vector<synth::Box> moving = seq.scene().MovingBoxes(seq.Time(f));
    TrackFrame frame;
    frame.frame = f;
    std::vector<int> per_cell(kCellsX * kCellsY, 0);
    auto cell_of = [&](const Eigen::Vector2d& p) {
      const int cx = std::min(kCellsX - 1, static_cast<int>(p.x() * kCellsX / w));
      const int cy = std::min(kCellsY - 1, static_cast<int>(p.y() * kCellsY / h));
      return cy * kCellsX + cx;
    };
    for (TrackSpec& t : tracks) {
      if (!t.alive) continue;
      if (u(rng) < death) {
        t.alive = false;
        continue;
      }
      Eigen::Vector3d X = t.point;
      if (t.moving) {
        const synth::Box& b = moving[t.moving_box];
        X = b.center + Yaw(b.yaw) * t.point;
      }
      const Eigen::Vector3d Xc = pose.ToCamera(X);
      if (Xc.z() < 0.5) {
        t.alive = false;
        continue;
      }
      const Eigen::Vector2d p = out.camera.Project(Xc);
      if (p.x() < 2 || p.y() < 2 || p.x() > w - 3 || p.y() > h - 3) {
        t.alive = false;
        continue;
      }
      const synth::RayHit hit = renderer.Cast(p);
      if (hit.kind == synth::HitKind::kSky || hit.t < Xc.z() - 0.02 * Xc.z() - 0.01) {
        t.alive = false;  // occluded: a real tracker loses it too
        continue;
      }
      ++per_cell[cell_of(p)];
      if (u(rng) < dropout) continue;  // missed this frame, found again later
      frame.points.push_back({t.id, p + Eigen::Vector2d(noise(rng), noise(rng))});
    }
    // Top up the grid cells, as a tracker does.
    for (int c = 0; c < kCellsX * kCellsY; ++c) {
      for (int attempt = 0; per_cell[c] < tracks_per_cell && attempt < tracks_per_cell; ++attempt) {
        const Eigen::Vector2d p(((c % kCellsX) + u(rng)) * w / kCellsX,
                                ((c / kCellsX) + u(rng)) * h / kCellsY);
        if (p.x() < 2 || p.y() < 2 || p.x() > w - 3 || p.y() > h - 3) continue;
        const synth::RayHit hit = renderer.Cast(p);
        if (hit.kind == synth::HitKind::kSky) continue;
        TrackSpec t;
        t.id = next_id++;
        t.moving = hit.object_id >= 0;
        t.point = hit.point;
        if (t.moving) {
          t.moving_box = hit.box - static_cast<int>(num_static);
          const synth::Box& b = moving.at(t.moving_box);
          t.point = Yaw(b.yaw).transpose() * (hit.point - b.center);
        }
        out.on_moving_object[t.id] = t.moving;
        tracks.push_back(t);
        ++per_cell[c];
        frame.points.push_back({t.id, p + Eigen::Vector2d(noise(rng), noise(rng))});
      }
    }
    out.frames.push_back(std::move(frame));
  }
  return out;
}

// Moving-vector confusion counts, with the CDnet metrics of eval/ (NaN where a denominator is
// 0, which fails every comparison below: a scenario must have movers and detections).
struct Score : eval::ConfusionCounts {
  double Precision() const { return eval::ComputeCdnetMetrics(*this).precision; }
  double Recall() const { return eval::ComputeCdnetMetrics(*this).recall; }
  double F() const { return eval::ComputeCdnetMetrics(*this).f_measure; }
  int Moving() const { return static_cast<int>(tp + fn); }
  int Static() const { return static_cast<int>(fp + tn); }
};

// Moving-vector F-measure: truth = the track is on a moving object; predicted = label moving.
Score ScoreResults(const std::vector<FrameResult>& results, const SyntheticTracks& data) {
  Score s;
  for (const FrameResult& r : results) {
    for (size_t i = 0; i < r.vectors.size(); ++i) {
      const bool truth = data.on_moving_object.at(r.vectors[i].track_id);
      const bool pred = r.labels[i] == VectorLabel::kMoving;
      s.tp += truth && pred;
      s.fp += !truth && pred;
      s.fn += truth && !pred;
      s.tn += !truth && !pred;
    }
  }
  return s;
}

// Label changes along tracks (static <-> moving), the flicker the offline pass removes.
int CountFlicker(const std::vector<FrameResult>& results) {
  std::unordered_map<std::int64_t, VectorLabel> last;
  int changes = 0;
  for (const FrameResult& r : results) {
    for (size_t i = 0; i < r.vectors.size(); ++i) {
      if (r.labels[i] == VectorLabel::kOutlier) continue;
      const auto it = last.find(r.vectors[i].track_id);
      if (it != last.end() && it->second != r.labels[i]) ++changes;
      last[r.vectors[i].track_id] = r.labels[i];
    }
  }
  return changes;
}

std::vector<FrameResult> Classify(const SyntheticTracks& data, DetectionMode mode, bool offline) {
  TrackClassifierOptions o;
  o.mode = mode;
  o.offline = offline;
  return ClassifyTrackSequence(data.camera, data.height_m, data.fps, data.size, o, data.frames);
}

// ---------------------------------------------------------------------------------------------

Camera TestCamera() {
  Camera c;
  c.width = 960;
  c.height = 540;
  c.K << 768, 0, 479.5, 0, 768, 269.5, 0, 0, 1;
  return c;
}

TEST(TrackClassifier, BuildsVectorsFromThePreviousFrameOnly) {
  TrackClassifierOptions o;
  TrackClassifier tc(TestCamera(), 1.5, 20.0, {960, 540}, o);
  const FrameResult r0 = tc.AddFrame(0, {{1, {100, 300}}, {2, {200, 300}}});
  EXPECT_TRUE(r0.vectors.empty());
  EXPECT_EQ(r0.note, "first frame: no flow");
  // Track 2 is missing at frame 1 (a dropout); track 3 starts.
  const FrameResult r1 = tc.AddFrame(1, {{3, {300, 300}}, {1, {101, 301}}});
  ASSERT_EQ(r1.vectors.size(), 1u);
  EXPECT_EQ(r1.frame_index, 1);
  EXPECT_EQ(r1.vectors[0].track_id, 1);
  EXPECT_EQ(r1.vectors[0].p0, Eigen::Vector2d(100, 300));
  EXPECT_EQ(r1.vectors[0].p1, Eigen::Vector2d(101, 301));
  EXPECT_EQ(r1.labels.size(), 1u);
  EXPECT_EQ(r1.p_moving.size(), 1u);
  // Track 2 is back: no vector across the gap (frame 0 -> 2), only from frame 1.
  const FrameResult r2 = tc.AddFrame(2, {{2, {205, 305}}, {1, {102, 302}}, {3, {301, 301}}});
  ASSERT_EQ(r2.vectors.size(), 2u);
  EXPECT_EQ(r2.vectors[0].track_id, 1);  // order of the frame's points
  EXPECT_EQ(r2.vectors[1].track_id, 3);
  EXPECT_EQ(r2.vectors[1].p0, Eigen::Vector2d(300, 300));
  // A skipped frame number: nothing is consecutive, so no vectors at all.
  const FrameResult r4 = tc.AddFrame(4, {{1, {104, 304}}, {3, {303, 303}}});
  EXPECT_TRUE(r4.vectors.empty());
  EXPECT_EQ(r4.frame_index, 4);
  const FrameResult r5 = tc.AddFrame(5, {{1, {105, 305}}});
  ASSERT_EQ(r5.vectors.size(), 1u);
  EXPECT_EQ(r5.vectors[0].p0, Eigen::Vector2d(104, 304));
}

TEST(TrackClassifier, RejectsBadInput) {
  TrackClassifierOptions o;
  TrackClassifier tc(TestCamera(), 1.5, 20.0, {960, 540}, o);
  EXPECT_THROW(tc.AddFrame(0, {{1, {1, 1}}, {1, {2, 2}}}), std::invalid_argument);
  tc.AddFrame(3, {{1, {1, 1}}});
  EXPECT_THROW(tc.AddFrame(3, {{1, {1, 1}}}), std::invalid_argument);
  EXPECT_THROW(tc.AddFrame(2, {{1, {1, 1}}}), std::invalid_argument);
  EXPECT_THROW(tc.AddFrame(4, {{1, {NAN, 1}}}), std::invalid_argument);
  EXPECT_THROW(TrackClassifier(TestCamera(), 1.5, 20.0, {0, 540}, o), std::invalid_argument);
  o.geometric.flow_noise_px = 0.0;
  EXPECT_THROW(TrackClassifier(TestCamera(), 1.5, 20.0, {960, 540}, o), std::invalid_argument);
}

// One classifier, two front doors: what TrackClassifier returns is what the classifier
// returns for the same vectors, bit for bit, in both modes.
TEST(TrackClassifier, IsExactlyTheClassifierOnTheSameVectors) {
  const SyntheticTracks data = MakeSyntheticTracks("straight", 12);
  for (DetectionMode mode : {DetectionMode::kGeometric, DetectionMode::kPaper}) {
    TrackClassifierOptions o;
    o.mode = mode;
    const std::vector<FrameResult> ours =
        ClassifyTrackSequence(data.camera, data.height_m, data.fps, data.size, o, data.frames);
    GeometricClassifierOptions g = o.geometric;
    g.dense = false;
    GeometricClassifier geometric(data.camera, data.height_m, data.fps, data.size, g);
    const PaperClassifier paper(data.camera, data.height_m, data.fps, data.size, o.paper);
    int compared = 0;
    for (size_t k = 1; k < ours.size(); ++k) {
      const FrameResult direct =
          mode == DetectionMode::kPaper
              ? paper.Classify(ours[k].vectors)
              : geometric.Classify(ours[k].frame_index, ours[k].vectors, cv::Mat(), cv::Mat());
      ASSERT_EQ(direct.labels.size(), ours[k].labels.size());
      for (size_t i = 0; i < direct.labels.size(); ++i) {
        EXPECT_EQ(direct.labels[i], ours[k].labels[i]);
        EXPECT_EQ(direct.p_moving[i], ours[k].p_moving[i]);
        ++compared;
      }
      EXPECT_EQ(direct.foe.has_value(), ours[k].foe.has_value());
    }
    EXPECT_GT(compared, 3000);
  }
}

TEST(TrackClassifier, SingleFramePairOfCorrespondences) {
  const SyntheticTracks data = MakeSyntheticTracks("lead-vehicle", 2, 0.2, 0.0, 0.0);
  std::vector<Eigen::Vector2d> p0, p1;
  std::vector<bool> truth;
  std::unordered_map<std::int64_t, Eigen::Vector2d> first;
  for (const TrackObservation& o : data.frames[0].points) first[o.track_id] = o.p;
  for (const TrackObservation& o : data.frames[1].points) {
    if (!first.count(o.track_id)) continue;
    p0.push_back(first[o.track_id]);
    p1.push_back(o.p);
    truth.push_back(data.on_moving_object.at(o.track_id));
  }
  for (DetectionMode mode : {DetectionMode::kGeometric, DetectionMode::kPaper}) {
    TrackClassifierOptions o;
    o.mode = mode;
    const FrameResult r =
        ClassifyCorrespondences(data.camera, data.height_m, data.fps, data.size, o, p0, p1);
    ASSERT_EQ(r.labels.size(), p0.size());
    ASSERT_TRUE(r.foe.has_value()) << r.note;
    int static_right = 0, statics = 0;
    for (size_t i = 0; i < truth.size(); ++i) {
      if (truth[i]) continue;
      ++statics;
      static_right += r.labels[i] != VectorLabel::kMoving;
      EXPECT_GE(r.p_moving[i], 0.0);
      EXPECT_LE(r.p_moving[i], 1.0);
    }
    // One pair has no temporal evidence, but the bulk of the static world is recognised (paper
    // mode flags static structure nearer than the road: measured 0.88 here).
    std::printf("[ one pair ] %-9s static recognised %d / %d\n", DetectionModeName(mode),
                static_right, statics);
    EXPECT_GT(static_right, (mode == DetectionMode::kPaper ? 0.83 : 0.95) * statics)
        << DetectionModeName(mode);
  }
  TrackClassifierOptions o;
  EXPECT_THROW(ClassifyCorrespondences(data.camera, data.height_m, data.fps, data.size, o, p0,
                                       std::vector<Eigen::Vector2d>(1)),
               std::invalid_argument);
}

// Moving-vector F-measure on synthetic tracks (0.2 px noise, 5 % dropouts, 2 % track deaths per
// frame), 60 frames at 20 fps, per scenario and mode, pooled over five scene seeds: the seed
// places the objects and the clutter, and one scene alone is a noisy sample (geometric causal F
// on crossing spans 0.898-0.986 over these five seeds, on straight 0.858-0.960). The thresholds
// are the measured pooled values (see the printed lines) minus a margin, not targets: the
// data are deterministic (fixed seeds); the margin covers floating-point differences between
// platforms.
struct Expectation {
  const char* scenario;
  double min_f_geometric;
  double min_f_paper;
  double min_f_offline;
};

constexpr std::uint64_t kSceneSeeds[] = {3, 4, 5, 6, 7};

class TrackClassifierScenario : public ::testing::TestWithParam<Expectation> {};

TEST_P(TrackClassifierScenario, MovingVectorFMeasure) {
  const Expectation e = GetParam();
  Score geometric, paper, offline;
  for (const std::uint64_t seed : kSceneSeeds) {
    const SyntheticTracks data = MakeSyntheticTracks(e.scenario, 60, 0.2, 0.05, 0.02, seed);
    const Score g = ScoreResults(Classify(data, DetectionMode::kGeometric, false), data);
    const Score p = ScoreResults(Classify(data, DetectionMode::kPaper, false), data);
    const Score o = ScoreResults(Classify(data, DetectionMode::kGeometric, true), data);
    std::printf(
        "[ seed %d   ] %-13s moving=%5d | geometric P=%.3f R=%.3f F=%.3f | offline F=%.3f\n",
        static_cast<int>(seed), e.scenario, g.Moving(), g.Precision(), g.Recall(), g.F(), o.F());
    geometric += g;
    paper += p;
    offline += o;
  }
  std::printf(
      "[ scenario ] %-13s moving=%5d static=%6d | geometric P=%.3f R=%.3f F=%.3f | "
      "offline F=%.3f | paper P=%.3f R=%.3f F=%.3f\n",
      e.scenario, geometric.Moving(), geometric.Static(), geometric.Precision(), geometric.Recall(),
      geometric.F(), offline.F(), paper.Precision(), paper.Recall(), paper.F());
  ASSERT_GT(geometric.Moving(), 500) << "too few moving vectors to measure";
  EXPECT_GE(geometric.F(), e.min_f_geometric);
  EXPECT_GE(paper.F(), e.min_f_paper);
  // Geometric mode's errors are mostly misses, not false alarms. The false ones (measured at
  // most 0.29 % of the static vectors, on lead-vehicle) are background within the columns of a
  // car that keeps our speed, whose flow the object extent cannot tell from the car's.
  EXPECT_LE(geometric.fp, 0.004 * (geometric.fp + geometric.tn));
  // Whole tracks help geometric mode everywhere it detects anything.
  EXPECT_GE(offline.F(), geometric.F() - 0.02);
  EXPECT_GE(offline.F(), e.min_f_offline);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, TrackClassifierScenario,
                         // Measured, pooled over the five seeds (geometric causal / offline /
                         // paper; session 18): straight 0.918 / 0.945 / 0.025, lead-vehicle
                         // 0.952 / 0.961 / 0.105, crossing 0.955 / 0.971 / 0.031, oncoming
                         // 0.870 / 0.916 / 0.216 (session 13: 0.922 / 0.946, 0.953 / 0.962,
                         // 0.955 / 0.971, 0.874 / 0.918; session 12, before the metric link
                         // span: 0.910 / 0.940, 0.938 / 0.956, 0.955 / 0.971, 0.870 / 0.916).
                         // Seed 3 alone (the only scene before session 8): 0.879, 0.936, 0.952,
                         // 0.876 (session 3: 0.519, 0.692, 0.912, 0.859; since then track sums
                         // survive dropouts, the object extent joins the tops of cars ahead to
                         // their bodies, also where they are too close to the FOE for the
                         // direction test, and a lone mover with saturated evidence keeps its
                         // label: crossing's far pedestrian and cyclist). Oncoming cars are
                         // caught by the object-depth test, whose bound is as tight as the road
                         // track closest below the car's foot: far out, a car's 1-2 tracks flow
                         // 0.5-3 px per frame and the bound is loose by the gap to that track
                         // (most of oncoming's misses, and straight's oncoming car); straight's
                         // other misses are the car ahead in its first ten frames. Paper mode
                         // flags much of the nearer static structure, hence its low precision.
                         ::testing::Values(Expectation{"straight", 0.89, 0.015, 0.92},
                                           Expectation{"lead-vehicle", 0.92, 0.08, 0.94},
                                           Expectation{"crossing", 0.93, 0.015, 0.95},
                                           Expectation{"oncoming", 0.85, 0.18, 0.9}),
                         [](const auto& info) {
                           std::string n = info.param.scenario;
                           for (char& c : n) c = c == '-' ? '_' : c;
                           return n;
                         });

// Track density. Far oncoming cars are found by the object-depth test only, whose bound is as
// tight as the road track nearest below the car's foot: the denser the tracks near the horizon,
// the nearer that track. At the scenario tests' 6 tracks per 60 x 60 px cell (864 per frame,
// one per 600 px^2) oncoming reaches 0.874 causally; from 8 per cell (1152 per frame, one per
// 450 px^2) every scenario is above 0.9 (measured, pooled over the five seeds, causal:
// 8 per cell 0.941 / 0.935 / 0.962 / 0.919, 10: 0.924 / 0.937 / 0.911 / 0.926; in session 12,
// before the metric link span, 7 per cell 0.916 / 0.905 / 0.967 / 0.900, 8: 0.936 / 0.928 /
// 0.962 / 0.917, 10: 0.923 / 0.936 / 0.911 / 0.925, 12: 0.935 / 0.928 / 0.937 / 0.915 on
// straight / lead-vehicle /
// crossing / oncoming). Much denser still is not better: at 4x the cells (3456 tracks) precision
// falls (0.839 / 0.877 / 0.818 / 0.921), since the support and object-extent rules, set for
// grid trackers of about a thousand tracks, find more false company.
struct DensityCase {
  const char* scenario;
  int per_cell;
};

class TrackClassifierDensity : public ::testing::TestWithParam<DensityCase> {};

TEST_P(TrackClassifierDensity, CausalFMeasureAtLeast0_9) {
  const DensityCase c = GetParam();
  Score geometric;
  for (const std::uint64_t seed : kSceneSeeds) {
    const SyntheticTracks data =
        MakeSyntheticTracks(c.scenario, 60, 0.2, 0.05, 0.02, seed, c.per_cell);
    geometric += ScoreResults(Classify(data, DetectionMode::kGeometric, false), data);
  }
  std::printf("[ density  ] %-13s %2d per cell: moving=%5d | geometric P=%.3f R=%.3f F=%.3f\n",
              c.scenario, c.per_cell, geometric.Moving(), geometric.Precision(), geometric.Recall(),
              geometric.F());
  EXPECT_GE(geometric.F(), 0.9);
}

INSTANTIATE_TEST_SUITE_P(
    Scenarios, TrackClassifierDensity,
    ::testing::Values(DensityCase{"straight", 8}, DensityCase{"lead-vehicle", 8},
                      DensityCase{"crossing", 8}, DensityCase{"oncoming", 8},
                      DensityCase{"straight", 10}, DensityCase{"lead-vehicle", 10},
                      DensityCase{"crossing", 10}, DensityCase{"oncoming", 10}),
    [](const auto& info) {
      std::string n = info.param.scenario;
      for (char& ch : n) ch = ch == '-' ? '_' : ch;
      return n + "_" + std::to_string(info.param.per_cell) + "_per_cell";
    });

// The oncoming scenario's limit is the density: the same scenes with more tracks per cell
// (nothing else changed) find many more of the oncoming cars' vectors.
TEST(TrackClassifier, DenserTracksFindMoreOfTheOncomingCars) {
  Score sparse, dense;
  for (const std::uint64_t seed : kSceneSeeds) {
    const SyntheticTracks s = MakeSyntheticTracks("oncoming", 60, 0.2, 0.05, 0.02, seed, 6);
    sparse += ScoreResults(Classify(s, DetectionMode::kGeometric, false), s);
    const SyntheticTracks d = MakeSyntheticTracks("oncoming", 60, 0.2, 0.05, 0.02, seed, 10);
    dense += ScoreResults(Classify(d, DetectionMode::kGeometric, false), d);
  }
  // Measured 0.779 -> 0.873 (session 12, before the metric link span: 0.774 -> 0.870).
  EXPECT_GE(dense.Recall(), sparse.Recall() + 0.06);
  EXPECT_GE(dense.Precision(), 0.98);
}

// The offline pass uses whole tracks: flicker along tracks disappears, the start-up delay of
// the temporal evidence goes (a moving track is moving from its first vector), and the
// F-measure does not get worse.
TEST(TrackClassifier, OfflineRemovesFlickerAndDoesNotHurt) {
  const SyntheticTracks data = MakeSyntheticTracks("straight", 40);
  for (DetectionMode mode : {DetectionMode::kGeometric, DetectionMode::kPaper}) {
    const std::vector<FrameResult> causal = Classify(data, mode, false);
    const std::vector<FrameResult> offline = Classify(data, mode, true);
    const int flicker_causal = CountFlicker(causal), flicker_offline = CountFlicker(offline);
    const Score sc = ScoreResults(causal, data), so = ScoreResults(offline, data);
    std::printf("[ offline  ] %-9s flicker %d -> %d, F %.3f -> %.3f\n", DetectionModeName(mode),
                flicker_causal, flicker_offline, sc.F(), so.F());
    EXPECT_GT(flicker_causal, 10) << DetectionModeName(mode);
    EXPECT_EQ(flicker_offline, 0) << DetectionModeName(mode);
    EXPECT_GE(so.F(), sc.F() - 0.02) << DetectionModeName(mode);
    // Same vectors, only labels and p_moving change; p_moving stays a probability.
    ASSERT_EQ(causal.size(), offline.size());
    for (size_t k = 0; k < causal.size(); ++k) {
      ASSERT_EQ(causal[k].vectors.size(), offline[k].vectors.size());
      for (double p : offline[k].p_moving) {
        EXPECT_GE(p, 0.0);
        EXPECT_LE(p, 1.0);
      }
    }
  }
}

TEST(SmoothOverTracks, MeanOverTheTrackDecidesOutliersKeepTheirLabel) {
  auto frame = [](int index, std::vector<std::pair<std::int64_t, VectorLabel>> v,
                  std::vector<double> p) {
    FrameResult r;
    r.frame_index = index;
    for (const auto& [id, label] : v) {
      FlowVector f;
      f.track_id = id;
      r.vectors.push_back(f);
      r.labels.push_back(label);
    }
    r.p_moving = std::move(p);
    return r;
  };
  const VectorLabel S = VectorLabel::kStatic, M = VectorLabel::kMoving, O = VectorLabel::kOutlier;
  std::vector<FrameResult> results = {
      frame(1, {{1, S}, {2, M}, {3, O}}, {0.2, 0.9, 0.1}),
      frame(2, {{1, M}, {2, S}, {3, O}}, {0.9, 0.4, 0.2}),
      frame(3, {{1, M}, {2, O}}, {0.8, 0.0}),
  };
  SmoothOverTracks(&results);
  // Track 1: mean (0.2 + 0.9 + 0.8) / 3 = 0.633 -> moving throughout.
  EXPECT_EQ(results[0].labels[0], M);
  EXPECT_NEAR(results[0].p_moving[0], 1.9 / 3, 1e-12);
  EXPECT_EQ(results[1].labels[0], M);
  // Track 2: mean over its non-outlier vectors (0.9 + 0.4) / 2 = 0.65; the outlier vector
  // keeps its label but takes the track's p_moving.
  EXPECT_EQ(results[1].labels[1], M);
  EXPECT_EQ(results[2].labels[1], O);
  EXPECT_NEAR(results[2].p_moving[1], 0.65, 1e-12);
  // Track 3: outliers only, left as they were.
  EXPECT_EQ(results[0].labels[2], O);
  EXPECT_DOUBLE_EQ(results[1].p_moving[2], 0.2);
}

}  // namespace
}  // namespace foeground
