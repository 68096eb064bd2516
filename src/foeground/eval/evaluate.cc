#include "foeground/eval/evaluate.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

namespace foeground::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Ratio(double num, double den) { return den > 0.0 ? num / den : kNaN; }

double FMeasure(double p, double r) {
  if (std::isnan(p) || std::isnan(r)) return kNaN;
  return Ratio(2.0 * p * r, p + r);
}

nlohmann::json Num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json CountsJson(const ConfusionCounts& c) {
  return {{"tp", c.tp}, {"fp", c.fp}, {"tn", c.tn}, {"fn", c.fn}};
}

nlohmann::json MetricsJson(const CdnetMetrics& m) {
  return {{"recall", Num(m.recall)},
          {"specificity", Num(m.specificity)},
          {"fpr", Num(m.fpr)},
          {"fnr", Num(m.fnr)},
          {"pwc", Num(m.pwc)},
          {"precision", Num(m.precision)},
          {"f_measure", Num(m.f_measure)}};
}

std::string Fmt(double v, int decimals = 4) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

}  // namespace

void EvalOptions::Check() const {
  if (pred_dir.empty()) throw std::invalid_argument("pred_dir: must be set");
  if (gt_dir.empty()) throw std::invalid_argument("gt_dir: must be set");
  if (!(min_iou > 0.0 && min_iou <= 1.0)) throw std::invalid_argument("min_iou: must be in (0, 1]");
  if (!(min_speed_for_percent_kmh >= 0.0) || !std::isfinite(min_speed_for_percent_kmh)) {
    throw std::invalid_argument("min_speed_for_percent_kmh: must be a finite value >= 0");
  }
}

MaskEvaluation EvaluateMasks(const PredictionDir& pred, const GroundTruthSequence& gt,
                             const GtReadOptions& read_options) {
  MaskEvaluation e;
  for (const auto& [frame, gt_path] : gt.masks) {
    if (gt.temporal_roi && (frame < gt.temporal_roi->first || frame > gt.temporal_roi->second)) {
      ++e.frames_outside_temporal_roi;
      continue;
    }
    const cv::Mat truth = ReadGroundTruthMask(gt, gt_path, read_options);
    FrameMaskResult r;
    r.frame = frame;
    cv::Mat prediction;
    const auto it = pred.masks.find(frame);
    if (it == pred.masks.end()) {
      r.prediction_missing = true;
      ++e.frames_missing_prediction;
      prediction = cv::Mat::zeros(truth.size(), CV_8U);
    } else {
      prediction = ReadPredictionMask(it->second);
    }
    try {
      r.counts = CountMaskPixels(prediction, truth, gt.roi);
    } catch (const std::invalid_argument& ex) {
      throw std::runtime_error("frame " + std::to_string(frame) + ": " + ex.what());
    }
    r.metrics = ComputeCdnetMetrics(r.counts);
    e.counts += r.counts;
    e.frames.push_back(r);
  }
  for (const auto& entry : pred.masks) e.predictions_without_gt += gt.masks.count(entry.first) == 0;
  e.metrics = ComputeCdnetMetrics(e.counts);
  e.success = true;
  return e;
}

ObjectEvaluation EvaluateObjects(const std::vector<PredictedFrame>& pred,
                                 const std::vector<synth::FrameTruth>& truth, double min_iou) {
  std::map<int, const PredictedFrame*> by_frame;
  for (const PredictedFrame& p : pred) by_frame[p.frame] = &p;
  ObjectEvaluation e;
  for (const synth::FrameTruth& t : truth) {
    if (t.frame < 1) continue;
    std::vector<BoxPx> truths;
    for (const auto& o : t.objects)
      truths.push_back({double(o.x), double(o.y), double(o.w), double(o.h)});
    ++e.frames;
    const auto it = by_frame.find(t.frame);
    if (it == by_frame.end()) {
      ++e.frames_missing_prediction;
      e.fn += static_cast<std::int64_t>(truths.size());
      continue;
    }
    const BoxMatch m = MatchBoxes(it->second->objects, truths, min_iou);
    e.tp += m.tp;
    e.fp += m.fp;
    e.fn += m.fn;
  }
  e.precision = Ratio(e.tp, e.tp + e.fp);
  e.recall = Ratio(e.tp, e.tp + e.fn);
  e.f_measure = FMeasure(e.precision, e.recall);
  e.success = true;
  return e;
}

