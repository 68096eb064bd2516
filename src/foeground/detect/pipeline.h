#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "foeground/core/camera.h"
#include "foeground/core/worker_thread.h"
#include "foeground/detect/frame_result.h"
#include "foeground/detect/geometric_classifier.h"
#include "foeground/detect/paper_classifier.h"
#include "foeground/detect/stage_timings.h"
#include "foeground/flow/feature_tracker.h"

namespace foeground {

enum class DetectionMode {
  kGeometric,  // the default: rotation, ground bound, temporal evidence, dense masks
  kPaper,      // Diamantas & Alexis as published (detect/paper_classifier.h)
};

// Parses "geometric" / "paper"; throws std::invalid_argument naming the accepted values.
DetectionMode ParseDetectionMode(const std::string& name);
const char* DetectionModeName(DetectionMode mode);

struct PipelineOptions {
  DetectionMode mode = DetectionMode::kGeometric;
  FeatureTrackerOptions tracker;
  PaperClassifierOptions paper;
  GeometricClassifierOptions geometric;
  // Geometric mode: the tracker detects features densely (FeatureTrackerOptions.priority_*)
  // in the boxes of the last frame's moving-track groups, grown by attention_margin_px on each side
  // (pixels, >= 0), so that a moving object's outline and body are covered by tracks.
  bool attention = true;
  int attention_margin_px = 8;
  // Geometric mode: the tracker's min_corner_ratio while the camera translates (0..1). Edge-like
  // tracks slide along the edge (aperture) and the static world's then read as moving: a pole
  // near the camera, a lane marking. When the camera stands still the static world's edges do
  // not move, and an object's edges still show its motion across them: then the tracker keeps
  // tracker.min_corner_ratio. Measured on the 9 synthetic scenarios (with attention): 0.025
  // raised the mean mask F-measure from 0.487 to 0.527, 0.05 to 0.522 (and cost stop-and-go 0.1
  // when applied while stopped too).
  double moving_min_corner_ratio = 0.025;
  // Both modes: the new features of a frame (FeatureTracker::Replenish) are detected on the
  // pipeline's helper thread while the frame's vectors are classified, instead of before: they
  // have no vector until the next frame, so the results are the same either way (tested). With
  // the lookahead (geometric mode) the helper then goes on to the next frame's tracking.
  // false = detect on the calling thread before classifying (as until session 28 in geometric
  // mode, session 29 in paper mode). Measured (2 cores, AMD EPYC; docs/bench.md): geometric,
  // session 28, `compare` on lead-vehicle 14.8 -> 12.9 ms a frame, `bench` on the shipped clip
  // 53.5 -> 55.5 frames/s with dense masks, unchanged without; paper, session 30, `compare`
  // (lead-vehicle, crossing) 6.2-6.5 -> 5.6-5.8 ms, `bench` 93.2-95.3 -> 95.6-99.6 frames/s. In
  // session 28, with OpenCV's slower LK on the calling thread, paper mode had measured slower
  // with it (compare 11.9 -> 12.2 ms, bench 66.3 -> 60.5 frames/s).
  bool concurrent_detection = true;
  // Geometric mode with dense masks: the image-only half of the dense stage (downscaling, DIS
  // flow, texture; GeometricClassifier::PrepareDense) runs on the helper thread, before the
  // detection, while the calling thread estimates the ego-motion; the rest of the dense stage
  // waits for it. The results are the same either way (tested). false = all of it on the
  // calling thread, inside the classification.
  bool concurrent_dense = true;

