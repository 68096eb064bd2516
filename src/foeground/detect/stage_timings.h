#pragma once

namespace foeground {

// Where a classifier spent its time on one frame, milliseconds (steady clock). Every stage is
// timed back to back, so the fields add up to the whole Classify call, but for dense_flow_ms
// when GeometricClassifier::PrepareDense did that part on another thread.
struct ClassifierTimings {
  // Undistortion of the vectors and the ego-motion estimate (geometric: essential matrix,
  // refinement, de-rotation; paper: the leave-one-out FOE).
  double ego_motion_ms = 0.0;
  // Everything that turns the motion into labels: scale, per-vector evidence, temporal
  // evidence (geometric); ground-flow model, scale sampling, labels (paper).
  double classification_ms = 0.0;
  // Dense masks (geometric mode with dense masks only): the dense flow (the images reduced,
  // DIS, texture; GeometricClassifier::PrepareDense), then per-pixel evidence and morphology.
  double dense_flow_ms = 0.0;
  double dense_ms = 0.0;
  // Sparse masks, fusion with the dense mask, connected components, objects.
  double masks_ms = 0.0;
};

// Where Pipeline::Process spent its time on one frame, milliseconds (steady clock).
struct PipelineTimings {
  // Colour to grayscale conversion.
  double gray_ms = 0.0;
  // Image pyramid and forward-backward pyramidal LK: tracking_ms = pyramid_ms + lk_ms.
  double tracking_ms = 0.0;
  // The new frame's image pyramid (with its gradients; FeatureTracker's BeginTrack).
  double pyramid_ms = 0.0;
  // The tracks' LK from the last frame to this one and back, and the checks on them.
  double lk_ms = 0.0;
  // Feature detection topping up the grid. With PipelineOptions.concurrent_detection (the
  // default) it runs on the helper thread during the classifier's stages, which it overlaps.
  double detection_ms = 0.0;
  // The classifier's stages (zero on a frame without a previous one).
  double ego_motion_ms = 0.0;
  double classification_ms = 0.0;
  // With PipelineOptions.concurrent_dense (the default) the dense flow runs on the helper
  // thread, overlapping ego_motion_ms and classification_ms; dense_ms is the rest of the stage.
  double dense_flow_ms = 0.0;
  double dense_ms = 0.0;
  double masks_ms = 0.0;
  // The whole Process call; the stages above leave out only bookkeeping (a few microseconds)
  // and, with the concurrent detection and dense flow, add up to more.
  double total_ms = 0.0;
  // False on a frame without a previous one (first frame, after Reset()): nothing classified.
  bool classified = false;
};

}  // namespace foeground
