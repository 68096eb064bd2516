// `foeground classify`: labels someone else's tracked points (a SLAM / VO front end's tracks)
// with the same classifier `run` uses after its own tracker (README "classify").
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "foeground/detect/track_classifier.h"
#include "foeground/io/calibration.h"
#include "foeground/io/tracks_csv.h"
#include "tools/commands.h"

namespace foeground::tools {
namespace {

struct ClassifyArgs {
  std::string tracks;
  std::string calib;
  std::string kitti_camera = "02";
  std::optional<double> camera_height;
  std::optional<double> fps;
  std::string mode = "geometric";
  std::string out;
  bool offline = false;
  std::string image_size;
  std::optional<double> flow_noise_px;
  std::optional<double> flow_noise_rel;
};

// "1280x720" -> size; anything else is a usage error.
cv::Size ParseImageSize(const std::string& text) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w <= 0 ||
      h <= 0) {
    throw UsageError("--image-size: expected WxH with positive integers, got '" + text + "'");
  }
  return {w, h};
}

void Classify(const ClassifyArgs& args) {
  // Argument errors first (exit 2), before any file is read.
  TrackClassifierOptions options;
  options.mode = ParseDetectionMode(args.mode);
  options.offline = args.offline;
  // The front end's own noise: the geometric tests are in units of it (the defaults are
  // foeground's LK tracker's).
  if ((args.flow_noise_px || args.flow_noise_rel) && options.mode != DetectionMode::kGeometric) {
    throw UsageError("--flow-noise-px / --flow-noise-rel: geometric mode only");
  }
  if (args.flow_noise_px) options.geometric.flow_noise_px = *args.flow_noise_px;
  if (args.flow_noise_rel) options.geometric.flow_noise_rel = *args.flow_noise_rel;
  try {
    options.Check();  // the ranges live there (flow_noise_px > 0, flow_noise_rel >= 0, finite)
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--flow-noise-px / --flow-noise-rel: ") + e.what());
  }
  std::optional<cv::Size> given_size;
  if (!args.image_size.empty()) given_size = ParseImageSize(args.image_size);

  CalibrationLoadOptions load;
  load.kitti_camera = args.kitti_camera;
  Camera camera = LoadCalibration(args.calib, load).camera;
  cv::Size size(camera.width, camera.height);
  if (given_size) {
    if (size.width > 0 && size.height > 0 && *given_size != size) {
      throw UsageError("--image-size " + args.image_size + " contradicts " + args.calib +
                       " (calibrated for " + std::to_string(size.width) + "x" +
                       std::to_string(size.height) + ")");
    }
    size = *given_size;
  }
  if (size.width <= 0 || size.height <= 0) {
    throw UsageError(args.calib + ": no image size in the calibration: give --image-size WxH");
  }
  if (args.camera_height) camera.camera_height_m = args.camera_height;
  if (args.fps) camera.fps = args.fps;
  try {
    camera.Check();
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("camera: ") + e.what());
  }
  if (!camera.camera_height_m) {
    std::cerr << "foeground: camera height unknown: labels only, no speed\n";
  }

  const std::vector<TrackFrame> frames = ReadTracksCsv(args.tracks);
  if (frames.empty()) throw std::runtime_error(args.tracks + ": no tracked points");
  const std::vector<FrameResult> results =
      ClassifyTrackSequence(camera, camera.camera_height_m, camera.fps, size, options, frames);
  WriteTrackLabelsCsv(args.out, results);
}

}  // namespace

void RegisterClassify(CLI::App& app) {
  auto args = std::make_shared<ClassifyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "classify", "Label externally tracked points (frame,track_id,x,y) static / moving");
  cmd->footer(
      "Input CSV: header frame,track_id,x,y; x, y in pixels of the original (distorted) image;\n"
      "rows sorted by frame. Or frame,track_id,x,y,aperture_xx,aperture_xy,aperture_yy: each\n"
      "point's aperture too (as run --write-tracks writes them). Output CSV: "
      "frame,track_id,label,p_moving, one row per point whose\n"
      "track also has a point at frame-1. Causal by default (a frame's labels use frames up to\n"
      "it only); --offline gives every point of a track the track's mean p_moving.\n"
      "\n"
      "Examples:\n"
      "  foeground classify --tracks vo_tracks.csv --calib data/udacity-highway/calib.yaml \\\n"
      "      --out labels.csv\n"
      "  foeground classify --tracks tracks.csv --calib calib_cam_to_cam.txt \\\n"
      "      --camera-height 1.65 --fps 10 --mode paper --offline --out labels.csv\n"
      "\n"
      "Exit codes: 0 success, 2 bad arguments, 1 unreadable or malformed file. See\n"
      "docs/classify.md.");
  cmd->add_option("--tracks", args->tracks, "Tracked points: CSV frame,track_id,x,y")->required();
  cmd->add_option("--calib", args->calib,
                  "Calibration: OpenCV YAML/XML, KITTI calib_cam_to_cam.txt or ROS camera_info")
      ->required();
  cmd->add_option("--kitti-camera", args->kitti_camera, "KITTI camera id (P_rect_XX)")
      ->capture_default_str();
  cmd->add_option("--camera-height", args->camera_height,
                  "Camera height above the road, metres (overrides the calibration file)");
  cmd->add_option("--fps", args->fps, "Frame rate, frames/s (overrides the calibration file)");
  cmd->add_option("--mode", args->mode,
                  "Classifier: geometric (default; sparse, no dense masks) or paper")
      ->capture_default_str();
  cmd->add_option("--image-size", args->image_size,
                  "Image size WxH; only needed when the calibration has none (must match it)");
  cmd->add_flag("--offline", args->offline,
                "Use whole tracks: every point of a track gets the track's mean p_moving");
  cmd->add_option("--flow-noise-px", args->flow_noise_px,
                  "Geometric mode: standard deviation of one vector's flow (both end points) "
                  "from your tracker, pixels (default 0.35: foeground's LK tracker)");
  cmd->add_option("--flow-noise-rel", args->flow_noise_rel,
                  "Geometric mode: ... plus this fraction of the flow's length, in quadrature "
                  "(default 0.04)");
  cmd->add_option("--out", args->out, "Output CSV: frame,track_id,label,p_moving")->required();
  cmd->callback([args]() { Classify(*args); });
}

}  // namespace foeground::tools
