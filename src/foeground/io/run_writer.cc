#include "foeground/io/run_writer.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "foeground/core/stopwatch.h"
#include "foeground/io/atomic_file.h"

namespace foeground {
namespace fs = std::filesystem;
namespace {

constexpr const char* kFramesTmp = "frames.jsonl.tmp";
constexpr const char* kVectorsTmp = "vectors.csv.tmp";
constexpr const char* kTracksTmp = "tracks.csv.tmp";
// OpenCV picks the container from the extension, so the temporary name must end in .mp4.
constexpr const char* kVideoTmp = "overlay.tmp.mp4";

// Rounds to 1/1000 (pixels, km/h): outputs stay readable and diffs stable.
double Round3(double v) { return std::round(v * 1000.0) / 1000.0; }

nlohmann::json NumberOrNull(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return nullptr;
  return Round3(*v);
}

void RenameInto(const std::string& from, const std::string& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (ec)
    throw std::runtime_error(to + ": cannot move the finished file into place: " + ec.message());
}

// Why a stream failed. A stream keeps no error code, but the write(2) that failed set errno just
// before; only the errors a write can have are trusted, anything else is a guess.
std::string StreamError() {
  const int e = errno;
  if (e == ENOSPC || e == EFBIG || e == EDQUOT || e == EIO || e == EROFS) return std::strerror(e);
  return "disk full?";
}

// PNG encoded in memory and written with WriteFileAtomic: cv::imwrite would report a full disk
// only as `false` (and print libpng's own line on stderr).
void WritePngAtomic(const std::string& path, const cv::Mat& image) {
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", image, png)) throw std::runtime_error(path + ": cannot encode PNG");
  WriteFileAtomic(path, png);
}

}  // namespace

void RunWriterOptions::Check() const {
  if (!(video_fps > 0.0) || !std::isfinite(video_fps)) {
    throw std::invalid_argument("RunWriterOptions.video_fps must be > 0");
  }
  if (queue_frames < 0) throw std::invalid_argument("RunWriterOptions.queue_frames must be >= 0");
}

nlohmann::json FrameResultToJson(const FrameResult& r, const std::string& mode) {
  nlohmann::json j;
  j["frame"] = r.frame_index;
  if (r.foe && r.foe->allFinite()) {
    j["foe"] = {Round3(r.foe->x()), Round3(r.foe->y())};
  } else {
    j["foe"] = nullptr;
  }
  j["speed_kmh"] = NumberOrNull(r.speed_kmh);
  j["n_vectors"] = static_cast<int>(r.vectors.size());
  j["n_static"] = r.Count(VectorLabel::kStatic);
  j["n_moving"] = r.Count(VectorLabel::kMoving);
  j["n_outlier"] = r.Count(VectorLabel::kOutlier);
  nlohmann::json objects = nlohmann::json::array();
  for (const DetectedObject& o : r.objects) {
    nlohmann::json oj;
    oj["box"] = {o.box.x, o.box.y, o.box.width, o.box.height};
    if (o.id >= 0) oj["id"] = o.id;
    oj["n_vectors"] = o.num_vectors;
    oj["distance_m"] = NumberOrNull(o.distance_m);
    objects.push_back(oj);
  }
  j["objects"] = objects;
  j["speed_sigma_kmh"] = NumberOrNull(r.speed_sigma_kmh);
  j["contracting"] = r.contracting;
  j["stationary"] = r.stationary;
  if (r.estimated_camera_height_m) j["camera_height_m"] = NumberOrNull(r.estimated_camera_height_m);
  j["flow_scale"] = NumberOrNull(r.flow_scale);
  j["mode"] = mode;
  if (!r.note.empty()) j["note"] = r.note;
  return j;
}

void DrawOverlay(const FrameResult& r, cv::Mat* image) {
  static const cv::Scalar kColour[] = {
      cv::Scalar(0, 200, 0),  // static: green
      cv::Scalar(255, 0, 0),  // moving: blue
      cv::Scalar(0, 0, 255),  // outlier: red
  };
  const int thickness = std::max(1, image->cols / 640);
  for (size_t i = 0; i < r.vectors.size(); ++i) {
    const cv::Scalar& c = kColour[static_cast<int>(r.labels[i])];
    const cv::Point2d a(r.vectors[i].p0.x(), r.vectors[i].p0.y());
    const cv::Point2d b(r.vectors[i].p1.x(), r.vectors[i].p1.y());
    cv::line(*image, a, b, c, thickness, cv::LINE_AA);
    cv::circle(*image, b, thickness + 1, c, cv::FILLED, cv::LINE_AA);
  }
  for (const DetectedObject& o : r.objects) {
    cv::rectangle(*image, o.box, cv::Scalar(255, 128, 0), thickness, cv::LINE_AA);
  }
  if (r.foe) {
    const cv::Point2d f(r.foe->x(), r.foe->y());
    const int s = 12 * thickness;
    cv::line(*image, f - cv::Point2d(s, 0), f + cv::Point2d(s, 0), cv::Scalar(0, 255, 255),
             thickness + 1, cv::LINE_AA);
    cv::line(*image, f - cv::Point2d(0, s), f + cv::Point2d(0, s), cv::Scalar(0, 255, 255),
             thickness + 1, cv::LINE_AA);
  }
  char text[128];
  if (r.speed_kmh) {
    std::snprintf(text, sizeof(text), "frame %d  speed %.1f km/h%s", r.frame_index, *r.speed_kmh,
                  r.contracting ? " (reverse)" : "");
  } else {
    std::snprintf(text, sizeof(text), "frame %d  speed n/a", r.frame_index);
  }
  const double scale = 0.6 * thickness;
  cv::putText(*image, text, {10, 30 * thickness}, cv::FONT_HERSHEY_SIMPLEX, scale,
              cv::Scalar(0, 0, 0), 3 * thickness, cv::LINE_AA);
  cv::putText(*image, text, {10, 30 * thickness}, cv::FONT_HERSHEY_SIMPLEX, scale,
              cv::Scalar(255, 255, 255), thickness, cv::LINE_AA);
}

RunWriter::RunWriter(const std::string& out_dir, cv::Size frame_size,
                     const RunWriterOptions& options)
    : dir_(out_dir), size_(frame_size), options_(options) {
  options_.Check();
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec || !fs::is_directory(dir_)) {
    throw std::runtime_error(dir_ + ": cannot create output directory" +
                             (ec ? ": " + ec.message() : std::string()));
  }
  if (options_.write_overlay_png) {
    fs::create_directories(Path("overlay"), ec);
    if (ec) throw std::runtime_error(Path("overlay") + ": cannot create: " + ec.message());
  }
  if (options_.write_masks) {
    fs::create_directories(Path("masks"), ec);
    if (ec) throw std::runtime_error(Path("masks") + ": cannot create: " + ec.message());
  }
  frames_.open(Path(kFramesTmp), std::ios::trunc);
  vectors_.open(Path(kVectorsTmp), std::ios::trunc);
  if (!frames_ || !vectors_) throw std::runtime_error(dir_ + ": output directory is not writable");
  vectors_ << "frame,track_id,x0,y0,x1,y1,label\n";
  if (options_.write_tracks) {
    tracks_.open(Path(kTracksTmp), std::ios::trunc);
    if (!tracks_) throw std::runtime_error(dir_ + ": output directory is not writable");
    tracks_ << "frame,track_id,x,y,aperture_xx,aperture_xy,aperture_yy\n";
  }
  if (options_.write_video) {
    video_.open(Path(kVideoTmp), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                options_.video_fps, size_, true);
    if (!video_.isOpened())
      throw std::runtime_error(Path("overlay.mp4") + ": cannot open the video encoder");
  }
  if (options_.queue_frames > 0) {
    queue_ = std::make_unique<BoundedQueue<Job>>(static_cast<size_t>(options_.queue_frames));
    thread_ = std::thread([this] { WriterLoop(); });
  }
}

