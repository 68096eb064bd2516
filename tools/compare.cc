// `foeground compare`: our modes and the baselines on the same decoded frames, scored against
// ground truth in one table (docs/compare.md).
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include "foeground/eval/compare.h"
#include "foeground/io/atomic_file.h"
#include "foeground/io/calibration.h"
#include "foeground/io/frame_source.h"
#include "tools/commands.h"
#include "tools/progress.h"

namespace foeground::tools {
namespace {

struct CompareArgs {
  std::string input;
  std::string calib;
  std::string kitti_camera = "02";
  std::string gt;
  std::string methods;
  std::string json;
  std::optional<double> camera_height;
  std::optional<double> fps;
  std::string ignore_mask;
  int max_frames = 0;
  bool shadow_is_background = false;
};

void Compare(const CompareArgs& args) {
  // Argument errors first (exit 2), before any file is read.
  eval::CompareOptions options;
  options.methods = eval::ParseMethodList(args.methods);
  options.gt_dir = args.gt;
  options.gt_read.shadow_is_background = args.shadow_is_background;
  options.camera_height_m = args.camera_height;
  options.fps = args.fps;
  options.max_frames = args.max_frames;
  options.Check();

  if (!args.calib.empty()) {
    CalibrationLoadOptions load;
    load.kitti_camera = args.kitti_camera;
    options.camera = LoadCalibration(args.calib, load).camera;
  } else {
    std::cerr << "foeground: no --calib: our modes use an approximate camera (focal = image "
                 "width, centred principal point); speed is not estimated\n";
  }
  if (!args.ignore_mask.empty()) {
    options.ignore_mask = cv::imread(args.ignore_mask, cv::IMREAD_GRAYSCALE);
    if (options.ignore_mask.empty()) {
      throw std::runtime_error(args.ignore_mask + ": unreadable mask image");
    }
  }
  std::unique_ptr<FrameSource> source = FrameSource::Open(args.input);
  std::optional<int> total = source->frame_count();
  if (total && args.max_frames > 0 && *total > args.max_frames) total = args.max_frames;
  Progress progress(total);
  options.progress = [&progress](int done) { progress.Update(done); };

  const eval::CompareReport report = eval::Compare(options, *source, args.input);
  progress.Done();
  if (!report.success) {
    // Name the calibration file when the mismatch is its fault.
    if (!args.calib.empty() && report.error.rfind("the calibration", 0) == 0) {
      throw std::runtime_error(args.calib + ": " + report.error);
    }
    throw std::runtime_error(report.error);
  }
  std::cout << eval::FormatCompareReport(report);
  if (!args.json.empty()) {
    WriteFileAtomic(args.json, eval::CompareReportToJson(report).dump(2) + "\n");
  }
}

}  // namespace

void RegisterCompare(CLI::App& app) {
  auto args = std::make_shared<CompareArgs>();
  std::string all;
  for (const std::string& n : eval::CompareMethodNames()) all += (all.empty() ? "" : ",") + n;
  args->methods = all;
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "Run our modes and the baselines on the same frames and score them (docs/compare.md)");
  cmd->footer(
      "Every method sees the same decoded frames, one frame at a time; ms/frame is the time of\n"
      "the method alone. FOE and speed errors are given for our modes when the ground-truth\n"
      "folder has truth.jsonl (foeground synth).\n"
      "\n"
      "Examples:\n"
      "  foeground synth --scenario straight --out /tmp/synth/straight\n"
      "  foeground compare /tmp/synth/straight/frames --calib /tmp/synth/straight/calib.yaml \\\n"
      "      --gt /tmp/synth/straight --json /tmp/straight-compare.json\n"
      "  foeground compare ../shared/data/davis-car-shadow/frames \\\n"
      "      --gt ../shared/data/davis-car-shadow/masks --methods geometric,mog2\n"
      "  foeground compare cdnet/badWeather/skating/input --gt cdnet/badWeather/skating \\\n"
      "      --methods paper,homography-diff --max-frames 200");
  cmd->add_option("input", args->input,
                  "Video file, directory of images (sorted by name), or printf pattern")
      ->required();
  cmd->add_option("--gt", args->gt,
                  "Ground truth: synth/CDnet sequence, its groundtruth folder, or DAVIS masks")
      ->required();
  cmd->add_option("--calib", args->calib,
                  "Calibration for our modes: OpenCV YAML/XML, KITTI calib_cam_to_cam.txt or ROS "
                  "camera_info (without it: approximate camera, no speed)");
  cmd->add_option("--kitti-camera", args->kitti_camera, "KITTI camera id (P_rect_XX)")
      ->capture_default_str();
  cmd->add_option("--methods", args->methods, "Comma-separated methods, in table order")
      ->capture_default_str();
  cmd->add_option("--json", args->json,
                  "Write the full report (per method and frame) as JSON, atomically");
  cmd->add_option("--camera-height", args->camera_height,
                  "Camera height above the road, metres (overrides the calibration file)");
  cmd->add_option("--fps", args->fps, "Frame rate, frames/s (overrides file and video)");
  cmd->add_option("--ignore-mask", args->ignore_mask,
                  "8-bit image of the frame size; our modes never track where it is non-zero");
  cmd->add_option("--max-frames", args->max_frames, "Stop after this many frames (0 = all)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--shadow-is-background", args->shadow_is_background,
                "Count CDnet shadow pixels (50) as background instead of ignoring them");
  cmd->callback([args]() { Compare(*args); });
}

}  // namespace foeground::tools
