#include "foeground/bench/bench.h"

#include <sys/resource.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "foeground/core/same_pixels.h"
#include "foeground/core/stopwatch.h"
#include "foeground/estimators/statistics.h"
#include "foeground/io/calibration.h"
#include "foeground/io/frame_source.h"
#include "foeground/io/run_writer.h"

namespace foeground::bench {
namespace {

std::string SizeText(cv::Size size) {
  return std::to_string(size.width) + "x" + std::to_string(size.height);
}

// Per-frame samples of every stage, in the order the tables print them.
struct Samples {
  std::vector<double> decode, wait, resize, gray, tracking, pyramid, lk, detection, ego,
      classification, dense_flow, dense, masks, write, frame;
};

StageStats Stats(const std::string& name, const std::vector<double>& ms) {
  StageStats s;
  s.name = name;
  if (ms.empty()) return s;
  double sum = 0.0;
  for (double v : ms) sum += v;
  s.mean_ms = sum / static_cast<double>(ms.size());
  s.p95_ms = Percentile(ms, 95.0);
  return s;
}

// The input over and over, so that a short clip gives any number of frames: rewound at its end
// (a seek, FrameSource::Rewind), or re-opened where that is not possible or does not give the
// same first frame again (then re-opened at every later end too). next_index() restarts at each
// pass, so next_index() == 1 after a Read marks the first frame of a pass. A decoding error (or
// an input without a frame) throws.
class LoopingSource : public FrameSource {
 public:
  explicit LoopingSource(std::string input) : input_(std::move(input)) { description_ = input_; }
  bool Read(cv::Mat* frame) override {
    if (source_ && source_->Read(frame)) {
      next_index_ = source_->next_index();
      return true;
    }
    if (source_ && !source_->error().empty()) throw std::runtime_error(source_->error());
    const bool first_pass = !source_;
    bool rewound = false;
    if (!first_pass && rewind_ && source_->Rewind()) {
      rewound = source_->Read(frame) && SamePixels(*frame, first_frame_);
      rewind_ = rewound;
    }
    if (!rewound) {
      source_ = FrameSource::Open(input_);
      if (!source_->Read(frame)) {
        throw std::runtime_error(source_->error().empty() ? input_ + ": no frame could be read"
                                                          : source_->error());
      }
    }
    if (first_pass) first_frame_ = frame->clone();
    next_index_ = source_->next_index();
    return true;
  }

 private:
  std::string input_;
  std::unique_ptr<FrameSource> source_;
  cv::Mat first_frame_;  // the first pass's first frame, which a rewind must give again
  bool rewind_ = true;   // false once a rewind failed: re-open from then on
};

double CpuSeconds() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return 0.0;
  auto seconds = [](const timeval& t) { return t.tv_sec + t.tv_usec * 1e-6; };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

// Sets OpenCV's thread count for a scope.
class ScopedOpenCvThreads {
 public:
  explicit ScopedOpenCvThreads(int threads) : previous_(cv::getNumThreads()), set_(threads > 0) {
    if (set_) cv::setNumThreads(threads);
  }
  ~ScopedOpenCvThreads() {
    if (set_) cv::setNumThreads(previous_);
  }
  ScopedOpenCvThreads(const ScopedOpenCvThreads&) = delete;
  ScopedOpenCvThreads& operator=(const ScopedOpenCvThreads&) = delete;

