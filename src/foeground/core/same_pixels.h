#pragma once

#include <cstring>

#include <opencv2/core.hpp>

namespace foeground {

// Whether two images hold the same pixels: the same size and type and the same bytes row by
// row (any row strides). The same buffer with the same geometry answers without reading it.
inline bool SamePixels(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  if (a.data == b.data && a.step == b.step) return true;
  const size_t row_bytes = a.cols * a.elemSize();
  for (int y = 0; y < a.rows; ++y) {
    if (std::memcmp(a.ptr(y), b.ptr(y), row_bytes) != 0) return false;
  }
  return true;
}

}  // namespace foeground
