#include "foeground/baselines/mask_method.h"

#include <stdexcept>

namespace foeground {

void CheckMaskMethodFrame(const cv::Mat& frame, const std::string& method, int frame_index,
                          cv::Size* size) {
  const std::string where = method + ": frame " + std::to_string(frame_index);
  if (frame.empty() || frame.type() != CV_8UC3) {
    throw std::invalid_argument(where + " must be a non-empty 8-bit BGR image");
  }
  if (size->empty()) {
    *size = frame.size();
  } else if (frame.size() != *size) {
    throw std::invalid_argument(where + " is " + std::to_string(frame.cols) + "x" +
                                std::to_string(frame.rows) + ", expected " +
                                std::to_string(size->width) + "x" + std::to_string(size->height));
  }
}

}  // namespace foeground
