// `foeground run`: the detector over a video or image sequence, writing frames.jsonl,
// vectors.csv, masks/ and overlay.mp4 (README "Output formats").
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "foeground/detect/pipeline.h"
#include "foeground/io/calibration.h"
#include "foeground/io/frame_source.h"
#include "foeground/io/run_writer.h"
#include "tools/commands.h"
#include "tools/output_dir.h"
#include "tools/progress.h"

namespace foeground::tools {
namespace {

// Set by the SIGINT handler, read once per frame: the run stops at a frame boundary and still
// finishes (and renames) its outputs. A lock-free atomic is async-signal-safe to store to.
std::atomic<bool> g_interrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void OnSigint(int) { g_interrupted.store(true); }

// Installs the SIGINT handler for the lifetime of a run and restores the previous one after.
// SA_RESETHAND: the first Ctrl-C asks for a clean stop, a second one kills as usual (a stuck
// decoder must not make the tool unkillable from the terminal).
class SigintGuard {
 public:
  SigintGuard() {
    g_interrupted.store(false);
    struct sigaction action = {};
    action.sa_handler = OnSigint;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND | SA_RESTART;
    installed_ = sigaction(SIGINT, &action, &previous_) == 0;
  }
  ~SigintGuard() {
    if (installed_) sigaction(SIGINT, &previous_, nullptr);
  }
  SigintGuard(const SigintGuard&) = delete;
  SigintGuard& operator=(const SigintGuard&) = delete;