EgoMotionEvaluation EvaluateEgoMotion(const std::vector<PredictedFrame>& pred,
                                      const std::vector<synth::FrameTruth>& truth,
                                      double min_speed_for_percent_kmh) {
  std::map<int, const synth::FrameTruth*> by_frame;
  for (const auto& t : truth) by_frame[t.frame] = &t;
  EgoMotionEvaluation e;
  std::vector<double> foe_err, speed_err, speed_pct;
  for (const PredictedFrame& p : pred) {
    const auto it = by_frame.find(p.frame);
    if (it == by_frame.end()) continue;
    const synth::FrameTruth& t = *it->second;
    if (p.foe && t.foe) {
      foe_err.push_back((*p.foe - *t.foe).norm());
    } else if (t.foe) {
      ++e.foe_pred_null_truth_not;
    } else if (p.foe) {
      ++e.foe_truth_null_pred_not;
    }
    if (p.speed_kmh && t.speed_kmh) {
      const double err = std::abs(*p.speed_kmh - *t.speed_kmh);
      speed_err.push_back(err);
      if (*t.speed_kmh >= min_speed_for_percent_kmh && *t.speed_kmh > 0.0) {
        speed_pct.push_back(100.0 * err / *t.speed_kmh);
      }
    } else if (t.speed_kmh) {
      ++e.speed_pred_null_truth_not;
    }
  }
  e.foe_frames = static_cast<int>(foe_err.size());
  e.foe_median_px = Quantile(foe_err, 0.5);
  e.foe_p90_px = Quantile(foe_err, 0.9);
  double sum = 0.0;
  for (double v : foe_err) sum += v;
  e.foe_mean_px = foe_err.empty() ? kNaN : sum / foe_err.size();
  e.speed_frames = static_cast<int>(speed_err.size());
  e.speed_median_abs_kmh = Quantile(speed_err, 0.5);
  e.speed_percent_frames = static_cast<int>(speed_pct.size());
  e.speed_median_abs_percent = Quantile(speed_pct, 0.5);
  e.success = true;
  return e;
}

VectorEvaluation EvaluateVectors(const std::vector<LabelledVector>& vectors,
                                 const GroundTruthSequence& gt, const GtReadOptions& read_options) {
  VectorEvaluation e;
  std::map<int, cv::Mat> cache;  // vectors.csv is grouped by frame; keep the masks seen
  for (const LabelledVector& v : vectors) {
    ++e.vectors;
    const auto path = gt.masks.find(v.frame);
    if (path == gt.masks.end()) {
      ++e.skipped_no_gt;
      continue;
    }
    auto it = cache.find(v.frame);
    if (it == cache.end()) {
      if (cache.size() > 4) cache.clear();
      it = cache.emplace(v.frame, ReadGroundTruthMask(gt, path->second, read_options)).first;
    }
    const cv::Mat& mask = it->second;
    const long x = std::lround(v.p1.x()), y = std::lround(v.p1.y());
    if (x < 0 || y < 0 || x >= mask.cols || y >= mask.rows ||
        (!gt.roi.empty() && gt.roi.size() == mask.size() && gt.roi.at<unsigned char>(y, x) == 0)) {
      ++e.skipped_outside;
      continue;
    }
    const unsigned char g = mask.at<unsigned char>(y, x);
    if (g == kGtIgnore) {
      ++e.skipped_ignored;
      continue;
    }
    ++e.scored;
    const bool truth = g == kGtForeground;
    const bool moving = v.label == VectorLabel::kMoving;
    if (truth) {
      moving ? ++e.counts.tp : ++e.counts.fn;
    } else {
      moving ? ++e.counts.fp : ++e.counts.tn;
    }
  }
  e.precision = Ratio(e.counts.tp, e.counts.tp + e.counts.fp);
  e.recall = Ratio(e.counts.tp, e.counts.tp + e.counts.fn);
  e.f_measure = FMeasure(e.precision, e.recall);
  e.success = true;
  return e;
}

