// `foeground run`: the detector over a video or image sequence, writing frames.jsonl,
// vectors.csv, masks/ and overlay.mp4 (README "Output formats").
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "foeground/detect/pipeline.h"
#include "foeground/io/calibration.h"
#include "foeground/io/frame_source.h"
#include "foeground/io/run_writer.h"
#include "tools/commands.h"
#include "tools/progress.h"

namespace foeground::tools {
namespace {

struct RunArgs {
  std::string input;
  std::string calib;
  std::string kitti_camera = "02";
  std::optional<double> camera_height;
  std::optional<double> fps;
  std::optional<double> speed_kmh;
  std::string mode = "geometric";
  std::string out;
  bool no_video = false;
  bool overwrite = false;
  bool overlay_png = false;
  bool no_dense = false;
  std::string ignore_mask;
  int max_frames = 0;
};

// Refuses to mix a new run with an old one: an output directory that already holds results needs
// --overwrite, which removes exactly the files a run writes (nothing else in the directory).
void PrepareOutputDirectory(const std::string& out, bool overwrite) {
  namespace fs = std::filesystem;
  static const char* const kOutputs[] = {"frames.jsonl", "vectors.csv", "overlay.mp4", "masks",
                                         "overlay"};
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec)) throw UsageError(out + ": exists and is not a directory");
  bool has_results = false;
  for (const char* name : kOutputs) has_results = has_results || fs::exists(fs::path(out) / name);
  if (!has_results) return;
  if (!overwrite) throw UsageError(out + ": already holds results (use --overwrite)");
  for (const char* name : kOutputs) {
    fs::remove_all(fs::path(out) / name, ec);
    if (ec)
      throw std::runtime_error((fs::path(out) / name).string() +
                               ": cannot remove: " + ec.message());
  }
}

void Run(const RunArgs& args) {
  // Argument errors first (exit 2), before any file is touched.
  PipelineOptions options;
  options.mode = ParseDetectionMode(args.mode);
  if (args.no_dense && options.mode != DetectionMode::kGeometric) {
    throw UsageError("--no-dense applies to --mode geometric only");
  }
  // Dense flow shapes the mask and objects only; the labels come from the sparse classifier.
  options.geometric.dense = !args.no_dense;
  if (args.speed_kmh) {
    if (!(*args.speed_kmh >= 0.0)) throw UsageError("--speed-kmh must be >= 0");
    options.geometric.known_speed_kmh = args.speed_kmh;
  }
  PrepareOutputDirectory(args.out, args.overwrite);
  std::unique_ptr<FrameSource> source = FrameSource::Open(args.input);
  cv::Mat frame;
  if (!source->Read(&frame)) {
    throw std::runtime_error(source->error().empty() ? args.input + ": no frame could be read"
                                                     : source->error());
  }
  const cv::Size size = frame.size();

  Camera camera;
  if (!args.calib.empty()) {
    CalibrationLoadOptions load;
    load.kitti_camera = args.kitti_camera;
    camera = LoadCalibration(args.calib, load).camera;
    if (camera.width > 0 && camera.height > 0 &&
        (camera.width != size.width || camera.height != size.height)) {
      throw std::runtime_error(args.calib + ": calibration is for " + std::to_string(camera.width) +
                               "x" + std::to_string(camera.height) + " images but " + args.input +
                               " is " + std::to_string(size.width) + "x" +
                               std::to_string(size.height));
    }
  } else {
    camera = Camera::Approximate(size.width, size.height);
    std::cerr << "foeground: no --calib: using an approximate camera (focal = image width, "
                 "centred principal point); speed is not estimated\n";
  }
  if (args.camera_height) camera.camera_height_m = args.camera_height;
  if (args.fps) camera.fps = args.fps;
  try {
    camera.Check();
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("camera: ") + e.what());
  }
  // Frame rate: --fps, then the calibration file, then the video container.
  std::optional<double> fps = camera.fps ? camera.fps : source->fps();
  // The approximate camera has no height; --camera-height still counts.
  std::optional<double> height = args.calib.empty() ? args.camera_height : camera.camera_height_m;

  cv::Mat ignore;
  if (!args.ignore_mask.empty()) {
    ignore = cv::imread(args.ignore_mask, cv::IMREAD_GRAYSCALE);
    if (ignore.empty()) throw std::runtime_error(args.ignore_mask + ": unreadable mask image");
    if (ignore.size() != size) {
      throw std::runtime_error(args.ignore_mask + ": mask is " + std::to_string(ignore.cols) + "x" +
                               std::to_string(ignore.rows) + " but frames are " +
                               std::to_string(size.width) + "x" + std::to_string(size.height));
    }
  }
  if (!height && args.speed_kmh) {
    std::cerr << "foeground: camera height unknown: estimated from --speed-kmh\n";
  } else if (!height) {
    std::cerr << "foeground: camera height unknown: speed_kmh will be null\n";
  }
  if (!fps) std::cerr << "foeground: frame rate unknown (give --fps): speed_kmh will be null\n";

  Pipeline pipeline(camera, height, fps, size, options, ignore);
  RunWriterOptions wopt;
  wopt.write_video = !args.no_video;
  wopt.write_overlay_png = args.overlay_png;
  wopt.video_fps = fps.value_or(25.0);
  wopt.mode = DetectionModeName(options.mode);
  RunWriter writer(args.out, size, wopt);

  Progress progress(source->frame_count());
  int processed = 0;
  std::string stopped;
  do {
    if (frame.size() != size) {
      stopped = args.input + ": frame " + std::to_string(source->next_index() - 1) + " is " +
                std::to_string(frame.cols) + "x" + std::to_string(frame.rows) + ", expected " +
                std::to_string(size.width) + "x" + std::to_string(size.height);
      break;
    }
    const FrameResult result = pipeline.Process(frame);
    writer.Write(frame, result);
    ++processed;
    progress.Update(processed);
    if (args.max_frames > 0 && processed >= args.max_frames) break;
  } while (source->Read(&frame));
  if (stopped.empty()) stopped = source->error();
  progress.Done();
  writer.Finish();
  if (!stopped.empty()) {
    throw std::runtime_error(stopped + " (outputs hold the " + std::to_string(processed) +
                             " frames before it)");
  }
}

}  // namespace