 private:
  struct sigaction previous_ = {};
  bool installed_ = false;
};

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
  bool write_tracks = false;
  bool overlay_png = false;
  bool no_dense = false;
  bool no_refine = false;
  std::string ignore_mask;
  int max_frames = 0;
  int threads = 0;
  bool no_pipeline = false;
};

// Frames decoded ahead of the processing and results queued for the writer. Two each keep both
// threads busy through the jitter of single frames (a slow keyframe, a slow PNG) while holding
// at most a handful of frames in memory (about 6 MB each at 1920x1080).
constexpr int kPipelineQueueFrames = 2;

void Run(const RunArgs& args) {
  // Argument errors first (exit 2), before any file is touched.
  PipelineOptions options;
  options.mode = ParseDetectionMode(args.mode);
  if (args.no_dense && options.mode != DetectionMode::kGeometric) {
    throw UsageError("--no-dense applies to --mode geometric only");
  }
  // Dense flow shapes the mask and objects only; the labels come from the sparse classifier.
  options.geometric.dense = !args.no_dense;
  if (args.no_refine && (options.mode != DetectionMode::kGeometric || args.no_dense)) {
    throw UsageError("--no-refine applies to --mode geometric with dense masks only");
  }
  options.geometric.refine_masks = !args.no_refine;
  if (args.speed_kmh) {
    if (!(*args.speed_kmh >= 0.0)) throw UsageError("--speed-kmh must be >= 0");
    options.geometric.known_speed_kmh = args.speed_kmh;
  }
  if (args.threads > 0) cv::setNumThreads(args.threads);
  PrepareOutputDirectory(args.out, args.overwrite);
  std::unique_ptr<FrameSource> source = FrameSource::Open(args.input);
  cv::Mat frame, gray;  // gray: made by the decoding thread (pipelined), else empty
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
    CheckCalibrationSize(camera, args.calib, size, args.input);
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
  if (!args.ignore_mask.empty()) ignore = ReadIgnoreMask(args.ignore_mask, size);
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
  wopt.write_tracks = args.write_tracks;
  wopt.video_fps = fps.value_or(25.0);
  wopt.mode = DetectionModeName(options.mode);
  // Pipelined (the default): decoding, processing and writing overlap on three threads, the
  // processing (this thread) in between two bounded queues, and within the processing the next
  // frame's tracking overlaps this frame's classification (a helper thread, Pipeline::Process
  // with `next`). The outputs are the same bytes either way: every stage sees the same frames
  // in the same order.
  // In paper mode (no lookahead) the decoding thread also makes each frame's gray image, which
  // Process then takes instead of converting on this thread (the same images; +1.4 % frames/s in
  // `bench`, docs/bench.md "Session 34"). Geometric mode's lookahead converts the next frame on
  // its helper already, and there the decoding thread's conversion gained nothing.
  PrefetchingFrameSource* prefetch = nullptr;
  if (!args.no_pipeline) {
    wopt.queue_frames = kPipelineQueueFrames;
    auto p = std::make_unique<PrefetchingFrameSource>(
        std::move(source), kPipelineQueueFrames,
        /*make_gray=*/options.mode == DetectionMode::kPaper);
    prefetch = p.get();
    source = std::move(p);
  }
  RunWriter writer(args.out, size, wopt);

  SigintGuard sigint;
  Progress progress(source->frame_count());
  int processed = 0;
  std::string stopped;
  bool interrupted = false;
  int index = source->next_index() - 1;  // the index of `frame`
  while (true) {
    if (g_interrupted.load()) {
      interrupted = true;
      break;
    }
    if (frame.size() != size) {
      stopped = source->FrameName(index) + ": frame " + std::to_string(index) + " is " +
                std::to_string(frame.cols) + "x" + std::to_string(frame.rows) + ", expected " +
                std::to_string(size.width) + "x" + std::to_string(size.height);
      break;
    }
    // The next frame is read before this one is processed: pipelined, the pipeline starts
    // tracking it while this one is classified (Pipeline::Process with `next`; the same results).
    const bool last = args.max_frames > 0 && processed + 1 >= args.max_frames;
    cv::Mat next, next_gray;
    const bool more = !last && (prefetch ? prefetch->Read(&next, &next_gray) : source->Read(&next));
    const int next_index = source->next_index() - 1;
    FrameResult result;
    try {
      result = pipeline.Process(frame, nullptr, more && !args.no_pipeline ? next : cv::Mat(), gray);
    } catch (const std::exception& e) {
      // The library refusing a frame is a property of this input, not of the command line (so
      // exit 1, not 2 for its std::invalid_argument); the frames before it are still valid.
      stopped = source->FrameName(index) + ": frame " + std::to_string(index) +
                " cannot be processed: " + e.what();
      break;
    }
    writer.Write(frame, std::move(result));
    ++processed;
    progress.Update(processed);
    if (!more) break;
    frame = next;
    gray = next_gray;
    index = next_index;
  }
  if (stopped.empty() && !interrupted) stopped = source->error();
  progress.Done();
  writer.Finish();
  const std::string kept = " (outputs hold the " + std::to_string(processed) + " frames before it)";
  if (interrupted) throw Interrupted("interrupted at frame " + std::to_string(processed) + kept);
  if (!stopped.empty()) throw std::runtime_error(stopped + kept);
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
      "  foeground run 'frames/%06d.png' --calib calib.yaml --out out/x\n"
      "\n"
      "Outputs: frames.jsonl, vectors.csv, masks/%06d.png, overlay.mp4. Exit codes: 0 success,\n"
      "2 bad arguments, 1 unreadable input or unwritable output, 130 Ctrl-C. See docs/run.md.");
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
  cmd->add_flag("--no-refine", args->no_refine,
                "Geometric mode: dense masks without their appearance refinement (same labels)");
  cmd->add_flag("--overlay-png", args->overlay_png, "Also write overlay/%06d.png per frame");
  cmd->add_flag("--write-tracks", args->write_tracks,
                "Also write tracks.csv: the tracked points, in the input format of classify");
  cmd->add_option("--ignore-mask", args->ignore_mask,
                  "8-bit image of the frame size; non-zero pixels are never tracked (e.g. hood)");
  cmd->add_option("--max-frames", args->max_frames, "Stop after this many frames (0 = all)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--threads", args->threads,
                  "OpenCV worker threads for the processing (0 = OpenCV's default: all cores)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--no-pipeline", args->no_pipeline,
                "Decode, process and write one after the other on one thread (same outputs)");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace foeground::tools
