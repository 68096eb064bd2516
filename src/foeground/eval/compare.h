#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "foeground/baselines/mask_method_factory.h"
#include "foeground/core/camera.h"
#include "foeground/detect/pipeline.h"
#include "foeground/eval/evaluate.h"
#include "foeground/eval/metrics.h"
#include "foeground/eval/sequences.h"
#include "foeground/io/frame_source.h"

namespace foeground::eval {

// Every method `compare` can run, in table order: our two Pipeline modes ("geometric",
// "paper", through FoegroundMethod) and the baselines of MaskMethodNames().
std::vector<std::string> CompareMethodNames();

// Splits a comma-separated list ("mog2, paper") into names, trimming blanks. Does not check
// the names (CompareOptions::Check does); throws std::invalid_argument on an empty entry.
std::vector<std::string> ParseMethodList(const std::string& list);

struct CompareOptions {
  // Methods to run, each one of CompareMethodNames(), no duplicates; the table keeps this order.
  std::vector<std::string> methods = CompareMethodNames();
  // Ground truth: anything FindGroundTruth accepts (synth, CDnet, DAVIS layouts).
  std::string gt_dir;
  GtReadOptions gt_read;
  // Camera of our modes. nullopt = Camera::Approximate of the first frame's size (no
  // calibration, e.g. DAVIS); the camera height is then unknown, as in `foeground run`, because
  // a metric speed from a guessed focal length would be made up.
  std::optional<Camera> camera;
  // Overrides of the camera's height (ignored without `camera`, see above) and frame rate.
  // The frame rate falls back to the camera, then to the frame source (video container).
  std::optional<double> camera_height_m;
  std::optional<double> fps;
  // Optional 8-bit mask of the frame size, non-zero = never tracked. Only our modes use it
  // (the baselines have no such input); scoring is not affected.
  cv::Mat ignore_mask;
  // Stop after this many frames (0 = all). Ground-truth frames after the last processed one are
  // not scored (counted in CompareReport::gt_frames_not_processed), unlike `foeground eval`,
  // which counts a missing prediction as all background.
  int max_frames = 0;
  // Settings of our modes (`mode` is overridden per method) and of the baselines.
  PipelineOptions pipeline;
  BaselineOptions baselines;
  // Speed errors in percent skip frames whose true speed is below this, km/h (as EvalOptions).
  double min_speed_for_percent_kmh = 1.0;
  // Called after each frame with the number of frames processed so far (e.g. a progress bar);
  // may be empty.
  std::function<void(int)> progress;

  // Throws std::invalid_argument naming the field, or the unknown / repeated method.
  void Check() const;
};

// One frame of one method.
struct CompareFrame {
  int frame = 0;
  double ms = 0.0;      // time spent in MaskMethod::Apply
  bool scored = false;  // the frame has ground truth (inside the temporal ROI)
  ConfusionCounts counts;
};

// One row of the table.
struct CompareRow {
  std::string method;  // as requested, e.g. "geometric"
  std::string name;    // MaskMethod::name(), e.g. "foeground-geometric"
  // Pixel counts summed over the scored frames and the CDnet metrics from them (NaN where a
  // denominator is 0, e.g. precision when nothing was ever predicted).
  ConfusionCounts counts;
  CdnetMetrics metrics;
  // Mean wall time (steady_clock) of Apply() over all processed frames, frame 0 included;
  // decoding, scoring and the other methods excluded.
  double ms_per_frame = 0.0;
  double total_ms = 0.0;
  // FOE and speed errors against truth.jsonl, our modes only, frames >= 1 (as `foeground eval`
  // scores frames.jsonl); nullopt for baselines or without truth.jsonl.
  std::optional<EgoMotionEvaluation> ego;
  std::vector<CompareFrame> frames;
};

struct CompareReport {
  bool success = false;
  std::string error;  // set when !success
  std::string input, gt_dir;
  GroundTruthSequence gt;
  cv::Size frame_size;
  int frames_processed = 0;
  int frames_scored = 0;                // processed frames with ground truth, per method
  int frames_without_gt = 0;            // processed frames without a ground-truth mask
  int frames_outside_temporal_roi = 0;  // processed frames with a mask outside temporalROI
  int gt_frames_not_processed = 0;      // ground-truth masks beyond the last processed frame
  bool approximate_camera = false;      // CompareOptions::camera was not given
  Camera camera;                        // the camera our modes used
  std::optional<double> camera_height_m, fps;
  std::vector<CompareRow> rows;  // one per requested method, in the requested order
  std::vector<std::string> notes;
};

// Decodes `source` once and feeds every frame to every method in turn, one frame at a time (no
// frame is kept beyond the methods' own state), scoring each method's mask against the ground
// truth of the same frame index with the CDnet counting of EvaluateMasks (170 / 85 / 50
// ignored per GtReadOptions, ROI and temporal ROI honoured). `input` only labels the report.
// Invalid options throw std::invalid_argument (before any frame is read); unreadable or
// inconsistent inputs (ground truth, frame or mask sizes, decode errors) give success = false.
CompareReport Compare(const CompareOptions& options, FrameSource& source,
                      const std::string& input = "");

// Everything, including per-method per-frame counts and times; NaN metrics become null.
nlohmann::json CompareReportToJson(const CompareReport& report);
// The table: method, F-measure, precision, recall, PWC, ms/frame, FOE and speed errors.
std::string FormatCompareReport(const CompareReport& report);

}  // namespace foeground::eval