void RegisterRun(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand("run", "Detect moving objects in a video or image sequence");
  cmd->footer(
      "Examples:\n"
      "  foeground run data/udacity-highway/test_video.mp4 \\\n"
      "      --calib data/udacity-highway/calib.yaml --out out/udacity\n"
      "  foeground run kitti/frames --calib calib_cam_to_cam.txt --camera-height 1.65 \\\n"
      "      --fps 10 --out out/kitti --no-video\n"
      "  foeground run 'frames/%06d.png' --calib calib.yaml --out out/x");
  cmd->add_option("input", args->input,
                  "Video file, directory of images (sorted by name), or printf pattern")
      ->required();
  cmd->add_option("--calib", args->calib,
                  "Calibration: OpenCV YAML/XML, KITTI calib_cam_to_cam.txt or ROS camera_info");
  cmd->add_option("--kitti-camera", args->kitti_camera, "KITTI camera id (P_rect_XX)")
      ->capture_default_str();
  cmd->add_option("--camera-height", args->camera_height,
                  "Camera height above the road, metres (overrides the calibration file)");
  cmd->add_option("--fps", args->fps, "Frame rate, frames/s (overrides file and video)");
  cmd->add_option("--speed-kmh", args->speed_kmh,
                  "Known vehicle speed (CAN/GPS), km/h: geometric mode then estimates the camera "
                  "height instead of the speed");
  cmd->add_option("--mode", args->mode,
                  "Detection mode: geometric (default: rotation, ground bound, temporal, dense) "
                  "or paper (Diamantas & Alexis as published)")
      ->capture_default_str();
  cmd->add_option("--out", args->out, "Output directory")->required();
  cmd->add_flag("--overwrite", args->overwrite, "Replace the results already in --out");
  cmd->add_flag("--no-video", args->no_video, "Do not write overlay.mp4");
  cmd->add_flag("--no-dense", args->no_dense,
                "Geometric mode: masks from the moving tracks only, no dense flow (same labels)");
  cmd->add_flag("--overlay-png", args->overlay_png, "Also write overlay/%06d.png per frame");
  cmd->add_option("--ignore-mask", args->ignore_mask,
                  "8-bit image of the frame size; non-zero pixels are never tracked (e.g. hood)");
  cmd->add_option("--max-frames", args->max_frames, "Stop after this many frames (0 = all)")
      ->check(CLI::NonNegativeNumber);
  cmd->callback([args]() { Run(*args); });
}

}  // namespace foeground::tools
