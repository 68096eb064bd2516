#include "foeground/detect/track_classifier.h"

#include <stdexcept>
#include <string>
#include <unordered_map>
#include <unordered_set>

namespace foeground {

void TrackClassifierOptions::Check() const {
  if (mode == DetectionMode::kPaper) paper.Check();
  if (mode == DetectionMode::kGeometric) geometric.Check();
}

struct TrackClassifier::Impl {
  cv::Size size;
  std::unique_ptr<PaperClassifier> paper;
  std::unique_ptr<GeometricClassifier> geometric;
  // Positions of the previous frame's points by track id.
  std::unordered_map<std::int64_t, Eigen::Vector2d> previous, current;
  int previous_frame = 0;
  bool have_previous = false;
};

TrackClassifier::TrackClassifier(const Camera& camera, std::optional<double> camera_height_m,
                                 std::optional<double> fps, cv::Size image_size,
                                 const TrackClassifierOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.Check();
  if (image_size.width <= 0 || image_size.height <= 0) {
    throw std::invalid_argument("image_size: must be positive");
  }
  impl_->size = image_size;
  // Constructed exactly as Pipeline constructs them, so that both front doors classify alike.
  if (options.mode == DetectionMode::kPaper) {
    impl_->paper =
        std::make_unique<PaperClassifier>(camera, camera_height_m, fps, image_size, options.paper);
  } else {
    GeometricClassifierOptions g = options.geometric;
    g.dense = false;
    impl_->geometric =
        std::make_unique<GeometricClassifier>(camera, camera_height_m, fps, image_size, g);
  }
}

TrackClassifier::~TrackClassifier() = default;

void TrackClassifier::Reset() {
  impl_->previous.clear();
  impl_->have_previous = false;
  if (impl_->geometric) impl_->geometric->Reset();
}

FrameResult TrackClassifier::AddFrame(int frame, const std::vector<TrackObservation>& points) {
  Impl& s = *impl_;
  if (s.have_previous && frame <= s.previous_frame) {
    throw std::invalid_argument("frame " + std::to_string(frame) + " is not after frame " +
                                std::to_string(s.previous_frame));
  }
  s.current.clear();
  s.current.reserve(points.size());
  for (const TrackObservation& o : points) {
    if (!o.p.allFinite()) {
      throw std::invalid_argument("frame " + std::to_string(frame) + ", track " +
                                  std::to_string(o.track_id) + ": position is not finite");
    }
    if (!IsValidAperture(o.aperture)) {
      throw std::invalid_argument("frame " + std::to_string(frame) + ", track " +
                                  std::to_string(o.track_id) +
                                  ": aperture is not a finite symmetric positive definite matrix");
    }
    if (!s.current.emplace(o.track_id, o.p).second) {
      throw std::invalid_argument("frame " + std::to_string(frame) + ": track " +
                                  std::to_string(o.track_id) + " appears twice");
    }
  }
  // Vectors from frame - 1 only: across a missing frame the displacement is two frames' worth,
  // which neither classifier's model (one frame of ego-motion) describes.
  std::vector<FlowVector> vectors;
  const bool consecutive = s.have_previous && s.previous_frame == frame - 1;
  if (consecutive) {
    vectors.reserve(points.size());
    for (const TrackObservation& o : points) {
      const auto it = s.previous.find(o.track_id);
      if (it == s.previous.end()) continue;
      FlowVector v;
      v.track_id = o.track_id;
      v.p0 = it->second;
      v.p1 = o.p;
      v.aperture = o.aperture;
      vectors.push_back(v);
    }
  }

  FrameResult result;
  if (!s.have_previous) {
    // As Pipeline::Process does for its first frame.
    result.mask = cv::Mat::zeros(s.size, CV_8UC1);
    result.note = "first frame: no flow";
  } else if (s.paper) {
    result = s.paper->Classify(vectors);
  } else {
    result = s.geometric->Classify(frame, vectors, cv::Mat(), cv::Mat());
  }
  result.frame_index = frame;
  std::swap(s.previous, s.current);
  s.previous_frame = frame;
  s.have_previous = true;
  return result;
}

std::vector<FrameResult> ClassifyTrackSequence(const Camera& camera,
                                               std::optional<double> camera_height_m,
                                               std::optional<double> fps, cv::Size image_size,
                                               const TrackClassifierOptions& options,
                                               const std::vector<TrackFrame>& frames) {
  TrackClassifier classifier(camera, camera_height_m, fps, image_size, options);
  std::vector<FrameResult> results;
  results.reserve(frames.size());
  for (const TrackFrame& f : frames) results.push_back(classifier.AddFrame(f.frame, f.points));
  if (options.offline) SmoothOverTracks(&results);
  return results;
}

void SmoothOverTracks(std::vector<FrameResult>* results) {
  struct Sum {
    double p = 0.0;
    int n = 0;
  };
  std::unordered_map<std::int64_t, Sum> sums;
  for (const FrameResult& r : *results) {
    for (size_t i = 0; i < r.vectors.size(); ++i) {
      if (r.labels[i] == VectorLabel::kOutlier) continue;
      Sum& s = sums[r.vectors[i].track_id];
      s.p += r.p_moving[i];
      ++s.n;
    }
  }
  for (FrameResult& r : *results) {
    for (size_t i = 0; i < r.vectors.size(); ++i) {
      const auto it = sums.find(r.vectors[i].track_id);
      if (it == sums.end()) continue;  // only outlier vectors: nothing to go by
      const double mean = it->second.p / it->second.n;
      r.p_moving[i] = mean;
      if (r.labels[i] != VectorLabel::kOutlier) {
        r.labels[i] = mean > 0.5 ? VectorLabel::kMoving : VectorLabel::kStatic;
      }
    }
  }
}

FrameResult ClassifyCorrespondences(const Camera& camera, std::optional<double> camera_height_m,
                                    std::optional<double> fps, cv::Size image_size,
                                    const TrackClassifierOptions& options,
                                    const std::vector<Eigen::Vector2d>& p0,
                                    const std::vector<Eigen::Vector2d>& p1) {
  if (p0.size() != p1.size()) {
    throw std::invalid_argument("p0 and p1: sizes differ (" + std::to_string(p0.size()) + " vs " +
                                std::to_string(p1.size()) + ")");
  }
  // Two frames of one classifier: the frame numbers are arbitrary, the track ids the indices.
  TrackClassifier classifier(camera, camera_height_m, fps, image_size, options);
  std::vector<TrackObservation> a(p0.size()), b(p1.size());
  for (size_t i = 0; i < p0.size(); ++i) {
    a[i] = {static_cast<std::int64_t>(i), p0[i]};
    b[i] = {static_cast<std::int64_t>(i), p1[i]};
  }
  classifier.AddFrame(0, a);
  return classifier.AddFrame(1, b);
}

}  // namespace foeground
