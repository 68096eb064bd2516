#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "foeground/core/camera.h"
#include "foeground/detect/frame_result.h"
#include "foeground/detect/geometric_classifier.h"
#include "foeground/detect/paper_classifier.h"
#include "foeground/detect/pipeline.h"

namespace foeground {

// The classifier without our tracker: for a SLAM / VO front end that already tracks points and
// wants to know which sit on independently moving objects. It builds, per frame pair, exactly
// the std::vector<FlowVector> that Pipeline builds from its own tracker and hands it to the same
// PaperClassifier / GeometricClassifier (one classifier, two front doors): given the tracks
// `foeground run` produced, the labels are run's labels.
//
// No images: geometric mode runs with dense masks off (they shape only the mask, never the
// labels), paper mode needs none.
struct TrackClassifierOptions {
  DetectionMode mode = DetectionMode::kGeometric;
  PaperClassifierOptions paper;
  // `dense` is ignored (forced off): there are no images.
  GeometricClassifierOptions geometric;
  // Whole-sequence classification (ClassifyTrackSequence) may use each track's future: after
  // the causal pass, every vector of a track gets the track's mean p_moving over its whole
  // length and the label that mean implies (see SmoothOverTracks). Causal (false) by default:
  // a frame's labels then depend on frames <= that frame only.
  bool offline = false;

  // Throws std::invalid_argument naming the field.
  void Check() const;
};

// One tracked point in one frame: pixel position in the input (distorted) image, (0, 0) the
// centre of the top-left pixel.
struct TrackObservation {
  std::int64_t track_id = -1;
  Eigen::Vector2d p = Eigen::Vector2d::Zero();
  // Optional: the shape of this position's uncertainty relative to an isotropic corner's, as
  // FlowVector::aperture (lambda_max(G) G^-1 of the tracking window's structure tensor G;
  // symmetric positive definite). It becomes the aperture of the vector that ends here. The
  // identity (the default) when the front end does not know it.
  Eigen::Matrix2d aperture = Eigen::Matrix2d::Identity();
};

// Whether `aperture` is one a TrackObservation may carry: finite, symmetric, positive definite.
inline bool IsValidAperture(const Eigen::Matrix2d& aperture) {
  const Eigen::Matrix2d& a = aperture;
  return a.allFinite() && a(0, 1) == a(1, 0) && a(0, 0) > 0.0 &&
         a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0) > 0.0;
}

// All tracked points of one frame.
struct TrackFrame {
  int frame = 0;
  std::vector<TrackObservation> points;
};

// Causal, frame-by-frame classification of externally tracked points.
class TrackClassifier {
 public:
  // camera: intrinsics and distortion of the input image; camera_height_m / fps: nullopt if
  // unknown (labels are still computed, speed is not); image_size: size of the input images.
  TrackClassifier(const Camera& camera, std::optional<double> camera_height_m,
                  std::optional<double> fps, cv::Size image_size,
                  const TrackClassifierOptions& options);
  ~TrackClassifier();

  // Feeds the points of `frame` (frames strictly increasing; a frame number may be skipped).
  // The vectors are the tracks with a point both here and at frame - 1, in the order of
  // `points`; a track missing at frame - 1 (a gap, or a skipped frame) gets no vector this
  // frame and starts again from here. Returns the classification of those vectors (result.
  // vectors / labels / p_moving, one per vector, plus FOE, speed, ...) with frame_index =
  // frame. The first frame fed (or the first after Reset) has no vectors and is not
  // classified: its result has no vectors and note "first frame: no flow", as in Pipeline.
  // Throws std::invalid_argument for a frame not after the previous one, a duplicate
  // track_id within the frame, a non-finite position, or an aperture that is not a finite
  // symmetric positive definite matrix.
  FrameResult AddFrame(int frame, const std::vector<TrackObservation>& points);

  // Forgets the previous frame and all temporal state.
  void Reset();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Classifies a whole sequence: one result per entry of `frames` (frames strictly increasing),
// the causal pass of TrackClassifier, then SmoothOverTracks when options.offline.
std::vector<FrameResult> ClassifyTrackSequence(const Camera& camera,
                                               std::optional<double> camera_height_m,
                                               std::optional<double> fps, cv::Size image_size,
                                               const TrackClassifierOptions& options,
                                               const std::vector<TrackFrame>& frames);

// The offline pass: a track is one physical point, so it is either on a moving object or not
// for its whole visible life. Every vector of a track gets p_moving = the mean of the causal
// p_moving over the track's non-outlier vectors, and label moving when that mean is > 0.5,
// static otherwise. This removes per-frame flicker and the causal pass's start-up delay (the
// temporal evidence needs a few frames to switch a new track on). Vectors labelled outlier
// (no usable direction: near the FOE, no FOE) keep that label, since it states that the vector
// carried no evidence, but take the track's p_moving; a track with no non-outlier vector is
// left unchanged.
void SmoothOverTracks(std::vector<FrameResult>* results);

// One frame pair of bare correspondences p0[i] (frame t-1) -> p1[i] (frame t), input-image
// pixels. A single pair has no history: geometric mode's temporal evidence sees one frame.
// Throws std::invalid_argument when the sizes differ or a position is not finite.
FrameResult ClassifyCorrespondences(const Camera& camera, std::optional<double> camera_height_m,
                                    std::optional<double> fps, cv::Size image_size,
                                    const TrackClassifierOptions& options,
                                    const std::vector<Eigen::Vector2d>& p0,
                                    const std::vector<Eigen::Vector2d>& p1);

}  // namespace foeground
