#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "foeground/eval/metrics.h"
#include "foeground/eval/sequences.h"
#include "foeground/synth/truth.h"

namespace foeground::eval {

struct EvalOptions {
  // Detector output directory (frames.jsonl, vectors.csv, masks/).
  std::string pred_dir;
  // Ground truth: see FindGroundTruth.
  std::string gt_dir;
  // Minimum intersection-over-union for a predicted box to match a true one.
  double min_iou = 0.5;
  // Speed errors in percent skip frames whose true speed is below this, km/h (the ratio
  // explodes near standstill).
  double min_speed_for_percent_kmh = 1.0;
  GtReadOptions gt_read;

  // Throws std::invalid_argument naming the field.
  void Check() const;
};

struct FrameMaskResult {
  int frame = 0;
  bool prediction_missing = false;  // counted as an all-background prediction
  ConfusionCounts counts;
  CdnetMetrics metrics;
};

struct MaskEvaluation {
  bool success = false;
  ConfusionCounts counts;  // summed over the evaluated frames
  CdnetMetrics metrics;    // from the summed counts (CDnet's per-sequence figures)
  std::vector<FrameMaskResult> frames;
  int frames_missing_prediction = 0;
  int predictions_without_gt = 0;  // prediction masks for frames without ground truth
  int frames_outside_temporal_roi = 0;
};

// Scores every ground-truth frame (inside the temporal ROI) against the prediction mask of
// the same frame index. Throws std::runtime_error on unreadable or mismatched files.
MaskEvaluation EvaluateMasks(const PredictionDir& pred, const GroundTruthSequence& gt,
                             const GtReadOptions& read_options = GtReadOptions());

struct ObjectEvaluation {
  bool success = false;
  int frames = 0;                     // truth frames >= 1 scored
  int frames_missing_prediction = 0;  // of those, absent from frames.jsonl (all truths missed)
  std::int64_t tp = 0, fp = 0, fn = 0;
  double precision = 0.0, recall = 0.0, f_measure = 0.0;  // NaN when undefined
};

// Per frame greedy IoU matching (MatchBoxes) of predicted against true boxes, frames >= 1
// (the detector reports nothing for frame 0).
ObjectEvaluation EvaluateObjects(const std::vector<PredictedFrame>& pred,
                                 const std::vector<synth::FrameTruth>& truth, double min_iou);

struct EgoMotionEvaluation {
  bool success = false;
  int foe_frames = 0;  // both FOEs non-null
  double foe_median_px = 0.0, foe_p90_px = 0.0, foe_mean_px = 0.0;
  int foe_pred_null_truth_not = 0;
  int foe_truth_null_pred_not = 0;
  int speed_frames = 0;  // both speeds non-null
  double speed_median_abs_kmh = 0.0;
  int speed_percent_frames = 0;  // of those, true speed >= min_speed_for_percent_kmh
  double speed_median_abs_percent = 0.0;
  int speed_pred_null_truth_not = 0;
};

// FOE and speed errors over the frames present in both files.
EgoMotionEvaluation EvaluateEgoMotion(const std::vector<PredictedFrame>& pred,
                                      const std::vector<synth::FrameTruth>& truth,
                                      double min_speed_for_percent_kmh);

struct VectorEvaluation {
  bool success = false;
  std::int64_t vectors = 0;          // rows in vectors.csv
  std::int64_t scored = 0;           // compared against the true mask
  std::int64_t skipped_no_gt = 0;    // frame has no ground-truth mask
  std::int64_t skipped_outside = 0;  // (x1, y1) outside the image or the ROI
  std::int64_t skipped_ignored = 0;  // ground truth 170 / 85 / 50 at (x1, y1)
  // Positive = label "moving"; truth positive = ground-truth foreground at (x1, y1).
  ConfusionCounts counts;
  double precision = 0.0, recall = 0.0, f_measure = 0.0;
};

// Labels scored against the true mask at the vector's end point (x1, y1), rounded to the
// nearest pixel. "static" and "outlier" both count as "not moving".
VectorEvaluation EvaluateVectors(const std::vector<LabelledVector>& vectors,
                                 const GroundTruthSequence& gt,
                                 const GtReadOptions& read_options = GtReadOptions());

struct EvalReport {
  bool success = false;
  std::string error;  // set when !success
  std::string pred_dir, gt_dir;
  double min_iou = 0.5;  // the threshold the objects were matched with
  GroundTruthSequence gt;
  MaskEvaluation masks;
  std::optional<ObjectEvaluation> objects;  // needs truth.jsonl and frames.jsonl
  std::optional<EgoMotionEvaluation> ego;   // needs truth.jsonl and frames.jsonl
  std::optional<VectorEvaluation> vectors;  // needs vectors.csv
  std::vector<std::string> notes;           // what was skipped and why
};

// Runs every evaluation the inputs allow. Invalid options throw std::invalid_argument;
// unreadable or inconsistent inputs give success = false with the error.
EvalReport Evaluate(const EvalOptions& options);

// Everything, including per-frame mask values; NaN metrics become null.
// Where the ground truth came from (format, folder, numbering offset, ROI, truth.jsonl); shared by
// eval and compare reports.
nlohmann::json GroundTruthToJson(const GroundTruthSequence& gt);

// The "foe" and "speed" members of a report (eval and compare write the same ones).
void AddEgoMotionJson(const EgoMotionEvaluation& e, nlohmann::json* j);

nlohmann::json ReportToJson(const EvalReport& report);
// A human-readable summary table.
std::string FormatReport(const EvalReport& report);

}  // namespace foeground::eval
