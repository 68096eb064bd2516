#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace foeground {

// The common face of every method `compare` runs frame by frame on the same frames: our
// detector (FoegroundMethod) and the peers a user would otherwise pick (baselines/*_method.h).
// A method is stateful (background models, the previous frame) and sees every frame once, in
// order.
class MaskMethod {  // one moving-object mask per input frame
 public:
  virtual ~MaskMethod() = default;
  // Short identifier for tables and file names, e.g. "mog2".
  virtual std::string name() const = 0;
  // frame: 8-bit BGR. Returns an 8-bit mask of the frame size, 255 = moving, 0 = not.
  virtual cv::Mat Apply(const cv::Mat& frame) = 0;
};

// Shared input check of Apply(): throws std::invalid_argument, naming `method` and the frame
// index, unless `frame` is non-empty 8-bit 3-channel and, once *size is set, of that size.
// Sets *size from the first frame. A size change mid-sequence would silently corrupt every
// background model, hence an error rather than a restart.
void CheckMaskMethodFrame(const cv::Mat& frame, const std::string& method, int frame_index,
                          cv::Size* size);

}  // namespace foeground