 private:
  int previous_;
  bool set_;
};

}  // namespace

void BenchOptions::Check() const {
  if (input.empty()) throw std::invalid_argument("BenchOptions.input must not be empty");
  if (frames < 2) throw std::invalid_argument("BenchOptions.frames must be >= 2");
  if (camera_height_m && !(*camera_height_m > 0.0)) {
    throw std::invalid_argument("BenchOptions.camera_height_m must be > 0");
  }
  if (fps && !(*fps > 0.0)) throw std::invalid_argument("BenchOptions.fps must be > 0");
  if (opencv_threads < 0) throw std::invalid_argument("BenchOptions.opencv_threads must be >= 0");
  if (resize && (resize->width < 16 || resize->height < 16)) {
    throw std::invalid_argument("BenchOptions.resize must be at least 16x16");
  }
  pipeline.Check();
}

Camera ScaleCamera(const Camera& camera, cv::Size size) {
  if (camera.width <= 0 || camera.height <= 0) {
    throw std::invalid_argument("ScaleCamera: the camera's image size is unknown");
  }
  const double sx = static_cast<double>(size.width) / camera.width;
  const double sy = static_cast<double>(size.height) / camera.height;
  Camera out = camera;
  // Pixel centres: x_new + 0.5 = (x_old + 0.5) * s.
  out.K(0, 0) *= sx;
  out.K(0, 1) *= sx;
  out.K(0, 2) = (camera.K(0, 2) + 0.5) * sx - 0.5;
  out.K(1, 1) *= sy;
  out.K(1, 2) = (camera.K(1, 2) + 0.5) * sy - 0.5;
  out.width = size.width;
  out.height = size.height;
  return out;
}

double PeakRssMb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) {
      return std::strtod(line.c_str() + 6, nullptr) / 1024.0;  // kB
    }
  }
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return 0.0;
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // kB on Linux
}

bool ResetPeakRss() {
  std::ofstream clear("/proc/self/clear_refs");
  if (!clear) return false;
  clear << "5";
  clear.flush();
  return static_cast<bool>(clear);
}

MachineInfo GetMachineInfo() {
  MachineInfo m;
  m.cpus = std::thread::hardware_concurrency();
  double load[3];
  if (getloadavg(load, 3) == 3) {
    m.load1 = load[0];
    m.load5 = load[1];
    m.load15 = load[2];
  }
  const std::time_t now = std::time(nullptr);
  std::tm local{};
  localtime_r(&now, &local);
  char text[64];
  std::strftime(text, sizeof(text), "%Y-%m-%d %H:%M:%S %Z", &local);
  m.date = text;
  return m;
}

