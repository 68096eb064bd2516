#include "foeground/detect/pipeline.h"

#include <algorithm>
#include <cstdio>
#include <future>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "foeground/core/gray.h"
#include "foeground/synth/synth.h"

namespace foeground {
namespace {

struct Coverage {
  int tracks_on_objects = 0;  // flow vectors ending on a moving object, all frames
  int most_vectors = 0;       // the most flow vectors in one frame
  long true_positive = 0, predicted = 0, truth = 0;  // mask pixels
  int objects_with_distance = 0;                     // objects with a distance_m, all frames
  double min_distance_m = std::numeric_limits<double>::infinity();  // their smallest
  double F() const {
    return predicted + truth > 0 ? 2.0 * true_positive / static_cast<double>(predicted + truth)
                                 : 0.0;
  }
  double Precision() const {
    return predicted > 0 ? true_positive / static_cast<double>(predicted) : 0.0;
  }
  double Recall() const { return truth > 0 ? true_positive / static_cast<double>(truth) : 0.0; }
};

Coverage RunPipeline(const synth::SynthSequence& seq, const PipelineOptions& options) {
  Pipeline pipeline(seq.camera(), 1.5, 20.0, {seq.camera().width, seq.camera().height}, options);
  Coverage c;
  for (int f = 0; f < seq.size(); ++f) {
    const synth::SynthFrame frame = seq.Render(f);
    const FrameResult r = pipeline.Process(frame.image);
    c.most_vectors = std::max(c.most_vectors, static_cast<int>(r.vectors.size()));
    for (const DetectedObject& o : r.objects) {
      if (!o.distance_m) continue;
      ++c.objects_with_distance;
      c.min_distance_m = std::min(c.min_distance_m, *o.distance_m);
    }
    for (const FlowVector& v : r.vectors) {
      const cv::Point p(cvRound(v.p1.x()), cvRound(v.p1.y()));
      if (p.x >= 0 && p.y >= 0 && p.x < frame.object_ids.cols && p.y < frame.object_ids.rows &&
          frame.object_ids.at<int>(p) > 0) {
        ++c.tracks_on_objects;
      }
    }
    if (f < 10) continue;  // evidence needs a few frames
    const cv::Mat truth = frame.groundtruth == 255, pred = r.mask > 0;
    const cv::Mat scored = frame.groundtruth != 170;  // the band around outlines is not scored
    c.true_positive += cv::countNonZero(truth & pred & scored);
    c.predicted += cv::countNonZero(pred & scored);
    c.truth += cv::countNonZero(truth & scored);
  }
  return c;
}

// A rendered scenario at 640x360 (small enough for a unit test).
synth::SynthSequence SmallSequence(const char* scenario, int frames) {
  synth::SynthOptions so;
  so.scenario = scenario;
  so.frames = frames;
  so.width = 640;
  so.height = 360;
  return synth::SynthSequence(so);
}

// Attention: the tracker detects densely in the boxes of the last frame's moving-track groups.
// On a rendered crossing sequence (pedestrians and a car, small in the image: the 16x9 grid puts
// a handful of features on each) it must put far more tracks on the moving objects (measured:
// 113 vs 21 vector ends) and not lower the mask F-measure (0.344 vs 0.336; at 960x540 over the
// 9 scenarios attention raised the mean F from 0.472 to 0.487).
// The object extent (join_gate) is off in both runs: it is tested on its own (classifier and
// classify tests), and with it this small sequence reads 0.32 with attention vs 0.35 without,
// while at 960x540 over the 9 scenarios attention with the extent still gains (mean F 0.549 ->
// 0.558; crossing 0.39 -> 0.46).
TEST(Pipeline, AttentionPutsTracksOnMovingObjects) {
  const synth::SynthSequence seq = SmallSequence("crossing", 24);
  PipelineOptions on;
  on.geometric.join_gate = 0.0;
  PipelineOptions off = on;
  off.attention = false;
  const Coverage with = RunPipeline(seq, on), without = RunPipeline(seq, off);
  EXPECT_GT(with.tracks_on_objects, 2 * without.tracks_on_objects)
      << with.tracks_on_objects << " vs " << without.tracks_on_objects;
  EXPECT_GE(with.F(), without.F() - 0.02) << with.F() << " vs " << without.F();
}

// Reversing, the world contracts toward the focus of contraction and the tracks converge on
// the cells around it; the tracker's cap on a cell's tracks (max_cell_factor) keeps their
// number bounded, and the cost of tracking them with it. Measured here (640x360, 60 frames):
// at most 1435 vectors a frame capped, 2397 uncapped (and still growing); mask F 0.780 vs
// 0.786, the same within this short scene's noise (at 960x540: 0.837 vs 0.830; rendered for
// 200 frames, 0.718 vs 0.564).
TEST(Pipeline, ReversingKeepsTheTrackCountBounded) {
  const synth::SynthSequence seq = SmallSequence("reverse", 60);
  PipelineOptions capped;
  PipelineOptions uncapped = capped;
  uncapped.tracker.max_cell_factor = 0.0;
  const Coverage with = RunPipeline(seq, capped), without = RunPipeline(seq, uncapped);
  std::printf("[ reversing ] most vectors a frame %d capped, %d uncapped; F %.3f vs %.3f\n",
              with.most_vectors, without.most_vectors, with.F(), without.F());
  EXPECT_LT(with.most_vectors, 0.7 * without.most_vectors);
  EXPECT_GE(with.F(), without.F() - 0.02);
  // Objects are ahead of the camera whichever way it travels: their distance is positive.
  EXPECT_GT(with.objects_with_distance, 10);
  EXPECT_GT(with.min_distance_m, 0.0);
}

// Dense region growing with a flow tolerance relative to the seed's flow: an oncoming car comes
// closer, so its flow field varies across its body in proportion to its flow (and DIS's error
// grows with the displacement), and with a fixed 0.3 px the grown region stopped short of its
// flat panels. Measured here (640x360, 60 frames): mask F 0.658 vs 0.646 (at 960x540: 0.638
// vs 0.626); half the gain is asserted. (Session 6 measured this on stop-and-go, 0.542 vs
// 0.526; since session 7's flow-scaled link radius fills that crossing car by its tracks'
// hull, the growth adds nothing there at this size: 0.574 either way.)
TEST(Pipeline, RelativeGrowthToleranceFillsAnOncomingCarsPanels) {
  const synth::SynthSequence seq = SmallSequence("oncoming", 60);
  PipelineOptions relative;
  // The growth on its own: the appearance refinement re-cuts the grown regions (with it, 0.699
  // vs 0.695).
  relative.geometric.refine_masks = false;
  PipelineOptions fixed = relative;
  fixed.geometric.dense_grow_flow_tolerance_rel = 0.0;
  const Coverage with = RunPipeline(seq, relative), without = RunPipeline(seq, fixed);
  EXPECT_GT(with.F(), without.F() + 0.006) << with.F() << " vs " << without.F();
}

// The appearance refinement (detect/mask_refine.h) of the dense masks: the hull of the tracks
// of the car ahead spans the buildings and the sky between them, which the cut by colour
// removes. Measured here (640x360, 40 frames): straight F 0.882 vs 0.751, precision 0.880 vs
// 0.628; crossing F 0.646 vs 0.569, precision 0.733 vs 0.570 (session 22, with the region
// prior; before it straight F 0.865, crossing 0.614). About half the smaller gains of session 18
// is asserted. (Before session 18 crossing read F 0.607 vs 0.530, precision 0.595 vs 0.489: the
// track sums' restart where a track's flow jumps, track_jump_sigmas, now keeps out much of the
// background the cut used to remove.)
TEST(Pipeline, AppearanceRefinementRaisesMaskPrecisionAndF) {
  for (const char* scenario : {"straight", "crossing"}) {
    const synth::SynthSequence seq = SmallSequence(scenario, 40);
    PipelineOptions on;
    PipelineOptions off = on;
    off.geometric.refine_masks = false;
    const Coverage with = RunPipeline(seq, on), without = RunPipeline(seq, off);
    std::printf("[ refine   ] %-9s F %.3f vs %.3f, precision %.3f vs %.3f\n", scenario, with.F(),
                without.F(), with.Precision(), without.Precision());
    EXPECT_GT(with.F(), without.F() + 0.02)
        << scenario << ": " << with.F() << " vs " << without.F();
    EXPECT_GT(with.Precision(), without.Precision() + 0.018)
        << scenario << ": " << with.Precision() << " vs " << without.Precision();
  }
}

// The passing car of `overtake` is near and large, and its textureless front half carries no
// track: its mask is the hull of the rear tracks unless the dense pixels may reach past them.
// Around a fast-flowing group they may (dense_support_flow_fraction), and the holes the colour
// cut leaves in the car (its windows) are filled (fill_holes). Measured here (640x360, 30
// frames): mask F 0.859, with the 12 px support only 0.822, with the holes left 0.851; about
// half of each gain is asserted. Without the masks carried over frames, which here keep most of
// what the wide support adds (with them: 0.927, 12 px support 0.936, holes left 0.899; over the
// 27 synthetic scenes at 960x540 the wide support still gains with them, mean F 0.8008 ->
// 0.8036). Without the colour cut's region prior too, which keeps most of the windows the cut
// used to leave as holes (with it: 0.893, 12 px support 0.854, holes left 0.891).
TEST(Pipeline, FastGroupsDenseSupportAndFilledHolesCoverANearCar) {
  const synth::SynthSequence seq = SmallSequence("overtake", 30);
  PipelineOptions on;
  on.geometric.carry_masks = false;
  on.geometric.refine.region_prior = 0.0;
  PipelineOptions narrow = on;
  narrow.geometric.dense_support_flow_fraction = 0.0;
  PipelineOptions holes = on;
  holes.geometric.fill_holes = false;
  const Coverage with = RunPipeline(seq, on), without = RunPipeline(seq, narrow),
                 unfilled = RunPipeline(seq, holes);
  std::printf("[ overtake ] F %.4f, narrow support %.4f, holes left %.4f\n", with.F(), without.F(),
              unfilled.F());
  EXPECT_GT(with.F(), without.F() + 0.02) << with.F() << " vs " << without.F();
  EXPECT_GT(with.F(), unfilled.F() + 0.003) << with.F() << " vs " << unfilled.F();
}

// Masks carried over frames (carry_masks): the parts of a near car that one frame's evidence
// misses (its rear window, a cabin corner whose track was lost), which an earlier frame had, are
// kept while its tracks move. Measured here (overtake, 640x360, 40 frames): mask F 0.887 vs
// 0.840 without; half the gain is asserted. The car ahead of lead-vehicle flows slower than
// carry_min_flow_rad, so nothing of it is carried: the masks are the same pixel for pixel.
TEST(Pipeline, CarriedMasksKeepWhatANearCarsTracksLost) {
  PipelineOptions on;
  PipelineOptions off = on;
  off.geometric.carry_masks = false;
  const synth::SynthSequence overtake = SmallSequence("overtake", 40);
  const Coverage with = RunPipeline(overtake, on), without = RunPipeline(overtake, off);
  std::printf("[ carry    ] overtake F %.4f vs %.4f without\n", with.F(), without.F());
  EXPECT_GT(with.F(), without.F() + 0.023) << with.F() << " vs " << without.F();
  const synth::SynthSequence lead = SmallSequence("lead-vehicle", 30);
  const Coverage slow = RunPipeline(lead, on), slow_without = RunPipeline(lead, off);
  EXPECT_EQ(slow.predicted, slow_without.predicted);
  EXPECT_EQ(slow.true_positive, slow_without.true_positive);
  EXPECT_GT(slow.true_positive, 0);
}

// A near car passing beside us grows fast as it leaves the image: the last near car of
// `oncoming` spreads its tracks by about half between two frames. Its mask is carried while the
// fitted scale change is within carry_max_scale; at the former bound of 1.4 it was dropped, and
// the frame's mask kept only its sill (960x540 seed 1, frame 56: 0.13 of the car, 0.95 now).
// Measured here (640x360, 60 frames): mask F 0.8482 vs 0.8428, recall 0.762 vs 0.749; about
// half the gain is asserted.
TEST(Pipeline, CarriedMasksFollowANearCarLeavingTheImage) {
  const synth::SynthSequence seq = SmallSequence("oncoming", 60);
  PipelineOptions on;
  PipelineOptions tight = on;
  tight.geometric.carry_max_scale = 1.4;
  const Coverage with = RunPipeline(seq, on), without = RunPipeline(seq, tight);
  std::printf("[ carry    ] oncoming F %.4f, recall %.4f vs %.4f, %.4f at 1.4\n", with.F(),
              with.Recall(), without.F(), without.Recall());
  EXPECT_GT(with.F(), without.F() + 0.0025) << with.F() << " vs " << without.F();
}

// A carried region does not carry the background it held: where a static track of the region
// moved otherwise, nothing is carried (carry_veto_radius_px). The last near car of `oncoming`
// (960x540, seed 1, as `compare` renders it) passes a grey parked car, its region takes the
// parked car in, and as the car leaves the image the carried region took the parked car along
// onto the buildings. Measured here: false pixels farther than 10 px from any object in frames
// 55-59 10.1k vs 21.5k without the veto, mask F 0.8646 vs 0.8568 (frames 10-59, outline bands
// not scored); asserted with room: a third fewer such false pixels, F not lower. With the colour
// cut's box margin of session 36 (0.15 of the region's side) the region no longer takes the
// parked car in here (the veto finds nothing to leave behind: 8307 far false pixels either way),
// so the test cuts with the former margin, 0.25, which reproduces the case.
TEST(Pipeline, CarriedMasksLeaveBehindWhatTheirStaticTracksSayIsBackground) {
  synth::SynthOptions so;
  so.scenario = "oncoming";
  const synth::SynthSequence seq(so);
  PipelineOptions on;
  on.geometric.refine.margin_fraction = 0.25;
  PipelineOptions no_veto = on;
  no_veto.geometric.carry_veto_radius_px = 0.0;
  long far_false[2] = {0, 0};
  double f_measure[2] = {0.0, 0.0};
  for (int run = 0; run < 2; ++run) {
    Pipeline pipeline(seq.camera(), 1.5, 20.0, {seq.camera().width, seq.camera().height},
                      run == 0 ? on : no_veto);
    Coverage c;
    for (int f = 0; f < seq.size(); ++f) {
      const synth::SynthFrame frame = seq.Render(f);
      const FrameResult r = pipeline.Process(frame.image);
      if (f < 10) continue;
      const cv::Mat truth = frame.groundtruth == 255, pred = r.mask > 0;
      const cv::Mat scored = frame.groundtruth != 170;
      c.true_positive += cv::countNonZero(truth & pred & scored);
      c.predicted += cv::countNonZero(pred & scored);
      c.truth += cv::countNonZero(truth & scored);
      if (f >= 55) {
        cv::Mat near;
        cv::dilate(truth, near, cv::Mat::ones(21, 21, CV_8UC1));
        far_false[run] += cv::countNonZero(pred & ~near);
      }
    }
    f_measure[run] = c.F();
  }
  std::printf(
      "[ carry    ] oncoming 960x540: far false pixels in frames 55-59 %ld vs %ld, F %.4f "
      "vs %.4f without the veto\n",
      far_false[0], far_false[1], f_measure[0], f_measure[1]);
  EXPECT_LT(far_false[0], far_false[1] * 2 / 3);
  EXPECT_GE(f_measure[0], f_measure[1]);
}

// A vehicle standing still carries its masks too (carry_still_max_rotation_deg): the car that
// crosses in front of the stopped vehicle of `stop-and-go` enters the image with tracks on its
// front only, and its mask from the frames before keeps its body. Measured here (640x360, 40
// frames): mask F 0.9650 vs 0.9618, recall 0.955 vs 0.951; about half the gain is asserted.
TEST(Pipeline, CarriedMasksKeepACarCrossingInFrontOfAStoppedVehicle) {
  const synth::SynthSequence seq = SmallSequence("stop-and-go", 40);
  PipelineOptions on;
  PipelineOptions moving_only = on;
  moving_only.geometric.carry_still_max_rotation_deg = 0.0;
  const Coverage with = RunPipeline(seq, on), without = RunPipeline(seq, moving_only);
  std::printf("[ carry    ] stop-and-go F %.4f, recall %.4f vs %.4f, %.4f not while stopped\n",
              with.F(), with.Recall(), without.F(), without.Recall());
  EXPECT_GT(with.F(), without.F() + 0.0015) << with.F() << " vs " << without.F();
}

// Everything a FrameResult says, compared exactly; "" when equal, else the first difference.
std::string Difference(const FrameResult& a, const FrameResult& b) {
  if (a.frame_index != b.frame_index) return "frame_index";
  if (a.foe.has_value() != b.foe.has_value() || (a.foe && *a.foe != *b.foe)) return "foe";
  if (a.speed_kmh != b.speed_kmh) return "speed_kmh";
  if (a.flow_scale != b.flow_scale) return "flow_scale";
  if (a.stationary != b.stationary || a.contracting != b.contracting) return "motion flags";
  if (a.note != b.note) return "note";
  if (a.vectors.size() != b.vectors.size()) return "number of vectors";
  for (size_t i = 0; i < a.vectors.size(); ++i) {
    if (a.vectors[i].track_id != b.vectors[i].track_id || a.vectors[i].p0 != b.vectors[i].p0 ||
        a.vectors[i].p1 != b.vectors[i].p1) {
      return "vector " + std::to_string(i);
    }
  }
  if (a.labels != b.labels) return "labels";
  if (a.p_moving != b.p_moving) return "p_moving";
  if (a.mask.size() != b.mask.size() || cv::countNonZero(a.mask != b.mask) > 0) return "mask";
  if (a.objects.size() != b.objects.size()) return "number of objects";
  for (size_t i = 0; i < a.objects.size(); ++i) {
    if (a.objects[i].id != b.objects[i].id || a.objects[i].box != b.objects[i].box ||
        a.objects[i].distance_m != b.objects[i].distance_m) {
      return "object " + std::to_string(i);
    }
  }
  return "";
}

// The lookahead (Process with the next frame), the concurrent detection and the concurrent
// dense flow, alone and together, give the results of frame-by-frame processing on one thread, byte
// for byte, in both modes: also when the frame given as next is not the one that follows (its work
// is dropped), when it cannot be processed (another size), and across a Reset().
TEST(Pipeline, LookaheadGivesTheSameResults) {
  const synth::SynthSequence seq = SmallSequence("crossing", 24);
  std::vector<cv::Mat> frames;
  for (int f = 0; f < seq.size(); ++f) frames.push_back(seq.Render(f).image);
  const cv::Mat small(180, 320, CV_8UC3, cv::Scalar(90, 90, 90));
  const cv::Size size(seq.camera().width, seq.camera().height);
  for (DetectionMode mode : {DetectionMode::kGeometric, DetectionMode::kPaper}) {
    PipelineOptions options;
    options.mode = mode;
    Pipeline concurrent(seq.camera(), 1.5, 20.0, size, options);
    Pipeline ahead(seq.camera(), 1.5, 20.0, size, options);
    options.concurrent_detection = false;
    Pipeline ahead_serial(seq.camera(), 1.5, 20.0, size, options);
    options.concurrent_dense = false;
    Pipeline plain(seq.camera(), 1.5, 20.0, size, options);
    int moving = 0;
    for (int f = 0; f < seq.size(); ++f) {
      if (f == 15) {
        plain.Reset();
        concurrent.Reset();
        ahead.Reset();  // with the lookahead of frame 15 under way
        ahead_serial.Reset();
      }
      cv::Mat next;
      if (f + 1 < seq.size()) next = frames[f + 1];
      if (f == 6) next = frames[f + 3];           // not what follows
      if (f == 9) next = small;                   // cannot be processed
      if (f == 11) next = frames[f + 1].clone();  // the same pixels in another buffer
      const FrameResult a = plain.Process(frames[f]);
      const FrameResult b = ahead.Process(frames[f], nullptr, next);
      const FrameResult c = concurrent.Process(frames[f]);
      const FrameResult d = ahead_serial.Process(frames[f], nullptr, next);
      EXPECT_EQ(Difference(a, b), "") << DetectionModeName(mode) << " frame " << f;
      EXPECT_EQ(Difference(a, c), "") << DetectionModeName(mode) << " frame " << f;
      EXPECT_EQ(Difference(a, d), "") << DetectionModeName(mode) << " frame " << f;
      moving += a.Count(VectorLabel::kMoving);
    }
    EXPECT_GT(moving, 50) << DetectionModeName(mode);  // the comparison covers labels in use
  }
}

// OpenCV's worker threads change no result: the parallel parts (the tracker's cells and LK, the
// colour cut's regions handed out as workers free up, the tracks' discs and hulls made beside
// the dense regions) give the results of one thread, byte for byte, with dense refined masks.
TEST(Pipeline, ThreadCountGivesTheSameResults) {
  const synth::SynthSequence seq = SmallSequence("crossing", 24);
  std::vector<cv::Mat> frames;
  for (int f = 0; f < seq.size(); ++f) frames.push_back(seq.Render(f).image);
  const cv::Size size(seq.camera().width, seq.camera().height);
  const int threads = cv::getNumThreads();
  PipelineOptions options;
  std::vector<FrameResult> one;
  cv::setNumThreads(1);
  {
    Pipeline pipeline(seq.camera(), 1.5, 20.0, size, options);
    for (const cv::Mat& frame : frames) one.push_back(pipeline.Process(frame));
  }
  cv::setNumThreads(4);
  int moving = 0, mask_px = 0;
  {
    Pipeline pipeline(seq.camera(), 1.5, 20.0, size, options);
    for (int f = 0; f < seq.size(); ++f) {
      const FrameResult r = pipeline.Process(frames[f]);
      EXPECT_EQ(Difference(one[f], r), "") << "frame " << f;
      moving += r.Count(VectorLabel::kMoving);
      mask_px += cv::countNonZero(r.mask);
    }
  }
  cv::setNumThreads(threads);
  EXPECT_GT(moving, 50);     // the comparison covers labels in use
  EXPECT_GT(mask_px, 5000);  // ... and masks that the cut has shaped
}

// A gray image made ahead (Process's `gray`, as PrefetchingFrameSource's decoding thread makes
// it) gives the results of the pipeline's own conversion, byte for byte, in both modes, with and
// without the lookahead (which converts the next frame itself): also when some frames come
// without one, and across a Reset(). The given images are never written (the pipeline converts
// into buffers of its own after them), and a `gray` that is not 8-bit one-channel of the
// frame's size is refused.
TEST(Pipeline, GivenGrayImagesGiveTheSameResults) {
  const synth::SynthSequence seq = SmallSequence("crossing", 20);
  std::vector<cv::Mat> frames, grays, copies;
  for (int f = 0; f < seq.size(); ++f) {
    frames.push_back(seq.Render(f).image);
    grays.emplace_back();
    ToGray(frames.back(), &grays.back());
    copies.push_back(grays.back().clone());
  }
  const cv::Mat small_gray(180, 320, CV_8UC1, cv::Scalar(90));
  const cv::Size size(seq.camera().width, seq.camera().height);
  for (DetectionMode mode : {DetectionMode::kGeometric, DetectionMode::kPaper}) {
    PipelineOptions options;
    options.mode = mode;
    Pipeline plain(seq.camera(), 1.5, 20.0, size, options);
    Pipeline given(seq.camera(), 1.5, 20.0, size, options);
    Pipeline given_ahead(seq.camera(), 1.5, 20.0, size, options);
    int moving = 0;
    for (int f = 0; f < seq.size(); ++f) {
      if (f == 12) {
        plain.Reset();
        given.Reset();
        given_ahead.Reset();
      }
      // Frames 5 and 8 come without one. With the lookahead, frames 0, 7 (no lookahead at
      // frame 6) and 12 (after the Reset) take theirs; the others were converted on the helper
      // as the last call's `next`.
      const cv::Mat gray = f != 5 && f != 8 ? grays[f] : cv::Mat();
      const cv::Mat next = f + 1 < seq.size() && f != 6 ? frames[f + 1] : cv::Mat();
      const FrameResult a = plain.Process(frames[f]);
      const FrameResult b = given.Process(frames[f], nullptr, cv::Mat(), gray);
      const FrameResult c = given_ahead.Process(frames[f], nullptr, next, gray);
      EXPECT_EQ(Difference(a, b), "") << DetectionModeName(mode) << " frame " << f;
      EXPECT_EQ(Difference(a, c), "") << DetectionModeName(mode) << " frame " << f;
      moving += a.Count(VectorLabel::kMoving);
    }
    EXPECT_GT(moving, 30) << DetectionModeName(mode);  // the comparison covers labels in use
    for (int f = 0; f < seq.size(); ++f) {
      EXPECT_EQ(cv::countNonZero(grays[f] != copies[f]), 0) << "gray image " << f << " written";
    }
    Pipeline refuses(seq.camera(), 1.5, 20.0, size, options);
    EXPECT_THROW(refuses.Process(frames[0], nullptr, cv::Mat(), small_gray), std::invalid_argument);
    EXPECT_THROW(refuses.Process(frames[0], nullptr, cv::Mat(), frames[0]), std::invalid_argument);
  }
}

// Tracks `seq` frame by frame into two gray buffers that swap, as Pipeline's do, and calls
// fn(f, image, vectors, prev, gray) for every frame after the first.
template <typename Fn>
void ForEachTrackedPair(const synth::SynthSequence& seq, Fn fn) {
  FeatureTracker tracker(FeatureTrackerOptions{});
  cv::Mat prev, gray;
  for (int f = 0; f < seq.size(); ++f) {
    const cv::Mat image = seq.Render(f).image;
    std::swap(prev, gray);
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
    const std::vector<FlowVector> vectors = tracker.Track(gray);
    if (f > 0) fn(f, image, vectors, prev, gray);
  }
}

// GeometricClassifier::PrepareDense: made ahead on another thread while Classify runs (with
// the wait Classify is given), made for another pair of buffers (Classify then makes its own),
// or not made at all, the results are the same, byte for byte; and Classify reports the dense
// flow's time either way. DIS starts from the last flow used: a discarded pair that advanced it
// changes the masks here (overtake; crossing and lead-vehicle at this size do not show it).
TEST(GeometricClassifier, PreparedDenseFlowGivesTheSameResults) {
  const synth::SynthSequence seq = SmallSequence("overtake", 12);
  const Camera& camera = seq.camera();
  const cv::Size size(camera.width, camera.height);
  GeometricClassifierOptions options;
  GeometricClassifier plain(camera, 1.5, 20.0, size, options);
  GeometricClassifier ahead(camera, 1.5, 20.0, size, options);
  int dense_frames = 0;
  ForEachTrackedPair(seq, [&](int f, const cv::Mat& image, const std::vector<FlowVector>& vectors,
                              const cv::Mat& prev, const cv::Mat& gray) {
    GeometricReport ra, rb;
    const FrameResult a = plain.Classify(f, vectors, prev, gray, &ra, image);
    FrameResult b;
    if (f % 2 == 1) {
      // Prepared for copies of the pair: other buffers, discarded.
      const cv::Mat prev_copy = prev.clone(), gray_copy = gray.clone();
      ahead.PrepareDense(prev_copy, gray_copy);
      b = ahead.Classify(f, vectors, prev, gray, &rb, image);
    } else if (f == 8 || f == 10) {
      b = ahead.Classify(f, vectors, prev, gray, &rb, image);  // not prepared
    } else {
      std::promise<void> done;
      std::future<void> ready = done.get_future();
      std::thread worker([&] {
        ahead.PrepareDense(prev, gray);
        done.set_value();
      });
      b = ahead.Classify(f, vectors, prev, gray, &rb, image, [&ready] { ready.get(); });
      worker.join();
    }
    EXPECT_EQ(Difference(a, b), "") << "frame " << f;
    EXPECT_EQ(ra.timings.dense_flow_ms > 0.0, rb.timings.dense_flow_ms > 0.0) << "frame " << f;
    dense_frames += ra.timings.dense_flow_ms > 0.0;
  });
  EXPECT_GE(dense_frames, 8);  // the dense stage ran: the comparison covers it
}

// PrepareDense told that its previous image is the last call's current one (prev_is_last, as
// Pipeline says when its buffers swap) reuses that reduction: the results are those of making
// it again, byte for byte; told so wrongly for another buffer (a copy), or after a Reset, it
// makes its own.
TEST(GeometricClassifier, PreparedDenseFlowReusesTheLastReduction) {
  const synth::SynthSequence seq = SmallSequence("overtake", 12);
  const Camera& camera = seq.camera();
  const cv::Size size(camera.width, camera.height);
  GeometricClassifierOptions options;
  GeometricClassifier plain(camera, 1.5, 20.0, size, options);
  GeometricClassifier told(camera, 1.5, 20.0, size, options);
  int dense_frames = 0;
  ForEachTrackedPair(seq, [&](int f, const cv::Mat& image, const std::vector<FlowVector>& vectors,
                              const cv::Mat& prev, const cv::Mat& gray) {
    if (f == 6) {
      plain.Reset();
      told.Reset();
      return;
    }
    GeometricReport ra, rb;
    const FrameResult a = plain.Classify(f, vectors, prev, gray, &ra, image);
    // A copy of the previous image at frame 4: the same pixels in another buffer.
    const cv::Mat prev_given = f == 4 ? prev.clone() : prev;
    told.PrepareDense(prev_given, gray, /*prev_is_last=*/true);
    const FrameResult b = told.Classify(f, vectors, prev_given, gray, &rb, image);
    EXPECT_EQ(Difference(a, b), "") << "frame " << f;
    dense_frames += rb.timings.dense_flow_ms > 0.0;
  });
  EXPECT_GE(dense_frames, 8);  // the dense stage ran: the comparison covers it
}

// What a Pipeline fills in of the tracker options left to it: the 15 px window in both modes,
// the backward check at level 0 within 0.5 px in paper mode, through the pyramid within 1 px in
// geometric mode; what the caller set stays.
TEST(Pipeline, FillsInTheTrackerOptionsLeftToIt) {
  PipelineOptions o;
  o.mode = DetectionMode::kPaper;
  FeatureTrackerOptions t = PipelineTrackerOptions(o);
  EXPECT_EQ(t.lk_window_px, kPipelineLkWindowPx);
  EXPECT_EQ(t.backward_lk_levels, 0);
  EXPECT_EQ(t.max_forward_backward_px, 0.5);
  o.mode = DetectionMode::kGeometric;
  t = PipelineTrackerOptions(o);
  EXPECT_EQ(t.lk_window_px, kPipelineLkWindowPx);
  EXPECT_EQ(t.backward_lk_levels, o.tracker.lk_levels);
  EXPECT_EQ(t.max_forward_backward_px, kDefaultMaxForwardBackwardPx);
  for (const DetectionMode mode : {DetectionMode::kPaper, DetectionMode::kGeometric}) {
    o.mode = mode;
    o.tracker.lk_window_px = 9;
    o.tracker.backward_lk_levels = 1;
    o.tracker.max_forward_backward_px = 2.0;
    t = PipelineTrackerOptions(o);
    EXPECT_EQ(t.lk_window_px, 9);
    EXPECT_EQ(t.backward_lk_levels, 1);
    EXPECT_EQ(t.max_forward_backward_px, 2.0);
    o.tracker = FeatureTrackerOptions();
  }
}

TEST(Pipeline, RejectsBadAttentionOptions) {
  PipelineOptions o;
  o.attention_margin_px = -1;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = PipelineOptions();
  o.moving_min_corner_ratio = 1.5;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = PipelineOptions();
  o.tracker.priority_min_distance_px = 0.0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = PipelineOptions();
  o.geometric.dense_grow_flow_tolerance_rel = -0.1;
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace foeground
