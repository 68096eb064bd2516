#pragma once

#include <fstream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "foeground/detect/frame_result.h"

namespace foeground {

struct RunWriterOptions {
  // Write overlay.mp4 (frames with the vectors in the paper's colours, FOE and speed).
  bool write_video = true;
  // Write masks/%06d.png.
  bool write_masks = true;
  // Also write every overlay frame as overlay/%06d.png (for figures and inspection).
  bool write_overlay_png = false;
  // Frame rate stored in overlay.mp4, frames per second. > 0.
  double video_fps = 25.0;
  // Detection mode name recorded in frames.jsonl.
  std::string mode = "paper";

  void Check() const;
};

// The one JSON object of frames.jsonl for a frame (schema in README "Output formats"). Never
// contains NaN or infinity: missing values are null.
nlohmann::json FrameResultToJson(const FrameResult& result, const std::string& mode);

// Draws the paper's colour code on `image` (BGR): red outliers, green static, blue moving, the
// FOE as a yellow cross, the speed estimate as text.
void DrawOverlay(const FrameResult& result, cv::Mat* image);

// Writes a run's outputs into a directory. Every file is written under a temporary name and
// renamed when complete: frames.jsonl, vectors.csv and overlay.mp4 at Finish(), each mask as
// soon as it is written. A run that dies leaves no file that looks like a finished result.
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

  // frame: the input frame (BGR or gray) the result belongs to.
  void Write(const cv::Mat& frame, const FrameResult& result);
  // Flushes, checks and renames everything into place; nothing is renamed unless all of it was
  // written (the video is read back: cv::VideoWriter does not report write errors). Throws
  // std::runtime_error on a write failure.
  void Finish();

 private:
  std::string Path(const std::string& name) const;
  void CheckStreams() const;
  void CheckVideo() const;

  std::string dir_;
  cv::Size size_;
  RunWriterOptions options_;
  std::ofstream frames_, vectors_;
  cv::VideoWriter video_;
  int video_frames_ = 0;  // frames given to video_
  cv::Mat canvas_;
  bool finished_ = false;
};

}  // namespace foeground
