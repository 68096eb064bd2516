// `foeground bench`: per-stage timing, frames/s and peak memory of the pipeline on an input,
// without writing outputs (unless --write); --sweep times it against the number of features and
// the resolution (docs/bench.md).
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "foeground/bench/bench.h"
#include "foeground/io/atomic_file.h"
#include "tools/commands.h"
#include "tools/output_dir.h"

namespace foeground::tools {
namespace {

struct BenchArgs {
  bench::BenchOptions options;
  std::string mode = "geometric";
  bool no_dense = false;
  bool no_refine = false;
  bool sweep = false;
  bool no_pipeline = false;
  bool no_lookahead = false;
  bool serial_detection = false;
  bool serial_dense = false;
  std::string resize;
  std::string json;
  bool overwrite = false;
  bool no_video = false;
};

// "WxH" -> size; UsageError otherwise.
cv::Size ParseSize(const std::string& text) {
  const size_t x = text.find('x');
  try {
    size_t end_w = 0, end_h = 0;
    if (x == std::string::npos) throw std::invalid_argument("no x");
    const int w = std::stoi(text.substr(0, x), &end_w);
    const int h = std::stoi(text.substr(x + 1), &end_h);
    if (end_w != x || end_h != text.size() - x - 1 || w <= 0 || h <= 0) {
      throw std::invalid_argument("bad");
    }
    return cv::Size(w, h);
  } catch (const std::exception&) {
    throw UsageError("--resize: expected WIDTHxHEIGHT such as 1920x1080, got '" + text + "'");
  }
}

void Bench(BenchArgs& args) {
  bench::BenchOptions& o = args.options;
  o.pipeline.mode = ParseDetectionMode(args.mode);
  if (args.no_dense && o.pipeline.mode != DetectionMode::kGeometric) {
    throw UsageError("--no-dense applies to --mode geometric only");
  }
  o.pipeline.geometric.dense = !args.no_dense;
  if (args.no_refine && (o.pipeline.mode != DetectionMode::kGeometric || args.no_dense)) {
    throw UsageError("--no-refine applies to --mode geometric with dense masks only");
  }
  o.pipeline.geometric.refine_masks = !args.no_refine;
  o.pipeline_decode = !args.no_pipeline;
  o.lookahead = !args.no_lookahead;
  o.pipeline.concurrent_detection = !args.serial_detection;
  o.pipeline.concurrent_dense = !args.serial_dense;
  if (!args.resize.empty()) {
    if (args.sweep) throw UsageError("--resize and --sweep exclude each other");
    o.resize = ParseSize(args.resize);
  }
  if (o.write_dir.empty() && (args.overwrite || args.no_video)) {
    throw UsageError("--overwrite and --no-video apply to --write only");
  }
  if (!o.write_dir.empty() && args.sweep) {
    throw UsageError("--write and --sweep exclude each other");
  }
  o.write_video = !args.no_video;
  o.Check();  // std::invalid_argument -> exit 2
  if (!o.write_dir.empty()) PrepareOutputDirectory(o.write_dir, args.overwrite);
  const bench::MachineInfo before = bench::GetMachineInfo();
  std::cout << bench::FormatMachine(before);
  nlohmann::json report;
  if (args.sweep) {
    const std::vector<bench::SweepRow> rows =
        bench::RunSweep(o, bench::DefaultSweepFeatures(), bench::DefaultSweepSizes());
    std::cout << bench::FormatSweep(rows);
    report = bench::BenchReportToJson(nullptr, &rows, before);
  } else {
    const bench::BenchResult result = bench::RunBench(o);
    std::cout << bench::FormatBenchResult(result);
    report = bench::BenchReportToJson(&result, nullptr, before);
  }
  // Load after the run: the run's own load is in it, others' shows as the excess over it.
  const bench::MachineInfo after = bench::GetMachineInfo();
  if (after.load1) std::cout << "load average after: " << *after.load1 << "\n";
  report["machine"]["load_average_after"] =
      after.load1 ? nlohmann::json(*after.load1) : nlohmann::json(nullptr);
  if (!args.json.empty()) WriteFileAtomic(args.json, report.dump(2) + "\n");
}

}  // namespace

void RegisterBench(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand(
      "bench",
      "Time the detector per stage (frames/s, peak memory), writing no outputs unless --write");
  cmd->footer(
      "Examples:\n"
      "  foeground bench data/udacity-highway/test_video.mp4 \\\n"
      "      --calib data/udacity-highway/calib.yaml --frames 300\n"
      "  foeground bench clip.mp4 --calib calib.yaml --mode paper --json bench.json\n"
      "  foeground bench clip.mp4 --calib calib.yaml --no-dense --sweep\n"
      "\n"
      "See docs/bench.md.");
  cmd->add_option("input", args->options.input,
                  "Video file, directory of images (sorted by name), or printf pattern")
      ->required();
  cmd->add_option("--calib", args->options.calib,
                  "Calibration: OpenCV YAML/XML, KITTI calib_cam_to_cam.txt or ROS camera_info");
  cmd->add_option("--camera-height", args->options.camera_height_m,
                  "Camera height above the road, metres (overrides the calibration file)");
  cmd->add_option("--fps", args->options.fps, "Frame rate, frames/s (overrides file and video)");
  cmd->add_option("--mode", args->mode, "Detection mode: geometric or paper")
      ->capture_default_str();
  cmd->add_flag("--no-dense", args->no_dense, "Geometric mode without dense masks");
  cmd->add_flag("--no-refine", args->no_refine,
                "Geometric mode: dense masks without their appearance refinement");
  cmd->add_option("--frames", args->options.frames,
                  "Frames to process per run; the input is looped when shorter")
      ->capture_default_str()
      ->check(CLI::Range(2, 1000000));
  cmd->add_option("--ignore-mask", args->options.ignore_mask,
                  "8-bit image of the frame size; non-zero pixels are never tracked");
  cmd->add_option("--resize", args->resize,
                  "Resize every frame to WIDTHxHEIGHT first (intrinsics scaled)");
  cmd->add_option("--threads", args->options.opencv_threads,
                  "OpenCV worker threads (0 = OpenCV's default: all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--no-pipeline", args->no_pipeline,
                "Decode on the processing thread (default: decoding on a thread of its own)");
  cmd->add_flag("--no-lookahead", args->no_lookahead,
                "Track each frame only when it is processed (default: the next frame's tracking "
                "overlaps this frame's classification)");
  cmd->add_flag(
      "--serial-detection", args->serial_detection,
      "Detect each frame's new features before classifying it (default: on a helper thread "
      "while it is classified)");
  cmd->add_flag("--serial-dense", args->serial_dense,
                "Compute the dense flow inside the classification (default: on a helper thread "
                "while the ego-motion is estimated)");
  cmd->add_flag("--sweep", args->sweep,
                "Time vs max features (250..4000) and vs resolution (640x360..1920x1080)");
  cmd->add_option("--json", args->json, "Also write the figures as JSON (docs/bench.md)");
  cmd->add_option("--write", args->options.write_dir,
                  "Also write run's outputs into this directory, timed as the stage 'write'");
  cmd->add_flag("--overwrite", args->overwrite, "With --write: replace the results already there");
  cmd->add_flag("--no-video", args->no_video, "With --write: no overlay.mp4");
  cmd->callback([args]() { Bench(*args); });
}

}  // namespace foeground::tools
