#pragma once

#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "foeground/core/camera.h"
#include "foeground/detect/frame_result.h"
#include "foeground/detect/stage_timings.h"
#include "foeground/estimators/foe_estimator.h"
#include "foeground/geometry/ground_plane.h"

namespace foeground {

// The method of Diamantas & Alexis exactly as far as the paper specifies it, with every choice
// the paper leaves open written down here:
//  1. FOE from the flow lines, leave-one-out, 90th-percentile outliers (estimators/foe_estimator).
//  2. 2000 road points simulated from K, camera height and FOE, moved one frame at 50 km/h,
//     regression |flow| = b0 + b1 x + b2 y (eq. 7) (geometry/ground_plane).
//  3. "Uniform sampling ... of the optical flow vector data set" to scale the model to the
//     observed flow. The paper does not say which statistic; we take the MEDIAN ratio observed /
//     modelled of the sampled vectors (a mean is ruined by one moving car). Samples are drawn
//     uniformly without replacement from the FOE inliers where the model is meaningful: below the
//     horizon (the model describes the road) and with a modelled flow above min_model_flow_px
//     (a ratio of two near-zeros is noise).
//  4. Speed = scale x reference speed (the paper's "ratio between the predicted linear model and
//     the observed one"). The paper's linearity claim holds only to first order (see
//     geometry/ground_plane.h); default mode does it exactly.
//  5. "Vectors that deviate from it are moving": |observed| vs scale x model at the vector's
//     start, moving when off by more than max(moving_absolute_px, moving_relative x expected).
//     The paper gives no threshold; these defaults were chosen on the synthetic scenes. FOE
//     outliers keep the label `outlier` (red) as in the paper's figures. Vectors too short for the
//     FOE still get the magnitude test (a car ahead moving with us has near-zero flow where the
//     road's is large).
//  6. Above the horizon there is no road, so the road model predicts nothing there (its linear
//     extrapolation goes to zero and below). The paper does not say what it does with those
//     vectors; testing them against an extrapolated road would flag every building and tree.
//     By default they are not tested (label static: no evidence of motion); set
//     classify_above_horizon to test them against the extrapolated plane fit anyway.
// Without a camera height the model's shape is still right (road flow scales as 1/height), so
// labels are computed with a nominal 1 m and the speed is left unknown; likewise without fps.
struct PaperClassifierOptions {
  FoeEstimatorOptions foe;
  GroundFlowModelOptions model;
  // Number of vectors drawn for the scale estimate (uniform sampling). >= 1.
  int num_scale_samples = 300;
  // Seed of the sampler; the same frame gives the same draw.
  unsigned sampling_seed = 7;
  // Model flows below this (pixels/frame at the reference speed) are not used for scaling. >= 0.
  double min_model_flow_px = 0.5;
  // Classification thresholds: a vector is moving when |observed - expected| exceeds both
  // moving_absolute_px (pixels) and moving_relative x expected. > 0 each.
  double moving_absolute_px = 1.5;
  double moving_relative = 0.6;
  // Test vectors above the horizon against the extrapolated road model (see 6. above).
  bool classify_above_horizon = false;
  // Paper-mode mask: discs of this radius (pixels) around moving vectors' end points. >= 1.
  int mask_radius_px = 15;
  // Objects: connected mask regions holding at least this many moving vectors. >= 1.
  int min_object_vectors = 2;

  void Check() const;
};

// Diagnostics of one classification, for tests and evaluation.
struct PaperClassifierReport {
  FoeEstimate foe;
  GroundFlowModel model;
  int num_scale_samples = 0;
  // Where Classify spent its time (no dense stage in this mode).
  ClassifierTimings timings;
};

class PaperClassifier {
 public:
  // camera: intrinsics and distortion; camera_height_m / fps: nullopt if unknown.
  PaperClassifier(const Camera& camera, std::optional<double> camera_height_m,
                  std::optional<double> fps, cv::Size image_size,
                  const PaperClassifierOptions& options);

  // Labels the vectors (input-image pixels) of one frame pair. Fills foe, speed, labels, mask,
  // objects of the returned result (frame_index is left 0 for the caller).
  FrameResult Classify(const std::vector<FlowVector>& vectors,
                       PaperClassifierReport* report = nullptr) const;

 private:
  Camera camera_;
  std::optional<double> height_m_;
  std::optional<double> fps_;
  cv::Size size_;
  PaperClassifierOptions options_;
};

// Moving-vector neighbourhood mask and its connected components (shared by the modes that
// have only sparse evidence). Also fills p_moving (1 for moving, else 0) when the caller has not.
void MaskFromMovingVectors(const std::vector<FlowVector>& vectors,
                           const std::vector<VectorLabel>& labels, int radius_px,
                           int min_object_vectors, FrameResult* result);

}  // namespace foeground
