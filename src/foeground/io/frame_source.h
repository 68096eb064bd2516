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

// Lists the image files (by extension: png, jpg, jpeg, bmp, tif, tiff, ppm, pgm, webp) directly
// inside `dir`, sorted by name.
std::vector<std::string> ListImages(const std::string& dir);

}  // namespace foeground