BenchResult RunBench(const BenchOptions& options) {
  options.Check();
  BenchResult result;
  result.input = options.input;
  result.mode = DetectionModeName(options.pipeline.mode);
  result.dense =
      options.pipeline.mode == DetectionMode::kGeometric && options.pipeline.geometric.dense;
  result.refine = result.dense && options.pipeline.geometric.refine_masks;
  result.max_features = options.pipeline.tracker.max_features;
  const ScopedOpenCvThreads threads(options.opencv_threads);
  result.opencv_threads = cv::getNumThreads();

  // The first frame decides the size; it is read again (and timed) by the loop below.
  std::unique_ptr<FrameSource> source = FrameSource::Open(options.input);
  cv::Mat frame;
  if (!source->Read(&frame)) {
    throw std::runtime_error(source->error().empty() ? options.input + ": no frame could be read"
                                                     : source->error());
  }
  result.native_size = frame.size();
  const std::optional<double> source_fps = source->fps();
  source.reset();
  const bool resize = options.resize && *options.resize != result.native_size;
  result.size = resize ? *options.resize : result.native_size;

  // Camera, height and frame rate exactly as `foeground run` derives them.
  Camera camera;
  if (!options.calib.empty()) {
    camera = LoadCalibration(options.calib).camera;
    CheckCalibrationSize(camera, options.calib, result.native_size, options.input);
  } else {
    camera = Camera::Approximate(result.native_size.width, result.native_size.height);
  }
  if (options.camera_height_m) camera.camera_height_m = options.camera_height_m;
  if (options.fps) camera.fps = options.fps;
  camera.Check();
  if (resize) camera = ScaleCamera(camera, result.size);
  const std::optional<double> fps = camera.fps ? camera.fps : source_fps;
  const std::optional<double> height =
      options.calib.empty() ? std::nullopt : camera.camera_height_m;

  cv::Mat ignore;
  if (!options.ignore_mask.empty()) {
    ignore = ReadIgnoreMask(options.ignore_mask, result.native_size);
    if (resize) cv::resize(ignore, ignore, result.size, 0, 0, cv::INTER_NEAREST);
  }

  Pipeline pipeline(camera, height, fps, result.size, options.pipeline, ignore);
  // The outputs, written as `foeground run` writes them (tools/run.cc).
  std::unique_ptr<RunWriter> writer;
  if (!options.write_dir.empty()) {
    RunWriterOptions w;
    w.write_video = options.write_video;
    w.video_fps = fps.value_or(25.0);
    w.mode = result.mode;
    w.queue_frames = options.pipeline_decode ? 2 : 0;
    w.record_frame_ms = true;  // the stage "write"
    writer = std::make_unique<RunWriter>(options.write_dir, result.size, w);
    result.write_dir = options.write_dir;
  }
  // The classified frames' ordinals (0 = the first frame processed), to find their write times.
  std::vector<int> classified_ordinals;
  result.peak_rss_is_per_run = ResetPeakRss();

  Samples samples;
  double vectors = 0.0;
  // Pipelined (default): the decoding runs on a thread of its own, a bounded queue ahead, as in
  // `foeground run`; its time per frame is measured there, and "wait" is how long the
  // processing waited for a decoded frame (0 when the decoder keeps ahead).
  // Pipeline::Process uses the next frame in geometric mode only.
  result.lookahead = options.lookahead && options.pipeline.mode == DetectionMode::kGeometric;
  std::unique_ptr<FrameSource> frames = std::make_unique<LoopingSource>(options.input);
  PrefetchingFrameSource* prefetch = nullptr;
  if (options.pipeline_decode) {
    // The gray images too, on the decoding thread, as `foeground run` makes them: not when the
    // frames are resized here (after decoding), nor with the lookahead, whose helper converts
    // the next frame.
    auto p = std::make_unique<PrefetchingFrameSource>(std::move(frames), 2,
                                                      !resize && !result.lookahead);
    prefetch = p.get();
    frames = std::move(p);
  }
  result.pipelined = options.pipeline_decode;
  result.concurrent_detection = options.pipeline.concurrent_detection;
  result.concurrent_dense = options.pipeline.concurrent_dense &&
                            options.pipeline.mode == DetectionMode::kGeometric &&
                            options.pipeline.geometric.dense;
  // One decoded (and resized) frame with what reading it cost.
  struct Input {
    cv::Mat image;     // what the pipeline gets
    cv::Mat gray;      // its gray image, when made on the decoding thread
    cv::Mat decoded;   // as read
    bool starts_pass;  // the first frame of a pass over the input
    double decode_ms, gray_ms, wait_ms, resize_ms;
  };
  const auto read = [&](Input* in) {
    Stopwatch watch;
    in->decoded = cv::Mat();  // a buffer of its own: the last one may still be in use
    // LoopingSource never ends: it throws instead.
    if (prefetch) {
      prefetch->Read(&in->decoded, &in->gray);
    } else {
      frames->Read(&in->decoded);
      in->gray = cv::Mat();
    }
    const double read_ms = watch.LapMs();
    in->decode_ms = prefetch ? prefetch->last_decode_ms() : read_ms;
    in->gray_ms = prefetch ? prefetch->last_gray_ms() : 0.0;
    in->wait_ms = prefetch ? read_ms : 0.0;
    if (in->decoded.size() != result.native_size) {
      throw std::runtime_error(
          options.input + ": frame " + std::to_string(frames->next_index() - 1) + " is " +
          SizeText(in->decoded.size()) + ", expected " + SizeText(result.native_size));
    }
    in->starts_pass = frames->next_index() == 1;
    in->resize_ms = 0.0;
    in->image = in->decoded;
    if (resize) {
      const bool shrink = result.size.area() < result.native_size.area();
      cv::resize(in->decoded, in->image, result.size, 0, 0,
                 shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
      in->resize_ms = watch.LapMs();
    }
  };
  const Stopwatch wall;
  const double cpu_start = CpuSeconds();
  Input current, next;
  read(&current);
  while (result.frames < options.frames) {
    // Lookahead: the next frame is read before this one is processed, so that the pipeline can
    // start tracking it while this one is classified (Pipeline::Process with `next`). Not across
    // a pass boundary: the pipeline is reset there.
    const bool more = result.frames + 1 < options.frames;
    if (more) read(&next);
    // The jump from the last frame back to the first is not motion.
    if (current.starts_pass) {
      ++result.passes;
      if (result.frames > 0) pipeline.Reset();
    }
    const cv::Mat ahead = options.lookahead && more && !next.starts_pass ? next.image : cv::Mat();
    PipelineTimings t;
    Stopwatch watch;
    FrameResult r = pipeline.Process(current.image, &t, ahead, current.gray);
    // The work of this frame: its own decode, gray conversion and resize (done one iteration
    // earlier when read ahead, and the first two on the decoding thread when pipelined) and its
    // processing; the next frame's read is the next frame's. Its writing is added below, once
    // the writer has written it.
    const double frame_ms = current.decode_ms + current.gray_ms + current.resize_ms + watch.LapMs();
    const size_t num_vectors = r.vectors.size();
    // A frame the reader does not write again (a new buffer per read; resizing allocates).
    if (writer) writer->Write(current.image, std::move(r));
    ++result.frames;
    const Input done = current;
    if (more) std::swap(current, next);
    // Frames without a previous frame skip classification: their stage times would only dilute
    // the per-stage figures. They still count in the end-to-end rate.
    if (!t.classified) continue;
    classified_ordinals.push_back(result.frames - 1);
    ++result.classified_frames;
    vectors += static_cast<double>(num_vectors);
    samples.decode.push_back(done.decode_ms);
    samples.wait.push_back(done.wait_ms);
    samples.resize.push_back(done.resize_ms);
    // Wherever it was made: on the decoding thread (pipelined) or in Process.
    samples.gray.push_back(done.gray_ms + t.gray_ms);
    samples.tracking.push_back(t.tracking_ms);
    samples.pyramid.push_back(t.pyramid_ms);
    samples.lk.push_back(t.lk_ms);
    samples.detection.push_back(t.detection_ms);
    samples.ego.push_back(t.ego_motion_ms);
    samples.classification.push_back(t.classification_ms);
    samples.dense_flow.push_back(t.dense_flow_ms);
    samples.dense.push_back(t.dense_ms);
    samples.masks.push_back(t.masks_ms);
    samples.frame.push_back(frame_ms);
  }
  // Written, flushed, checked and renamed into place: part of the run, as in `foeground run`.
  if (writer) {
    writer->Finish();
    const std::vector<double>& w = writer->frame_write_ms();
    for (size_t k = 0; k < classified_ordinals.size(); ++k) {
      const size_t ordinal = static_cast<size_t>(classified_ordinals[k]);
      const double ms = ordinal < w.size() ? w[ordinal] : 0.0;
      samples.write.push_back(ms);
      samples.frame[k] += ms;
    }
  }
  result.wall_s = wall.ElapsedMs() / 1000.0;
  result.frames_per_s = result.wall_s > 0.0 ? result.frames / result.wall_s : 0.0;
  result.cpu_ms_per_frame = (CpuSeconds() - cpu_start) * 1000.0 / result.frames;
  result.mean_vectors = result.classified_frames > 0 ? vectors / result.classified_frames : 0.0;
  result.peak_rss_mb = PeakRssMb();

  result.stages.push_back(Stats("decode", samples.decode));
  if (result.pipelined) result.stages.push_back(Stats("wait", samples.wait));
  if (resize) result.stages.push_back(Stats("resize", samples.resize));
  result.stages.push_back(Stats("gray", samples.gray));
  result.stages.push_back(Stats("tracking", samples.tracking));
  result.stages.push_back(Stats("pyramid", samples.pyramid));
  result.stages.push_back(Stats("LK", samples.lk));
  result.stages.push_back(Stats("detection", samples.detection));
  result.stages.push_back(Stats("ego-motion", samples.ego));
  result.stages.push_back(Stats("classification", samples.classification));
  result.stages.push_back(Stats("dense flow", samples.dense_flow));
  result.stages.push_back(Stats("dense", samples.dense));
  result.stages.push_back(Stats("masks/objects", samples.masks));
  if (writer) result.stages.push_back(Stats("write", samples.write));
  result.stages.push_back(Stats("frame", samples.frame));
  return result;
}

std::vector<int> DefaultSweepFeatures() { return {250, 500, 1000, 2000, 4000}; }

std::vector<cv::Size> DefaultSweepSizes() {
  return {{640, 360}, {960, 540}, {1280, 720}, {1920, 1080}};
}

std::vector<SweepRow> RunSweep(const BenchOptions& options, const std::vector<int>& features,
                               const std::vector<cv::Size>& sizes) {
  std::vector<SweepRow> rows;
  // The rows write nothing: one directory cannot hold the outputs of several runs.
  BenchOptions base = options;
  base.write_dir.clear();
  for (int n : features) {
    BenchOptions o = base;
    o.pipeline.tracker.max_features = n;
    rows.push_back({"features", RunBench(o)});
  }
  for (const cv::Size& size : sizes) {
    BenchOptions o = base;
    o.resize = size;
    rows.push_back({"resolution", RunBench(o)});
  }
  return rows;
}

namespace {

std::string Format(const char* format, double a) {
  char text[64];
  std::snprintf(text, sizeof(text), format, a);
  return text;
}

std::string Pad(const std::string& s, size_t width) {
  return s.size() >= width ? s : s + std::string(width - s.size(), ' ');
}

std::string PadLeft(const std::string& s, size_t width) {
  return s.size() >= width ? s : std::string(width - s.size(), ' ') + s;
}

std::string ModeText(const BenchResult& r) {
  if (r.mode != "geometric") return r.mode;
  return r.mode + (r.dense ? (r.refine ? " (dense)" : " (dense, no refinement)") : " (no dense)");
}

const StageStats* FindStage(const BenchResult& r, const std::string& name) {
  for (const StageStats& s : r.stages) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

}  // namespace

std::string FormatBenchResult(const BenchResult& r) {
  std::ostringstream out;
  out << r.input << ": " << ModeText(r) << ", " << SizeText(r.size);
  if (r.size != r.native_size) out << " (resized from " << SizeText(r.native_size) << ")";
  out << ", max_features " << r.max_features << ", " << r.frames << " frames (" << r.passes
      << (r.passes == 1 ? " pass" : " passes") << ", " << r.classified_frames
      << " with flow), OpenCV threads " << r.opencv_threads
      << (r.pipelined ? ", decoding on its own thread" : ", not pipelined")
      << (r.lookahead ? ", lookahead tracking" : "")
      << (r.concurrent_detection ? ", concurrent detection" : "")
      << (r.concurrent_dense ? ", concurrent dense flow" : "")
      << (r.write_dir.empty() ? "" : ", outputs written to " + r.write_dir) << "\n";
  out << Pad("stage", 16) << PadLeft("mean ms", 10) << PadLeft("p95 ms", 10) << "\n";
  for (const StageStats& s : r.stages) {
    // The parts of "tracking", indented under it.
    const bool part = s.name == "pyramid" || s.name == "LK";
    out << Pad((part ? "  " : "") + s.name, 16) << PadLeft(Format("%.3f", s.mean_ms), 10)
        << PadLeft(Format("%.3f", s.p95_ms), 10) << "\n";
  }
  out << "end to end: " << Format("%.1f", r.frames_per_s) << " frames/s (" << r.frames
      << " frames in " << Format("%.2f", r.wall_s) << " s, decode included)\n";
  out << "CPU time: " << Format("%.2f", r.cpu_ms_per_frame)
      << " ms/frame (user + system, all threads)\n";
  out << "flow vectors per frame: " << Format("%.0f", r.mean_vectors) << "\n";
  out << "peak resident memory: " << Format("%.1f", r.peak_rss_mb) << " MB"
      << (r.peak_rss_is_per_run ? "" : " (process peak: could not be reset before the run)")
      << "\n";
  return out.str();
}

std::string FormatSweep(const std::vector<SweepRow>& rows) {
  std::ostringstream out;
  if (!rows.empty()) {
    out << "sweep: " << ModeText(rows[0].result) << ", " << rows[0].result.frames
        << " frames per row; ms = mean per frame\n";
  }
  static const char* const kColumns[] = {
      "tracking", "detection", "ego-motion", "classification", "dense", "masks/objects", "frame"};
  out << Pad("axis", 11) << Pad("size", 10) << PadLeft("features", 9) << PadLeft("vectors", 8);
  for (const char* c : kColumns) out << PadLeft(c, 15);
  out << PadLeft("frames/s", 10) << PadLeft("CPU ms", 8) << PadLeft("peak MB", 9) << "\n";
  for (const SweepRow& row : rows) {
    const BenchResult& r = row.result;
    out << Pad(row.axis, 11) << Pad(SizeText(r.size), 10)
        << PadLeft(std::to_string(r.max_features), 9) << PadLeft(Format("%.0f", r.mean_vectors), 8);
    for (const char* c : kColumns) {
      const StageStats* s = FindStage(r, c);
      out << PadLeft(s ? Format("%.2f", s->mean_ms) : "-", 15);
    }
    out << PadLeft(Format("%.1f", r.frames_per_s), 10)
        << PadLeft(Format("%.1f", r.cpu_ms_per_frame), 8)
        << PadLeft(Format("%.0f", r.peak_rss_mb) + (r.peak_rss_is_per_run ? "" : "*"), 9) << "\n";
  }
  return out.str();
}

std::string FormatMachine(const MachineInfo& m) {
  std::ostringstream out;
  out << "machine: " << m.cpus << " logical CPUs, load average ";
  if (m.load1) {
    out << Format("%.2f", *m.load1) << " " << Format("%.2f", *m.load5) << " "
        << Format("%.2f", *m.load15);
  } else {
    out << "unknown";
  }
  out << ", " << m.date << "\n";
  return out.str();
}

nlohmann::json BenchResultToJson(const BenchResult& r) {
  nlohmann::json stages = nlohmann::json::object();
  for (const StageStats& s : r.stages) {
    stages[s.name] = {{"mean_ms", s.mean_ms}, {"p95_ms", s.p95_ms}};
  }
  return {
      {"input", r.input},
      {"mode", r.mode},
      {"dense", r.dense},
      {"refine", r.refine},
      {"size", {r.size.width, r.size.height}},
      {"native_size", {r.native_size.width, r.native_size.height}},
      {"max_features", r.max_features},
      {"frames", r.frames},
      {"classified_frames", r.classified_frames},
      {"passes", r.passes},
      {"opencv_threads", r.opencv_threads},
      {"pipelined", r.pipelined},
      {"lookahead", r.lookahead},
      {"concurrent_detection", r.concurrent_detection},
      {"concurrent_dense", r.concurrent_dense},
      {"write_dir", r.write_dir.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.write_dir)},
      {"stages", stages},
      {"wall_s", r.wall_s},
      {"frames_per_s", r.frames_per_s},
      {"cpu_ms_per_frame", r.cpu_ms_per_frame},
      {"mean_vectors", r.mean_vectors},
      {"peak_rss_mb", r.peak_rss_mb},
      {"peak_rss_is_per_run", r.peak_rss_is_per_run}};
}

nlohmann::json BenchReportToJson(const BenchResult* run, const std::vector<SweepRow>* sweep,
                                 const MachineInfo& machine) {
  auto optional = [](const std::optional<double>& v) {
    return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
  };
  nlohmann::json j;
  j["machine"] = {{"cpus", machine.cpus},
                  {"load_average",
                   {optional(machine.load1), optional(machine.load5), optional(machine.load15)}},
                  {"date", machine.date}};
  j["run"] = run ? BenchResultToJson(*run) : nlohmann::json(nullptr);
  if (sweep) {
    nlohmann::json rows = nlohmann::json::array();
    for (const SweepRow& row : *sweep) {
      nlohmann::json r = BenchResultToJson(row.result);
      r["axis"] = row.axis;
      rows.push_back(r);
    }
    j["sweep"] = rows;
  } else {
    j["sweep"] = nullptr;
  }
  return j;
}

}  // namespace foeground::bench
