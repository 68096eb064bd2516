#include "foeground/detect/pipeline.h"

#include <algorithm>
#include <functional>
#include <future>
#include <memory>
#include <stdexcept>
#include <vector>

#include "foeground/core/gray.h"
#include "foeground/core/same_pixels.h"
#include "foeground/core/stopwatch.h"

namespace foeground {

DetectionMode ParseDetectionMode(const std::string& name) {
  if (name == "paper") return DetectionMode::kPaper;
  if (name == "geometric") return DetectionMode::kGeometric;
  throw std::invalid_argument("--mode: unknown mode '" + name + "' (accepted: geometric, paper)");
}

const char* DetectionModeName(DetectionMode mode) {
  switch (mode) {
    case DetectionMode::kPaper:
      return "paper";
    case DetectionMode::kGeometric:
      return "geometric";
  }
  return "geometric";
}

void PipelineOptions::Check() const {
  tracker.Check();
  if (mode == DetectionMode::kPaper) paper.Check();
  if (mode == DetectionMode::kGeometric) geometric.Check();
  if (attention_margin_px < 0) {
    throw std::invalid_argument("attention_margin_px: must be >= 0");
  }
  if (!(moving_min_corner_ratio >= 0.0 && moving_min_corner_ratio <= 1.0)) {
    throw std::invalid_argument("moving_min_corner_ratio: must be in [0, 1]");
  }
}

// The LK window when the options leave it to the pipeline (lk_window_px = 0): 15 px in both
// modes, not OpenCV's 21. Geometric mode: on the synthetic scenarios (4 scenes x 3 seeds) 15 px
// gave smaller FOE and speed errors and a higher mask and vector F-measure, for ~40 % less LK
// time. Paper mode kept 21 px until session 28; re-measured then (27 scenes, seeds 1-3): mean
// mask F 0.0876 at 21 px, 0.0874 at 15 (per scene within +-0.011), median FOE error 0.52 ->
// 0.36 px, median speed error 20.3 % -> 19.8 %, DAVIS F 0.150 -> 0.162, and 66.7 -> 78.3
// frames/s on the shipped clip (docs/bench.md). The paper names no window size.
//
// The forward-backward check when left to the pipeline (backward_lk_levels = -1,
// max_forward_backward_px = 0): geometric mode's backward LK through all lk_levels with a 1 px
// threshold; paper mode's at level 0 alone with 0.5 px. The paper has no such check (it names
// OpenCV's LK and nothing else); both modes keep one, because without it paper mode's median FOE
// error on seed 1's straight, lead-vehicle, oncoming, crossing and overtake grows from
// 0.33-0.37 px to 1.1-8.5. Paper mode's, measured in session 35 against the pyramid with 1 px
// (docs/bench.md, "Session 35"): 154 against 141-142 frames/s on the shipped clip (1200 frames),
// 27-scene mean mask F 0.0878 against 0.0874 (seed 1 per scene within +-0.004), median FOE errors
// 0.36-0.41 against 0.33-0.37 px, DAVIS F 0.155 against 0.162, the FOE's spread and the speed on
// Udacity and KITTI alike. Level 0 with 1 px let wrong road tracks through on real footage (DAVIS
// F 0.125, Udacity's speed up to 184 km/h). Geometric mode's masks depend on its tracks far more
// (level 0 with 1 px there: 27-scene mean F 0.8549 -> 0.8436), so it keeps the pyramid.
FeatureTrackerOptions PipelineTrackerOptions(const PipelineOptions& options) {
  FeatureTrackerOptions tracker = options.tracker;
  if (tracker.lk_window_px == 0) tracker.lk_window_px = kPipelineLkWindowPx;
  const bool paper = options.mode == DetectionMode::kPaper;
  if (tracker.backward_lk_levels < 0) tracker.backward_lk_levels = paper ? 0 : tracker.lk_levels;
  if (tracker.max_forward_backward_px == 0.0) {
    tracker.max_forward_backward_px = paper ? 0.5 : kDefaultMaxForwardBackwardPx;
  }
  return tracker;
}

std::vector<PriorityRegion> Pipeline::AttentionRegions(
    const std::vector<TrackGroup>& groups) const {
  std::vector<PriorityRegion> regions;
  const int m = options_.attention_margin_px;
  for (const TrackGroup& g : groups) {
    PriorityRegion region;
    region.box = cv::Rect(g.box.x - m, g.box.y - m, g.box.width + 2 * m, g.box.height + 2 * m);
    region.has_velocity = g.median_flow.allFinite();
    if (region.has_velocity) {
      region.velocity = {static_cast<float>(g.median_flow.x()),
                         static_cast<float>(g.median_flow.y())};
    }
    regions.push_back(region);
  }
  return regions;
}

Pipeline::Pipeline(const Camera& camera, std::optional<double> camera_height_m,
                   std::optional<double> fps, cv::Size image_size, const PipelineOptions& options,
                   cv::Mat ignore_mask)
    : options_(options),
      size_(image_size),
      tracker_(PipelineTrackerOptions(options), std::move(ignore_mask)) {
  options_.Check();
  if (options_.mode == DetectionMode::kPaper) {
    paper_ =
        std::make_unique<PaperClassifier>(camera, camera_height_m, fps, image_size, options_.paper);
  } else {
    geometric_ = std::make_unique<GeometricClassifier>(camera, camera_height_m, fps, image_size,
                                                       options_.geometric);
  }
}

Pipeline::~Pipeline() { WaitForLookahead(); }

bool Pipeline::WaitForLookahead() {
  if (!helper_.pending()) return false;
  try {
    helper_.Wait();
    return true;
  } catch (const std::exception&) {
    // The helper's frame could not be tracked: the call that gets it redoes the work on its
    // own thread and reports the error there.
    return false;
  }
}

void Pipeline::Reset() {
  WaitForLookahead();
  have_ahead_ = false;
  ahead_frame_.release();
  // The attention regions are in the forgotten frame's pixels; the corner-ratio floor stays
  // (as the tracker's options do across its Reset).
  next_priority_.clear();
  tracker_.Reset();
  if (geometric_) geometric_->Reset();
  have_previous_ = false;
  prepared_last_ = false;
}

void Pipeline::TakeGray(const cv::Mat& frame, const cv::Mat& gray) {
  if (!gray.empty()) {
    gray_ = gray;  // a header: the caller does not write it again (Process's contract)
    gray_given_ = true;
    return;
  }
  // Converted into gray_'s buffer, unless that is a caller's: a given image is never written.
  if (gray_given_) gray_.release();
  gray_given_ = false;
  ToGray(frame, &gray_);
}

FrameResult Pipeline::Process(const cv::Mat& frame, PipelineTimings* timings, const cv::Mat& next,
                              const cv::Mat& gray) {
  const Stopwatch total;
  Stopwatch watch;
  if (frame.empty() || frame.depth() != CV_8U) {
    throw std::invalid_argument("Pipeline::Process needs a non-empty 8-bit image");
  }
  if (frame.size() != size_) {
    throw std::invalid_argument("frame " + std::to_string(frame_index_) + " is " +
                                std::to_string(frame.cols) + "x" + std::to_string(frame.rows) +
                                ", expected " + std::to_string(size_.width) + "x" +
                                std::to_string(size_.height));
  }
  if (!gray.empty() && (gray.type() != CV_8UC1 || gray.size() != size_)) {
    throw std::invalid_argument("Pipeline::Process: the gray image given with frame " +
                                std::to_string(frame_index_) +
                                " is not 8-bit one-channel of the frame's size");
  }
  // The previous frame's gray image is kept for dense flow; swap buffers instead of copying.
  std::swap(gray_, prev_gray_);
  std::swap(gray_given_, prev_gray_given_);
  bool begun = false;
  if (have_ahead_) {
    have_ahead_ = false;
    const bool ok = WaitForLookahead();
    // The frame given as `next` (unchanged since, as Process requires) against this one:
    // the same buffer, or byte for byte. Comparing the colour frames, not gray images, keeps the
    // colour conversion (1-2 ms at 1280x720) off this thread when they agree, as they do.
    begun = ok && SamePixels(frame, ahead_frame_);
    ahead_frame_.release();
    if (begun) {
      std::swap(gray_, ahead_gray_);
      // ahead_gray_ now holds what gray_ held: a caller's image is not converted into.
      if (gray_given_) ahead_gray_.release();
      gray_given_ = false;
    } else {
      tracker_.DiscardTrack();
      TakeGray(frame, gray);
    }
  } else {
    // The last call's detection-only task (done, or finishing after its signal; still running
    // only if that call threw while classifying).
    WaitForLookahead();
    TakeGray(frame, gray);
  }
  const double gray_ms = watch.LapMs();
  // The last frame's feedback, before the tracker finishes this frame's tracks and detects.
  if (next_min_corner_ratio_) tracker_.set_min_corner_ratio(*next_min_corner_ratio_);
  next_min_corner_ratio_.reset();
  if (!next_priority_.empty()) tracker_.SetPriorityRegions(std::move(next_priority_));
  next_priority_.clear();
  if (!begun) tracker_.BeginTrack(gray_);
  const std::vector<FlowVector>& vectors = tracker_.EndTrack();
  // From here the helper reads and writes the tracker's live tracks and pyramid (Replenish,
  // BeginTrack) and only its own buffers; this thread reads `vectors` (the tracker's, which
  // neither writes) and does not touch the tracker again until the helper is done with
  // Replenish (detection_done below) or, for the lookahead, until the next call.
  // Lookahead in geometric mode only: paper mode's classification (about 3 ms a frame: FOE 0.5,
  // labels 0.4, masks 2) leaves too little to overlap, and the hand-over cost more than it saved
  // (shipped clip, 1280x720, 2 cores, idle: 35.2 and 37.3 frames/s with the lookahead, 38.4 and
  // 41.7 without).
  const bool lookahead =
      geometric_ && !next.empty() && next.depth() == CV_8U && next.size() == size_;
  const bool concurrent = options_.concurrent_detection;
  // Geometric mode's dense flow (GeometricClassifier::PrepareDense) on the helper too, first,
  // while this thread estimates the ego-motion: it needs the two images alone.
  const bool prepare =
      geometric_ && have_previous_ && options_.concurrent_dense && options_.geometric.dense;
  // Set again only once this call has succeeded.
  const bool prev_is_last = prepared_last_;
  prepared_last_ = false;
  if (!concurrent) tracker_.Replenish();
  // One helper task: the dense flow (when prepared), the detection (when concurrent), then the
  // lookahead's tracking (when given a next frame). Promises tell when the dense flow and the
  // detection are done, before the task is.
  std::shared_ptr<std::promise<void>> detected;
  std::future<void> detection_done;
  if (concurrent) {
    detected = std::make_shared<std::promise<void>>();
    detection_done = detected->get_future();
  }
  if (lookahead) {
    have_ahead_ = true;
    ahead_frame_ = next;
  }
  std::shared_ptr<std::promise<void>> prepared;
  std::future<void> prepare_done;
  if (prepare) {
    prepared = std::make_shared<std::promise<void>>();
    prepare_done = prepared->get_future();
  }
  if (concurrent || lookahead || prepare) {
    helper_.Post([this, next, detected, prepared, lookahead, prev_is_last] {
      if (prepared) {
        try {
          geometric_->PrepareDense(prev_gray_, gray_, prev_is_last);
          prepared->set_value();
        } catch (...) {
          // Classify rethrows it on the calling thread.
          prepared->set_exception(std::current_exception());
        }
      }
      if (detected) {
        try {
          tracker_.Replenish();
        } catch (...) {
          // Nothing to track from: the tracker lost this frame's detection. The calling
          // thread rethrows it (and drops the lookahead).
          detected->set_exception(std::current_exception());
          return;
        }
        detected->set_value();
      }
      if (lookahead) {
        ToGray(next, &ahead_gray_);
        tracker_.BeginTrack(ahead_gray_);
      }
    });
  }
  FrameResult result;
  // The classifiers time themselves into their reports (filled either way, so asking costs
  // nothing extra).
  ClassifierTimings classifier;
  if (!have_previous_) {
    result.mask = cv::Mat::zeros(size_, CV_8UC1);
    result.note = "first frame: no flow";
  } else if (paper_) {
    PaperClassifierReport report;
    result = paper_->Classify(vectors, &report);
    classifier = report.timings;
  } else {
    GeometricReport report;
    std::function<void()> await_prepared;
    if (prepare) await_prepared = [&prepare_done] { prepare_done.get(); };
    result = geometric_->Classify(frame_index_, vectors, prev_gray_, gray_, &report, frame,
                                  await_prepared);
    classifier = report.timings;
    // Feedback to the tracker from the labels only (the track groups), so that dense masks on
    // or off give the same tracks and labels.
    if (options_.attention) next_priority_ = AttentionRegions(report.track_groups);
    next_min_corner_ratio_ =
        result.stationary ? options_.tracker.min_corner_ratio : options_.moving_min_corner_ratio;
  }
  // The detection's end (on the helper, usually done by now): its exception, and its time.
  if (concurrent) {
    try {
      detection_done.get();
    } catch (...) {
      have_ahead_ = false;
      ahead_frame_.release();
      WaitForLookahead();
      throw;
    }
  }
  // The stage times of EndTrack and Replenish (the lookahead's BeginTrack writes its own).
  const FeatureTrackerTimings tracker = tracker_.last_timings();
  if (timings) {
    timings->gray_ms = gray_ms;
    timings->tracking_ms = tracker.pyramid_ms + tracker.lk_ms;
    timings->pyramid_ms = tracker.pyramid_ms;
    timings->lk_ms = tracker.lk_ms;
    timings->detection_ms = tracker.detect_ms;
    timings->ego_motion_ms = classifier.ego_motion_ms;
    timings->classification_ms = classifier.classification_ms;
    timings->dense_flow_ms = classifier.dense_flow_ms;
    timings->dense_ms = classifier.dense_ms;
    timings->masks_ms = classifier.masks_ms;
    timings->classified = have_previous_;
  }
  result.frame_index = frame_index_++;
  have_previous_ = true;
  prepared_last_ = prepare;
  if (timings) timings->total_ms = total.ElapsedMs();
  return result;
}

}  // namespace foeground
