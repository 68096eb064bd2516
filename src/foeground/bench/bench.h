#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "foeground/core/camera.h"
#include "foeground/detect/pipeline.h"

namespace foeground::bench {

// One timed run of the pipeline over an input, outputs not written (`foeground bench`,
// docs/bench.md).
struct BenchOptions {
  // Video file, directory of images or printf pattern (io/frame_source.h).
  std::string input;
  // Calibration file (any format io/calibration reads); empty = the approximate camera.
  std::string calib;
  // Override the calibration file's camera height (metres) and frame rate (frames/s).
  std::optional<double> camera_height_m;
  std::optional<double> fps;
  // Optional 8-bit ignore mask of the input's native size (non-zero = never tracked).
  std::string ignore_mask;
  // Mode, tracker, classifier settings. `tracker.max_features` and `geometric.dense` are the
  // knobs the sweep turns.
  PipelineOptions pipeline;
  // Frames to process (>= 2). The input starts again from its first frame when it has fewer
  // (rewound, or re-opened where a rewind does not give the same first frame), and the pipeline
  // is reset there (the jump from the last frame to the first is not motion).
  int frames = 300;
  // Resize every decoded frame to this size (intrinsics scaled to match); nullopt = native.
  std::optional<cv::Size> resize;
  // OpenCV worker threads for the run (cv::setNumThreads; restored afterwards); 0 = leave
  // OpenCV's default (all cores). 1 gives figures that depend less on other processes' load.
  int opencv_threads = 0;
  // Decode on a thread of its own, a bounded queue ahead of the processing, as `foeground run`
  // does (false: decode and process one after the other).
  bool pipeline_decode = true;
  // Start tracking each next frame while the current one is classified (Pipeline::Process with
  // `next`), as `foeground run` does; the same results either way. Geometric mode only
  // (Pipeline::Process ignores `next` in paper mode).
  bool lookahead = true;
  // Also write the outputs that `foeground run` writes (frames.jsonl, vectors.csv, masks/,
  // overlay.mp4 unless write_video is false) into this directory, as `run` does (on a writer
  // thread of their own, two frames queued, when pipeline_decode; else on the processing
  // thread), and time it as the stage "write". Empty = nothing written.
  std::string write_dir;
  bool write_video = true;

  // Throws std::invalid_argument naming the field.
  void Check() const;
};

// Mean and 95th percentile of one stage over the frames, milliseconds per frame.
struct StageStats {
  std::string name;
  double mean_ms = 0.0;
  double p95_ms = 0.0;
};

struct BenchResult {
  std::string input;
  std::string mode;           // "geometric" or "paper"
  bool dense = false;         // geometric mode with dense masks
  bool refine = false;        // ... refined by appearance (GeometricClassifierOptions)
  cv::Size size;              // size the pipeline ran at (after resize)
  cv::Size native_size;       // size the input decodes to
  int max_features = 0;       // FeatureTrackerOptions.max_features
  int frames = 0;             // frames decoded and processed
  int classified_frames = 0;  // of those, frames with a previous frame (stage statistics)
  int passes = 0;             // passes over the input (loops)
  int opencv_threads = 0;     // cv::getNumThreads() during the run
  bool pipelined = false;     // decoding on its own thread (BenchOptions.pipeline_decode)
  bool lookahead = false;     // BenchOptions.lookahead, in geometric mode
  std::string write_dir;      // BenchOptions.write_dir: outputs written there (empty: none)
  // New features detected on the helper thread during classification
  // (PipelineOptions.concurrent_detection).
  bool concurrent_detection = false;
  // Geometric mode with dense masks: the dense flow on the helper thread while the ego-motion
  // is estimated (PipelineOptions.concurrent_dense).
  bool concurrent_dense = false;
  // Per stage, over the classified frames, in order: decode (on the decoding thread when
  // pipelined), wait (pipelined only: the processing waiting for a decoded frame), resize (only
  // with a resize), gray (on the decoding thread when pipelined in paper mode, else in
  // Pipeline::Process), tracking (= pyramid + LK, each also a stage of its own: the new frame's
  // image pyramid; the tracks' LK there and back with its checks), detection, ego-motion,
  // classification, dense flow, dense, masks/objects, write (only with write_dir: one frame's
  // outputs, on the writer thread when pipelined),
  // and "frame" = the work of one frame (decode + gray conversion made on the decoding thread +
  // resize + Pipeline::Process), whichever thread did it.
  std::vector<StageStats> stages;
  double wall_s = 0.0;        // first decode to last result, rewinding the input included
  double frames_per_s = 0.0;  // frames / wall_s: end to end, decode included (overlapped when
                              // pipelined)
  // CPU time (user + system, all threads) of the process over the same span, per frame: what
  // the work costs regardless of how busy the machine is (wall time also counts waiting).
  double cpu_ms_per_frame = 0.0;
  double mean_vectors = 0.0;  // flow vectors per classified frame
  double peak_rss_mb = 0.0;   // peak resident memory of the process (VmHWM or ru_maxrss)
  // The peak was reset before this run (Linux clear_refs), so it is this run's own peak; when
  // false it is the process's peak so far (this run or an earlier, larger one).
  bool peak_rss_is_per_run = false;
};

// Runs the pipeline as described by `options`. Throws std::invalid_argument for bad options and
// std::runtime_error (one line naming the file) for unreadable input or calibration.
BenchResult RunBench(const BenchOptions& options);

struct SweepRow {
  std::string axis;  // "features" or "resolution"
  BenchResult result;
};

// The feature sweep: `options` at each max_features in `features`, native size. The
// resolution sweep: `options` at each size in `sizes`, default max_features of `options`. The
// rows write no outputs (BenchOptions.write_dir is ignored).
std::vector<SweepRow> RunSweep(const BenchOptions& options, const std::vector<int>& features,
                               const std::vector<cv::Size>& sizes);

// The sweep's default axes (docs/bench.md).
std::vector<int> DefaultSweepFeatures();
std::vector<cv::Size> DefaultSweepSizes();

// `camera` (intrinsics for camera.width x camera.height, which must be known) for images
// resized to `size`: focal lengths and principal point scaled with the pixel-centre convention
// of core/camera.h; distortion (in normalised coordinates) unchanged.
Camera ScaleCamera(const Camera& camera, cv::Size size);

// Peak resident memory of this process in MB: VmHWM of /proc/self/status, else ru_maxrss.
double PeakRssMb();
// Resets the peak to the current resident size (Linux: "5" into /proc/self/clear_refs).
// Returns false where that is not possible.
bool ResetPeakRss();

// What the figures were measured on: logical CPUs, load averages (1, 5, 15 min), local time.
struct MachineInfo {
  unsigned cpus = 0;
  std::optional<double> load1, load5, load15;
  std::string date;
};
MachineInfo GetMachineInfo();

// Human-readable tables (the tool prints them).
std::string FormatBenchResult(const BenchResult& result);
std::string FormatSweep(const std::vector<SweepRow>& rows);
std::string FormatMachine(const MachineInfo& machine);

// JSON (schema in docs/bench.md): the run, the machine and, when given, the sweep.
nlohmann::json BenchResultToJson(const BenchResult& result);
nlohmann::json BenchReportToJson(const BenchResult* run, const std::vector<SweepRow>* sweep,
                                 const MachineInfo& machine);

}  // namespace foeground::bench
