#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "foeground/core/camera.h"
#include "foeground/synth/scene.h"

namespace foeground::synth {

// A visible moving object in one frame.
struct ObjectTruth {
  int id = 0;
  // Bounding box of the object's ground-truth (255) pixels: x, y = top-left pixel, w, h in
  // pixels, so the box covers columns x .. x+w-1 and rows y .. y+h-1.
  int x = 0, y = 0, w = 0, h = 0;
};

// One line of truth.jsonl (docs/synth.md).
struct FrameTruth {
  int frame = 0;
  // Camera-to-world pose (p_world = R_wc * p_camera + t_wc); absent in foreign files.
  bool has_camera = false;
  Pose camera;
  // Ideal-pixel projection of the camera translation from frame i-1 to i, expressed in camera
  // i-1's frame; for backward motion the same line's projection (focus of contraction) with
  // reverse = true. Null for frame 0, for < 1 mm of motion and for motion parallel to the
  // image plane.
  std::optional<Eigen::Vector2d> foe;
  bool reverse = false;
  // Camera speed (frame i-1 -> i displacement times fps; frame 0: instantaneous), km/h, >= 0.
  std::optional<double> speed_kmh;
  // Vehicle yaw rate over the same interval, degrees per second, counter-clockwise positive.
  std::optional<double> yaw_rate_dps;
  std::vector<ObjectTruth> objects;
};

nlohmann::json TruthToJson(const FrameTruth& truth);
// Throws std::runtime_error naming the missing or malformed field.
FrameTruth TruthFromJson(const nlohmann::json& j);
// Reads every non-empty line; throws std::runtime_error with the line number on a bad line
// or an unreadable file.
std::vector<FrameTruth> ReadTruthJsonl(const std::string& path);

// Minimum camera displacement between frames for which a FOE is defined, metres.
inline constexpr double kMinFoeTranslationM = 1e-3;

// The FOE defined above for the motion prev -> cur seen by `camera` (ideal pixels); sets
// *reverse when the translation points backwards (camera z < 0 in prev's frame).
std::optional<Eigen::Vector2d> TrueFoe(const Camera& camera, const Pose& prev, const Pose& cur,
                                       bool* reverse);

// Bounding boxes of the objects in an object-id image (CV_32S, 0 = none), ordered by id.
std::vector<ObjectTruth> VisibleObjectBoxes(const cv::Mat& object_ids);

}  // namespace foeground::synth
