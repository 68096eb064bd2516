#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "foeground/core/types.h"

namespace foeground {

// A moving object: a connected region of the moving-object mask.
struct DetectedObject {
  // Stable id across frames where the mode tracks objects; -1 where it does not.
  int id = -1;
  // Bounding box in input-image pixels (x, y, width, height).
  cv::Rect box;
  // Distance along the road to where the object touches it (bottom of the box), metres; nullopt
  // without camera height or when the bottom is above the horizon.
  std::optional<double> distance_m;
  // Number of moving flow vectors inside the region.
  int num_vectors = 0;
};

// Everything the detector says about one frame (frame t, from the pair t-1 -> t).
struct FrameResult {
  // Position of the frame in its source, from 0.
  int frame_index = 0;
  // Focus of expansion (or contraction, see `contracting`) in input-image pixels, i.e. with lens
  // distortion applied; nullopt when the motion does not define one (see `note`).
  std::optional<Eigen::Vector2d> foe;
  // Same point in ideal (undistorted) pixels.
  std::optional<Eigen::Vector2d> foe_ideal;
  // The flow converges on the FOE: the vehicle reverses.
  bool contracting = false;
  // Estimated vehicle speed, km/h; nullopt without camera height or fps, or without a model.
  std::optional<double> speed_kmh;
  // Ratio of observed to modelled road flow (the paper's scale), when a model exists.
  std::optional<double> flow_scale;
  // The flow vectors of this frame and one label per vector.
  std::vector<FlowVector> vectors;
  std::vector<VectorLabel> labels;
  // Per vector: probability of being on a moving object, [0, 1] (modes without a probability
  // give 1 for moving, 0 otherwise).
  std::vector<double> p_moving;
  // One standard deviation of speed_kmh, when the mode estimates it.
  std::optional<double> speed_sigma_kmh;
  // Camera height in use when it was estimated (from a known speed), metres.
  std::optional<double> estimated_camera_height_m;
  // The vehicle does not translate (speed ~ 0): no FOE, static-camera logic.
  bool stationary = false;
  // 8-bit moving-object mask of the input size: 255 = moving, 0 = not.
  cv::Mat mask;
  std::vector<DetectedObject> objects;
  // Why something is missing (no FOE, no speed, ...); empty when all is there.
  std::string note;

  int Count(VectorLabel label) const {
    int n = 0;
    for (VectorLabel l : labels) n += l == label;
    return n;
  }
};

}  // namespace foeground