void RunWriter::WriterLoop() {
  Job job;
  while (queue_->Pop(&job)) {
    try {
      WriteNow(job.frame, job.result);
    } catch (...) {
      // Kept for the caller's next Write/Finish; the queue refuses further frames.
      failure_ = std::current_exception();
      queue_->Cancel();
      return;
    }
    job = Job();  // release the frame now, not when the next one arrives
  }
}

void RunWriter::ThrowIfFailed() {
  if (!failure_) return;
  if (thread_.joinable()) thread_.join();
  std::rethrow_exception(failure_);
}

RunWriter::~RunWriter() {
  if (thread_.joinable()) {
    // Abandoned mid-run: the frames still queued are not written (the run failed anyway).
    queue_->Cancel();
    thread_.join();
  }
  if (finished_) return;
  // Abandoned (an exception unwound past us): remove the temporaries, never rename them.
  frames_.close();
  vectors_.close();
  tracks_.close();
  video_.release();
  std::error_code ec;
  fs::remove(Path(kFramesTmp), ec);
  fs::remove(Path(kVectorsTmp), ec);
  fs::remove(Path(kTracksTmp), ec);
  fs::remove(Path(kVideoTmp), ec);
}

std::string RunWriter::Path(const std::string& name) const {
  return (fs::path(dir_) / name).string();
}