  void Check() const;
};

// The tracker options a Pipeline runs with: `options.tracker` with what it leaves to the
// pipeline (lk_window_px = 0, backward_lk_levels = -1, max_forward_backward_px = 0) filled in
// for `options.mode` (pipeline.cc says why).
FeatureTrackerOptions PipelineTrackerOptions(const PipelineOptions& options);

// Frames in, one FrameResult per frame out: tracking, undistortion and classification. No I/O.
class Pipeline {
 public:
  // image_size: size of every frame; camera_height_m / fps: nullopt if unknown (no speed then).
  // ignore_mask: optional 8-bit mask of image_size, non-zero = ignore (e.g. the hood).
  Pipeline(const Camera& camera, std::optional<double> camera_height_m, std::optional<double> fps,
           cv::Size image_size, const PipelineOptions& options, cv::Mat ignore_mask = cv::Mat());

  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  // Processes the next frame (8-bit BGR or grayscale of image_size). The first frame, and a
  // frame after Reset(), has no flow: no FOE, empty mask. When `timings` is given it receives
  // where the call spent its time; the result is the same either way.
  //
  // Lookahead: `next`, when given, is the frame the next call will process (e.g. the decoder's
  // next frame). Its tracking (pyramid and forward-backward LK, FeatureTracker::BeginTrack)
  // then starts on a helper thread as soon as this frame's features are detected (on the
  // helper too, with concurrent_detection), and runs while this frame is classified, whose
  // single-threaded parts (ego-motion, labels, masks) leave a core idle. The results are the same
  // as without it: the next call checks that its frame is the one given (same pixels) and otherwise
  // drops the work. `next` must stay unchanged until the next call (or Reset()) returns. A `next`
  // that cannot be processed (empty, another size or depth) is ignored; the next call reports it.
  // Paper mode ignores `next`: its classification is too short to overlap (measured in
  // pipeline.cc).
  //
  // A gray image made ahead: `gray`, when not empty, is `frame`'s gray image as ToGray
  // (core/gray.h) makes it, made on another thread (e.g. the decoding thread,
  // PrefetchingFrameSource with make_gray), which this thread then does not convert. The results
  // are the same as without it. It is kept, not copied, for the two calls after this one (as the
  // pipeline keeps its own conversions): pass a buffer that is not written again. Throws
  // std::invalid_argument for a `gray` that is not 8-bit one-channel of the frame's size. When
  // the frame was the last call's `next`, the helper made its gray image then and `gray` is
  // not used: with the lookahead, the conversion is already off this thread.
  FrameResult Process(const cv::Mat& frame, PipelineTimings* timings, const cv::Mat& next,
                      const cv::Mat& gray = cv::Mat());
  FrameResult Process(const cv::Mat& frame, PipelineTimings* timings = nullptr) {
    return Process(frame, timings, cv::Mat());
  }

  // Forgets the previous frame (e.g. after a gap in the input), and a lookahead's work.
  void Reset();

  int next_frame_index() const { return frame_index_; }

 private:
  // The last frame's moving-track groups as the tracker's priority regions
  // (PipelineOptions.attention).
  std::vector<PriorityRegion> AttentionRegions(const std::vector<TrackGroup>& groups) const;
  // Waits for the helper's task (detection and/or lookahead), if one runs; returns whether it
  // finished without error.
  bool WaitForLookahead();
  // gray_ = `gray` when given (made ahead), else ToGray(frame).
  void TakeGray(const cv::Mat& frame, const cv::Mat& gray);

  PipelineOptions options_;
  cv::Size size_;
  FeatureTracker tracker_;
  std::unique_ptr<PaperClassifier> paper_;
  std::unique_ptr<GeometricClassifier> geometric_;
  cv::Mat gray_, prev_gray_;
  // Whether gray_ / prev_gray_ hold a caller's gray image (Process's `gray`), which is not
  // converted into.
  bool gray_given_ = false, prev_gray_given_ = false;
  // Lookahead: the frame given as `next` (compared with the one the next call is given) and its
  // gray image (converted on the helper thread).
  cv::Mat ahead_frame_, ahead_gray_;
  bool have_ahead_ = false;
  // The classifier's feedback to the tracker, applied before the next frame's tracks are
  // finished (never while the helper runs): attention regions and the corner-ratio floor.
  std::vector<PriorityRegion> next_priority_;
  std::optional<double> next_min_corner_ratio_;
  int frame_index_ = 0;
  bool have_previous_ = false;
  // The last call prepared the dense flow (GeometricClassifier::PrepareDense) with its gray_,
  // which is this call's prev_gray_ (the buffers swap, none is written in between): its
  // reduction is reused (PrepareDense's prev_is_last).
  bool prepared_last_ = false;
  // Runs the concurrent detection (FeatureTracker::Replenish) and the lookahead
  // (FeatureTracker::BeginTrack of the next frame). Declared last: destroyed first, so its wait
  // for a running task happens while everything the task uses exists.
  WorkerThread helper_;
};

}  // namespace foeground
