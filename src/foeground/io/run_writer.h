#pragma once

#include <exception>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "foeground/detect/frame_result.h"
#include "foeground/io/bounded_queue.h"

namespace foeground {

struct RunWriterOptions {
  // Write overlay.mp4 (frames with the vectors in the paper's colours, FOE and speed).
  bool write_video = true;
  // Write masks/%06d.png.
  bool write_masks = true;
  // Also write every overlay frame as overlay/%06d.png (for figures and inspection).
  bool write_overlay_png = false;
  // Also write tracks.csv: the tracked points in the input format of `foeground classify`
  // (frame,track_id,x,y,aperture_xx,aperture_xy,aperture_yy), so that classify can be fed
  // exactly what run's tracker saw. A point's aperture is that of the vector ending at it, the
  // identity for a newly detected feature (it is no vector's end).
  bool write_tracks = false;
  // Frame rate stored in overlay.mp4, frames per second. > 0.
  double video_fps = 25.0;
  // Detection mode name recorded in frames.jsonl.
  std::string mode = "paper";
  // 0: Write() writes on the caller's thread. N >= 1: a writer thread of its own writes, and
  // Write() only queues the frame, waiting while N frames are queued (bounded: a writer that
  // falls behind slows the run down instead of holding the frames in memory). The files are
  // byte for byte the same either way.
  int queue_frames = 0;
  // Keep how long writing each frame took (frame_write_ms()): one number a frame for the whole
  // run, so off unless asked for (`foeground bench --write` asks; `run` does not).
  bool record_frame_ms = false;

  void Check() const;
};

// The one JSON object of frames.jsonl for a frame (schema in README "Output formats"). Never
// contains NaN or infinity: missing values are null.
nlohmann::json FrameResultToJson(const FrameResult& result, const std::string& mode);

// Draws the paper's colour code on `image` (BGR): red outliers, green static, blue moving, the
// FOE as a yellow cross, the speed estimate as text.
void DrawOverlay(const FrameResult& result, cv::Mat* image);

// Writes a run's outputs into a directory. Every file is written under a temporary name and
// renamed when complete: frames.jsonl, vectors.csv, tracks.csv and overlay.mp4 at Finish(), each
// mask as soon as it is written. A run that dies leaves no file that looks like a finished result.
// A write error (disk full) throws std::runtime_error "<dir>/<file>: write failed (<reason>)"
// from Write() or Finish(); the temporaries are removed when the writer is destroyed, and the
// masks already written stay.
class RunWriter {
 public:
  // Creates out_dir (and out_dir/masks) if needed. Throws std::runtime_error naming the path when
  // it cannot.
  RunWriter(const std::string& out_dir, cv::Size frame_size, const RunWriterOptions& options);
  ~RunWriter();
  RunWriter(const RunWriter&) = delete;
  RunWriter& operator=(const RunWriter&) = delete;

  // frame: the input frame (BGR or gray) the result belongs to; with a writer thread it is
  // read later, so its pixels must not be overwritten in place afterwards (a new cv::Mat per
  // frame, as FrameSource::Read gives, is fine). Throws std::runtime_error on a write failure
  // (with a writer thread: the failure of an earlier frame, at the next Write or Finish).
  void Write(const cv::Mat& frame, const FrameResult& result);
  void Write(const cv::Mat& frame, FrameResult&& result);
  // Writes what is queued, then flushes, checks and renames everything into place; nothing is
  // renamed unless all of it was written (the video is read back: cv::VideoWriter does not
  // report write errors). Throws
  // std::runtime_error on a write failure.
  void Finish();

  // With options.record_frame_ms, how long writing each frame took (its frames.jsonl line,
  // vectors.csv rows, mask, overlay frame), milliseconds, in the order written: on the writer
  // thread when there is one; empty otherwise. Read it after Finish() (the writer thread then
  // is done with it).
  const std::vector<double>& frame_write_ms() const { return frame_write_ms_; }

 private:
  struct Job {
    cv::Mat frame;
    FrameResult result;
  };
  std::string Path(const std::string& name) const;
  void CheckStreams() const;
  void CheckVideo() const;
  // WriteFrame, timed into frame_write_ms_ when options_.record_frame_ms.
  void WriteNow(const cv::Mat& frame, const FrameResult& result);
  void WriteFrame(const cv::Mat& frame, const FrameResult& result);
  void WriterLoop();
  // Rethrows the writer thread's failure, if any.
  void ThrowIfFailed();

  std::string dir_;
  cv::Size size_;
  RunWriterOptions options_;
  // Appends the tracks.csv rows of `r`'s frame to tracks_rows_, and writes the previous
  // frame's (see write_tracks).
  void WriteTracks(const FrameResult& r);
  std::ofstream frames_, vectors_, tracks_;
  // tracks.csv lags one frame: a feature detected at frame f is known only from the first
  // vector of its track, at f + 1. The rows of the last frame written and its tracks' ids.
  std::string tracks_rows_;
  int tracks_frame_ = -1;
  std::vector<std::int64_t> tracks_ids_;
  cv::VideoWriter video_;
  int video_frames_ = 0;  // frames given to video_
  cv::Mat canvas_;
  std::string row_;
  bool finished_ = false;
  // The writer thread (queue_frames >= 1) and what it failed with.
  std::unique_ptr<BoundedQueue<Job>> queue_;
  std::thread thread_;
  std::exception_ptr failure_;
  std::vector<double> frame_write_ms_;
};

}  // namespace foeground
