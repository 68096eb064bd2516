#include "foeground/detect/paper_classifier.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "foeground/core/stopwatch.h"
#include "foeground/detect/mask_ops.h"
#include "foeground/estimators/statistics.h"

namespace foeground {
namespace {

// FOE in input-image pixels. Lens distortion polynomials are only valid near the image; far
// outside it they fold back, so an FOE that does not survive the round trip is reported in ideal
// coordinates (the difference there is irrelevant to a user).
Eigen::Vector2d FoeToImage(const Camera& camera, const Eigen::Vector2d& ideal) {
  if (!camera.HasDistortion()) return ideal;
  const Eigen::Vector2d d = camera.DistortPixel(ideal);
  if (!d.allFinite() || (camera.UndistortPixel(d) - ideal).norm() > 0.5) return ideal;
  return d;
}

}  // namespace

void PaperClassifierOptions::Check() const {
  foe.Check();
  model.Check();
  if (num_scale_samples < 1) {
    throw std::invalid_argument("PaperClassifierOptions.num_scale_samples must be >= 1");
  }
  if (!(min_model_flow_px >= 0.0)) {
    throw std::invalid_argument("PaperClassifierOptions.min_model_flow_px must be >= 0");
  }
  if (!(moving_absolute_px > 0.0)) {
    throw std::invalid_argument("PaperClassifierOptions.moving_absolute_px must be > 0");
  }
  if (!(moving_relative > 0.0)) {
    throw std::invalid_argument("PaperClassifierOptions.moving_relative must be > 0");
  }
  if (mask_radius_px < 1) {
    throw std::invalid_argument("PaperClassifierOptions.mask_radius_px must be >= 1");
  }
  if (min_object_vectors < 1) {
    throw std::invalid_argument("PaperClassifierOptions.min_object_vectors must be >= 1");
  }
}

PaperClassifier::PaperClassifier(const Camera& camera, std::optional<double> camera_height_m,
                                 std::optional<double> fps, cv::Size image_size,
                                 const PaperClassifierOptions& options)
    : camera_(camera), height_m_(camera_height_m), fps_(fps), size_(image_size), options_(options) {
  options_.Check();
  camera_.Check();
  if (size_.width <= 0 || size_.height <= 0) {
    throw std::invalid_argument("PaperClassifier: image size must be positive");
  }
}

FrameResult PaperClassifier::Classify(const std::vector<FlowVector>& vectors,
                                      PaperClassifierReport* report) const {
  Stopwatch watch;
  FrameResult result;
  result.vectors = vectors;
  result.mask = cv::Mat::zeros(size_, CV_8UC1);
  const size_t n = vectors.size();
  // No evidence of motion = not moving: the documented degenerate labelling.
  result.labels.assign(n, VectorLabel::kStatic);

  std::vector<Eigen::Vector2d> p0(n), p1(n);
  for (size_t i = 0; i < n; ++i) {
    p0[i] = vectors[i].p0;
    p1[i] = vectors[i].p1;
  }
  p0 = camera_.UndistortPixels(p0);
  p1 = camera_.UndistortPixels(p1);

  PaperClassifierReport local;
  PaperClassifierReport& rep = report ? *report : local;
  rep.foe = EstimateFoe(p0, p1, options_.foe);
  rep.timings = ClassifierTimings();
  rep.timings.ego_motion_ms = watch.LapMs();
  // Every exit below goes through the mask; the time before it is classification.
  auto mask = [&]() {
    rep.timings.classification_ms = watch.LapMs();
    MaskFromMovingVectors(result.vectors, result.labels, options_.mask_radius_px,
                          options_.min_object_vectors, &result);
    rep.timings.masks_ms = watch.LapMs();
  };
  if (!rep.foe.success) {
    result.note = "no FOE: " + rep.foe.failure_reason;
    mask();
    return result;
  }
  for (size_t i = 0; i < n; ++i) {
    if (rep.foe.used[i] && !rep.foe.inlier[i]) result.labels[i] = VectorLabel::kOutlier;
  }
  result.foe_ideal = rep.foe.foe;
  result.foe = FoeToImage(camera_, rep.foe.foe);
  result.contracting = rep.foe.contracting;

  // The model needs a height and fps only for its absolute scale (see header).
  const double height = height_m_.value_or(1.0);
  const double fps = fps_.value_or(25.0);
  rep.model = SimulateGroundFlowModel(camera_, size_.width, size_.height, rep.foe.foe,
                                      rep.foe.contracting, height, fps, options_.model);
  if (!rep.model.success) {
    result.note = "no ground-flow model: " + rep.model.failure_reason;
    mask();
    return result;
  }

  // Uniform sampling of the vectors for the scale (paper Sec. 3), median of ratios.
  std::vector<size_t> candidates;
  std::vector<double> model_flow(n, 0.0);
  std::vector<bool> below(n, false);
  for (size_t i = 0; i < n; ++i) {
    model_flow[i] = std::max(0.0, rep.model.Predict(p0[i]));
    below[i] = rep.model.plane.BelowHorizonPx(camera_, p0[i]) > 0.0;
    if (!rep.foe.inlier[i] || !below[i]) continue;
    if (model_flow[i] < options_.min_model_flow_px) continue;
    candidates.push_back(i);
  }
  if (candidates.empty()) {
    result.note = "no flow vectors on the road below the horizon: no scale";
    mask();
    return result;
  }
  std::mt19937 rng(options_.sampling_seed);
  const size_t k = std::min(candidates.size(), static_cast<size_t>(options_.num_scale_samples));
  // Partial Fisher-Yates: the first k entries become a uniform sample without replacement.
  for (size_t i = 0; i < k; ++i) {
    const size_t j = i + rng() % (candidates.size() - i);
    std::swap(candidates[i], candidates[j]);
  }
  std::vector<double> ratios(k);
  for (size_t s = 0; s < k; ++s) {
    const size_t i = candidates[s];
    ratios[s] = (p1[i] - p0[i]).norm() / model_flow[i];
  }
  rep.num_scale_samples = static_cast<int>(k);
  const double scale = Median(ratios);
  result.flow_scale = scale;
  if (height_m_ && fps_) {
    result.speed_kmh = scale * options_.model.reference_speed_kmh;
  } else {
    result.note = height_m_ ? "no fps: speed unknown" : "no camera height: speed unknown";
  }

  for (size_t i = 0; i < n; ++i) {
    if (result.labels[i] == VectorLabel::kOutlier) continue;
    if (!below[i] && !options_.classify_above_horizon) continue;
    const double expected = scale * model_flow[i];
    const double observed = (p1[i] - p0[i]).norm();
    const double deviation = std::abs(observed - expected);
    if (deviation > options_.moving_absolute_px &&
        deviation > options_.moving_relative * expected) {
      result.labels[i] = VectorLabel::kMoving;
    }
  }
  mask();
  return result;
}

void MaskFromMovingVectors(const std::vector<FlowVector>& vectors,
                           const std::vector<VectorLabel>& labels, int radius_px,
                           int min_object_vectors, FrameResult* result) {
  if (result->p_moving.size() != labels.size()) {
    result->p_moving.assign(labels.size(), 0.0);
    for (size_t i = 0; i < labels.size(); ++i) {
      result->p_moving[i] = labels[i] == VectorLabel::kMoving ? 1.0 : 0.0;
    }
  }
  if (result->mask.empty()) return;
  result->mask.setTo(0);
  result->objects.clear();
  std::vector<cv::Point> ends;
  for (size_t i = 0; i < vectors.size(); ++i) {
    if (labels[i] != VectorLabel::kMoving) continue;
    const cv::Point p(cvRound(vectors[i].p1.x()), cvRound(vectors[i].p1.y()));
    cv::circle(result->mask, p, radius_px, 255, cv::FILLED);
    ends.push_back(p);
  }
  if (ends.empty()) return;
  // The mask's bounding box only (detect/mask_ops.h): the same components as over the frame.
  BoxedComponents components;
  LabelComponentsInBox(result->mask, &components);
  const int num = components.count;
  std::vector<int> count(num, 0);
  for (const cv::Point& p : ends) ++count[components.LabelAt(p)];
  for (int c = 1; c < num; ++c) {
    if (count[c] < min_object_vectors) continue;
    DetectedObject o;
    o.box = components.Bounds(c);
    o.num_vectors = count[c];
    result->objects.push_back(o);
  }
}

}  // namespace foeground