void RunWriter::Write(const cv::Mat& frame, const FrameResult& result) {
  if (!queue_) {
    WriteNow(frame, result);
    return;
  }
  Write(frame, FrameResult(result));
}

void RunWriter::Write(const cv::Mat& frame, FrameResult&& result) {
  if (!queue_) {
    WriteNow(frame, result);
    return;
  }
  if (finished_) throw std::logic_error("RunWriter::Write after Finish");
  // A failed writer has cancelled the queue: Push fails and the failure is rethrown. The
  // failure is read only after Push returns false (or the thread is joined), when the writer
  // thread has stored it.
  if (!queue_->Push(Job{frame, std::move(result)})) {
    if (thread_.joinable()) thread_.join();
    ThrowIfFailed();
    throw std::logic_error("RunWriter::Write after the writer stopped");
  }
}

void RunWriter::WriteNow(const cv::Mat& frame, const FrameResult& r) {
  if (!options_.record_frame_ms) {
    WriteFrame(frame, r);
    return;
  }
  const Stopwatch watch;
  WriteFrame(frame, r);
  frame_write_ms_.push_back(watch.ElapsedMs());
}

void RunWriter::WriteFrame(const cv::Mat& frame, const FrameResult& r) {
  if (r.frame_index > 0) frames_ << FrameResultToJson(r, options_.mode).dump() << '\n';
  // Coordinates in the shortest form that reads back as the same double: `foeground classify`
  // on these tracks then sees bit-identical vectors and reproduces the labels exactly (with
  // three decimals a few paper-mode labels near a threshold flipped).
  std::string& row = row_;
  for (size_t i = 0; i < r.vectors.size(); ++i) {
    const FlowVector& v = r.vectors[i];
    row = std::to_string(r.frame_index) + ',' + std::to_string(v.track_id);
    for (double c : {v.p0.x(), v.p0.y(), v.p1.x(), v.p1.y()}) {
      char num[32];
      const auto res = std::to_chars(num, num + sizeof(num), c);
      row += ',';
      row.append(num, res.ptr);
    }
    row += ',';
    row += LabelName(r.labels[i]);
    row += '\n';
    vectors_ << row;
  }
  if (options_.write_tracks) WriteTracks(r);
  CheckStreams();
  if (options_.write_masks) {
    char name[32];
    std::snprintf(name, sizeof(name), "masks/%06d.png", r.frame_index);
    WritePngAtomic(Path(name), r.mask.empty() ? cv::Mat::zeros(size_, CV_8UC1) : r.mask);
  }
  if (options_.write_video || options_.write_overlay_png) {
    if (frame.channels() == 1) {
      cv::cvtColor(frame, canvas_, cv::COLOR_GRAY2BGR);
    } else {
      frame.copyTo(canvas_);
    }
    DrawOverlay(r, &canvas_);
    if (options_.write_video) {
      video_.write(canvas_);
      ++video_frames_;
    }
    if (options_.write_overlay_png) {
      char name[40];
      std::snprintf(name, sizeof(name), "overlay/%06d.png", r.frame_index);
      WritePngAtomic(Path(name), canvas_);
    }
  }
}

