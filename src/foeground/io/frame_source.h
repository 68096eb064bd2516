#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

namespace foeground {

// A sequence of frames: a video file (anything OpenCV's FFmpeg backend decodes), a directory of
// images (sorted by file name), or a printf pattern such as frames/%06d.png (numbered from 0 or
// 1, whichever exists, until the first missing number). Frame index = position in the source,
// from 0.
class FrameSource {
 public:
  virtual ~FrameSource() = default;

  // Opens `input`, deciding by what it is. Throws std::runtime_error with one line naming the
  // input when it does not exist, is empty, or cannot be decoded at all.
  static std::unique_ptr<FrameSource> Open(const std::string& input);

  // Reads the next frame (8-bit BGR or grayscale). Returns false at the end. When a frame
  // cannot be decoded, returns false and sets error() (a one-line message naming the frame).
  virtual bool Read(cv::Mat* frame) = 0;
  // Goes back to the first frame: the next Read returns frame 0 again, next_index() is 0 and
  // error() is cleared. Returns false when this source cannot (the caller opens it anew). For
  // `foeground bench`, which loops a short clip: a video's rewind is a seek to its start, a
  // fraction of a millisecond, where a new decoder costs ~15 ms and fresh pages.
  virtual bool Rewind() { return false; }

  // Frame rate stored in the source (videos), if any.
  virtual std::optional<double> fps() const { return std::nullopt; }
  // Number of frames, if known in advance (exact for image lists, an estimate for videos).
  virtual std::optional<int> frame_count() const { return std::nullopt; }
  // What to name frame `index` in a message: its file for an image list, the video otherwise.
  virtual std::string FrameName(int /*index*/) const { return description_; }
  // Index the next Read() returns.
  int next_index() const { return next_index_; }
  const std::string& error() const { return error_; }
  const std::string& description() const { return description_; }

 protected:
  int next_index_ = 0;
  std::string error_;
  std::string description_;
};

// Reads an ignore mask (8-bit image, non-zero = never track there, e.g. the ego vehicle's hood)
// for frames of `frame_size`. Throws std::runtime_error "<path>: unreadable mask image" or
// "<path>: mask is WxH but frames are WxH".
cv::Mat ReadIgnoreMask(const std::string& path, cv::Size frame_size);
// Decodes ahead on a thread of its own: wraps `source` and keeps up to `capacity` decoded
// frames waiting (bounded: a decoder that runs ahead of the processing blocks instead of
// buffering the input). To the caller it is the wrapped source: the same frames in the same
// order, next_index(), error() and the frame count as if read directly, an error reported at
// the frame where it happened (after the frames before it), and an exception thrown by the
// wrapped source's Read rethrown by the Read that reaches it. Stopping early (destroying it
// mid-input) stops the thread after the frame it is decoding.
//
// With `make_gray`, the decoding thread also makes each frame's gray image (ToGray,
// core/gray.h), which Read(frame, gray) hands over with the frame, for Pipeline::Process to use
// instead of converting on the processing thread (0.3 ms a frame at 1280x720 off the busiest
// thread: docs/bench.md, "Session 34").
class PrefetchingFrameSource : public FrameSource {
 public:
  // capacity >= 1 frames. Starts decoding at once, from the wrapped source's next frame.
  PrefetchingFrameSource(std::unique_ptr<FrameSource> source, int capacity, bool make_gray = false);
  ~PrefetchingFrameSource() override;

  bool Read(cv::Mat* frame) override;
  // Read, and the frame's gray image: made on the decoding thread with `make_gray`, else
  // empty. Each frame's gray image is a buffer of its own, never written again by this source.
  bool Read(cv::Mat* frame, cv::Mat* gray);
  std::optional<double> fps() const override { return fps_; }
  std::optional<int> frame_count() const override { return frame_count_; }
  // The wrapped source's names (image lists never change, so this is safe beside decoding).
  std::string FrameName(int index) const override;
  // Milliseconds the decoding thread spent in the wrapped source's Read for the frame the last
  // Read returned (for `foeground bench`).
  double last_decode_ms() const { return last_decode_ms_; }
  // Milliseconds the decoding thread spent making that frame's gray image (0 without
  // `make_gray`).
  double last_gray_ms() const { return last_gray_ms_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::optional<double> fps_;
  std::optional<int> frame_count_;
  double last_decode_ms_ = 0.0;
  double last_gray_ms_ = 0.0;
};

// Lists the image files (by extension: png, jpg, jpeg, bmp, tif, tiff, ppm, pgm, webp) directly
// inside `dir`, sorted by name.
std::vector<std::string> ListImages(const std::string& dir);

}  // namespace foeground