EvalReport Evaluate(const EvalOptions& options) {
  options.Check();
  EvalReport r;
  r.pred_dir = options.pred_dir;
  r.gt_dir = options.gt_dir;
  r.min_iou = options.min_iou;
  try {
    r.gt = FindGroundTruth(options.gt_dir);
    const PredictionDir pred = FindPrediction(options.pred_dir);
    if (pred.masks.empty()) r.notes.push_back("no prediction masks (masks/%06d.png) found");
    r.masks = EvaluateMasks(pred, r.gt, options.gt_read);
    std::vector<synth::FrameTruth> truth;
    if (!r.gt.truth_path.empty()) truth = synth::ReadTruthJsonl(r.gt.truth_path);
    std::vector<PredictedFrame> frames;
    if (!pred.frames_jsonl.empty()) frames = ReadPredictedFrames(pred.frames_jsonl);
    if (r.gt.truth_path.empty()) {
      r.notes.push_back("no truth.jsonl next to the ground truth: objects and ego-motion skipped");
    } else if (pred.frames_jsonl.empty()) {
      r.notes.push_back("no frames.jsonl in the prediction: objects and ego-motion skipped");
    } else {
      r.objects = EvaluateObjects(frames, truth, options.min_iou);
      r.ego = EvaluateEgoMotion(frames, truth, options.min_speed_for_percent_kmh);
    }
    if (pred.vectors_csv.empty()) {
      r.notes.push_back("no vectors.csv in the prediction: vector labels skipped");
    } else {
      r.vectors = EvaluateVectors(ReadVectorsCsv(pred.vectors_csv), r.gt, options.gt_read);
    }
    r.success = true;
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  return r;
}

void AddEgoMotionJson(const EgoMotionEvaluation& e, nlohmann::json* j) {
  (*j)["foe"] = {{"frames", e.foe_frames},
                 {"median_px", Num(e.foe_median_px)},
                 {"p90_px", Num(e.foe_p90_px)},
                 {"mean_px", Num(e.foe_mean_px)},
                 {"pred_null_truth_not", e.foe_pred_null_truth_not},
                 {"truth_null_pred_not", e.foe_truth_null_pred_not}};
  (*j)["speed"] = {{"frames", e.speed_frames},
                   {"median_abs_kmh", Num(e.speed_median_abs_kmh)},
                   {"percent_frames", e.speed_percent_frames},
                   {"median_abs_percent", Num(e.speed_median_abs_percent)},
                   {"pred_null_truth_not", e.speed_pred_null_truth_not}};
}

nlohmann::json GroundTruthToJson(const GroundTruthSequence& gt) {
  return {
      {"format", GtFormatName(gt.format)},
      {"image_dir", gt.image_dir},
      {"file_index_offset", gt.file_index_offset},
      {"frames", gt.masks.size()},
      {"roi", gt.roi_path.empty() ? nlohmann::json(nullptr) : nlohmann::json(gt.roi_path)},
      {"temporal_roi", gt.temporal_roi
                           ? nlohmann::json({gt.temporal_roi->first, gt.temporal_roi->second})
                           : nlohmann::json(nullptr)},
      {"truth", gt.truth_path.empty() ? nlohmann::json(nullptr) : nlohmann::json(gt.truth_path)}};
}

nlohmann::json ReportToJson(const EvalReport& r) {
  nlohmann::json j;
  j["success"] = r.success;
  if (!r.success) j["error"] = r.error;
  j["pred_dir"] = r.pred_dir;
  j["gt_dir"] = r.gt_dir;
  j["min_iou"] = r.min_iou;
  j["ground_truth"] = GroundTruthToJson(r.gt);
  nlohmann::json per_frame = nlohmann::json::array();
  for (const FrameMaskResult& f : r.masks.frames) {
    per_frame.push_back({{"frame", f.frame},
                         {"prediction_missing", f.prediction_missing},
                         {"counts", CountsJson(f.counts)},
                         {"metrics", MetricsJson(f.metrics)}});
  }
  j["masks"] = {{"frames_evaluated", r.masks.frames.size()},
                {"frames_missing_prediction", r.masks.frames_missing_prediction},
                {"predictions_without_gt", r.masks.predictions_without_gt},
                {"frames_outside_temporal_roi", r.masks.frames_outside_temporal_roi},
                {"counts", CountsJson(r.masks.counts)},
                {"metrics", MetricsJson(r.masks.metrics)},
                {"per_frame", per_frame}};
  if (r.objects) {
    const ObjectEvaluation& o = *r.objects;
    j["objects"] = {{"frames", o.frames},
                    {"frames_missing_prediction", o.frames_missing_prediction},
                    {"tp", o.tp},
                    {"fp", o.fp},
                    {"fn", o.fn},
                    {"precision", Num(o.precision)},
                    {"recall", Num(o.recall)},
                    {"f_measure", Num(o.f_measure)}};
  }
  if (r.ego) {
    const EgoMotionEvaluation& e = *r.ego;
    AddEgoMotionJson(e, &j);
  }
  if (r.vectors) {
    const VectorEvaluation& v = *r.vectors;
    j["vectors"] = {{"vectors", v.vectors},
                    {"scored", v.scored},
                    {"skipped_no_gt", v.skipped_no_gt},
                    {"skipped_outside", v.skipped_outside},
                    {"skipped_ignored", v.skipped_ignored},
                    {"counts", CountsJson(v.counts)},
                    {"precision", Num(v.precision)},
                    {"recall", Num(v.recall)},
                    {"f_measure", Num(v.f_measure)}};
  }
  j["notes"] = r.notes;
  return j;
}

std::string FormatReport(const EvalReport& r) {
  std::ostringstream out;
  if (!r.success) {
    out << "evaluation failed: " << r.error << "\n";
    return out.str();
  }
  out << "prediction:   " << r.pred_dir << "\n";
  out << "ground truth: " << r.gt.image_dir << " (" << GtFormatName(r.gt.format) << ", "
      << r.gt.masks.size() << " masks, file number = frame + " << r.gt.file_index_offset << ")";
  if (!r.gt.roi_path.empty()) out << ", ROI " << r.gt.roi_path;
  if (r.gt.temporal_roi) {
    out << ", temporal ROI frames " << r.gt.temporal_roi->first << ".."
        << r.gt.temporal_roi->second;
  }
  out << "\n\n";
  const MaskEvaluation& m = r.masks;
  out << "Masks: " << m.frames.size() << " frames evaluated, " << m.frames_missing_prediction
      << " without a prediction (counted as all background), " << m.predictions_without_gt
      << " predictions without ground truth (ignored)\n";
  out << "  TP " << m.counts.tp << "  FP " << m.counts.fp << "  TN " << m.counts.tn << "  FN "
      << m.counts.fn << "\n";
  out << "  Recall  Specificity  FPR     FNR     PWC      Precision  F-measure\n";
  char line[200];
  std::snprintf(line, sizeof(line), "  %-7s %-12s %-7s %-7s %-8s %-10s %s\n",
                Fmt(m.metrics.recall).c_str(), Fmt(m.metrics.specificity).c_str(),
                Fmt(m.metrics.fpr).c_str(), Fmt(m.metrics.fnr).c_str(),
                Fmt(m.metrics.pwc, 3).c_str(), Fmt(m.metrics.precision).c_str(),
                Fmt(m.metrics.f_measure).c_str());
  out << line;
  if (r.objects) {
    const ObjectEvaluation& o = *r.objects;
    out << "\nObjects (IoU >= " << Fmt(r.min_iou, 2) << ", greedy one-to-one): " << o.frames
        << " frames (" << o.frames_missing_prediction << " missing from frames.jsonl)\n";
    out << "  TP " << o.tp << "  FP " << o.fp << "  FN " << o.fn << "  precision "
        << Fmt(o.precision) << "  recall " << Fmt(o.recall) << "  F " << Fmt(o.f_measure) << "\n";
  }
  if (r.ego) {
    const EgoMotionEvaluation& e = *r.ego;
    out << "\nFOE error: median " << Fmt(e.foe_median_px, 2) << " px, 90th percentile "
        << Fmt(e.foe_p90_px, 2) << " px, mean " << Fmt(e.foe_mean_px, 2) << " px over "
        << e.foe_frames
        << " frames; predicted null where truth is not: " << e.foe_pred_null_truth_not
        << "; truth null where predicted: " << e.foe_truth_null_pred_not << "\n";
    out << "Speed error: median " << Fmt(e.speed_median_abs_kmh, 2) << " km/h over "
        << e.speed_frames << " frames, median " << Fmt(e.speed_median_abs_percent, 1) << " % over "
        << e.speed_percent_frames << " frames; predicted null: " << e.speed_pred_null_truth_not
        << "\n";
  }
  if (r.vectors) {
    const VectorEvaluation& v = *r.vectors;
    out << "\nVector labels vs true mask at (x1, y1): " << v.scored << " of " << v.vectors
        << " scored (skipped: " << v.skipped_ignored << " unknown-band, " << v.skipped_outside
        << " outside image/ROI, " << v.skipped_no_gt << " no ground truth)\n";
    out << "  moving: TP " << v.counts.tp << "  FP " << v.counts.fp << "  FN " << v.counts.fn
        << "  TN " << v.counts.tn << "  precision " << Fmt(v.precision) << "  recall "
        << Fmt(v.recall) << "  F " << Fmt(v.f_measure) << "\n";
  }
  for (const std::string& n : r.notes) out << "note: " << n << "\n";
  return out.str();
}

}  // namespace foeground::eval