namespace {
void AppendNumber(double value, std::string* row) {
  char num[32];
  const auto res = std::to_chars(num, num + sizeof(num), value);
  *row += ',';
  row->append(num, res.ptr);
}

void AppendTrackRow(int frame, std::int64_t id, const Eigen::Vector2d& p,
                    const Eigen::Matrix2d& aperture, std::string* rows) {
  *rows += std::to_string(frame) + ',' + std::to_string(id);
  for (double c : {p.x(), p.y(), aperture(0, 0), aperture(0, 1), aperture(1, 1)}) {
    AppendNumber(c, rows);
  }
  *rows += '\n';
}
}  // namespace

void RunWriter::WriteTracks(const FrameResult& r) {
  // The previous frame's rows, completed by the features born there: the start points of this
  // frame's vectors whose track had no vector then (rows in the order classify's own test
  // rebuilds them: the vectors' end points, then the births). Consecutive frames only: after
  // a gap nothing chains.
  if (tracks_frame_ >= 0) {
    if (r.frame_index == tracks_frame_ + 1) {
      std::sort(tracks_ids_.begin(), tracks_ids_.end());
      for (const FlowVector& v : r.vectors) {
        if (!std::binary_search(tracks_ids_.begin(), tracks_ids_.end(), v.track_id)) {
          AppendTrackRow(tracks_frame_, v.track_id, v.p0, Eigen::Matrix2d::Identity(),
                         &tracks_rows_);
        }
      }
    }
    tracks_ << tracks_rows_;
  }
  tracks_rows_.clear();
  tracks_ids_.clear();
  for (const FlowVector& v : r.vectors) {
    AppendTrackRow(r.frame_index, v.track_id, v.p1, v.aperture, &tracks_rows_);
    tracks_ids_.push_back(v.track_id);
  }
  tracks_frame_ = r.frame_index;
}

void RunWriter::CheckStreams() const {
  if (!frames_)
    throw std::runtime_error(Path("frames.jsonl") + ": write failed (" + StreamError() + ")");
  if (!vectors_)
    throw std::runtime_error(Path("vectors.csv") + ": write failed (" + StreamError() + ")");
  if (options_.write_tracks && !tracks_)
    throw std::runtime_error(Path("tracks.csv") + ": write failed (" + StreamError() + ")");
}

// cv::VideoWriter reports no write error: on a full disk it leaves a file cut short, without
// the index FFmpeg writes last, and would be renamed as a finished overlay.mp4. So the video is
// opened again and must hold every frame written.
void RunWriter::CheckVideo() const {
  if (video_frames_ == 0) return;  // interrupted before the first frame: nothing to lose
  cv::VideoCapture check(Path(kVideoTmp), cv::CAP_FFMPEG);
  const double frames = check.isOpened() ? check.get(cv::CAP_PROP_FRAME_COUNT) : 0.0;
  if (frames != video_frames_) {
    throw std::runtime_error(Path("overlay.mp4") + ": write failed (the encoder wrote " +
                             (check.isOpened()
                                  ? std::to_string(static_cast<long long>(frames)) + " of " +
                                        std::to_string(video_frames_) + " frames"
                                  : std::string("an unreadable file")) +
                             "; disk full?)");
  }
}

void RunWriter::Finish() {
  if (finished_) return;
  if (thread_.joinable()) {
    queue_->Close();  // the writer drains the queue, then stops
    thread_.join();
  }
  ThrowIfFailed();
  // Nothing is renamed until every file is known complete: one failure leaves no result file.
  if (options_.write_tracks) {
    tracks_ << tracks_rows_;  // the last frame: no births known
    tracks_rows_.clear();
    tracks_.close();
  }
  frames_.close();
  vectors_.close();
  CheckStreams();
  if (options_.write_video) {
    video_.release();
    CheckVideo();
  }
  RenameInto(Path(kFramesTmp), Path("frames.jsonl"));
  RenameInto(Path(kVectorsTmp), Path("vectors.csv"));
  if (options_.write_tracks) RenameInto(Path(kTracksTmp), Path("tracks.csv"));
  if (options_.write_video) RenameInto(Path(kVideoTmp), Path("overlay.mp4"));
  finished_ = true;
}

}  // namespace foeground
