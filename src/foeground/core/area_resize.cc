#include "foeground/core/area_resize.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace foeground {

// The taps of one axis as cv::resize's INTER_AREA weighs them: output pixel d covers the source
// interval [d s, d s + s) (s = src / dst, computed as OpenCV does, 1 / (dst / src)); whole source
// pixels inside it weigh 1 / cell, the partial ones at its ends their covered fraction / cell,
// where cell is the interval's length clipped to the image. Fractions under 1e-3 are dropped.
void AreaResizer::Build(int src_size, int dst_size, Axis* axis) {
  axis->src = src_size;
  axis->dst = dst_size;
  axis->first.assign(dst_size, 0);
  axis->count.assign(dst_size, 0);
  axis->offset.assign(dst_size, 0);
  axis->weight.clear();
  const double scale = 1.0 / (static_cast<double>(dst_size) / src_size);
  for (int d = 0; d < dst_size; ++d) {
    const double fs1 = d * scale;
    const double fs2 = fs1 + scale;
    const double cell = std::min(scale, src_size - fs1);
    int s2 = static_cast<int>(std::floor(fs2));
    s2 = std::min(s2, src_size - 1);
    const int s1 = std::min(static_cast<int>(std::ceil(fs1)), s2);
    axis->offset[d] = static_cast<int>(axis->weight.size());
    axis->first[d] = s1;
    if (s1 - fs1 > 1e-3) {
      axis->first[d] = s1 - 1;
      axis->weight.push_back(static_cast<float>((s1 - fs1) / cell));
    }
    for (int s = s1; s < s2; ++s) axis->weight.push_back(static_cast<float>(1.0 / cell));
    if (fs2 - s2 > 1e-3) {
      axis->weight.push_back(static_cast<float>(std::min(std::min(fs2 - s2, 1.0), cell) / cell));
    }
    axis->count[d] = static_cast<int>(axis->weight.size()) - axis->offset[d];
  }
}

void AreaResizer::Reach(const Axis& axis, int lo, int hi, int* begin, int* end) {
  *begin = *end = 0;
  if (lo >= hi) return;
  // Taps are ordered along the axis: the first output that reaches past lo, the first one
  // after that whose taps start at or beyond hi.
  int b = 0;
  while (b < axis.dst && axis.first[b] + axis.count[b] <= lo) ++b;
  int e = b;
  while (e < axis.dst && axis.first[e] < hi) ++e;
  *begin = b;
  *end = e;
}

void AreaResizer::Resize(const cv::Mat& src, cv::Size size, cv::Mat* dst) {
  ResizeTaps(src, cv::Rect(0, 0, src.cols, src.rows), size, dst);
}

void AreaResizer::Resize(const cv::Mat& src, const cv::Rect& nonzero, cv::Size size, cv::Mat* dst) {
  ResizeTaps(src, nonzero & cv::Rect(0, 0, src.cols, src.rows), size, dst);
}

void AreaResizer::ResizeTaps(const cv::Mat& src, const cv::Rect& nonzero, cv::Size size,
                             cv::Mat* dst) {
  if (src.empty() || size.width < 1 || size.height < 1) {
    throw std::invalid_argument("AreaResizer::Resize: empty image or size");
  }
  const double sx = 1.0 / (static_cast<double>(size.width) / src.cols);
  const double sy = 1.0 / (static_cast<double>(size.height) / src.rows);
  // OpenCV's own fast path (integer factors both ways), and what this does not handle.
  const bool integer =
      std::abs(sx - std::lround(sx)) < DBL_EPSILON && std::abs(sy - std::lround(sy)) < DBL_EPSILON;
  const bool whole = nonzero == cv::Rect(0, 0, src.cols, src.rows);
  if (integer && !whole && src.data != dst->data && size.width <= src.cols &&
      size.height <= src.rows) {
    // An integer factor's output pixel is its own block's average (OpenCV's fast path): the
    // blocks over `nonzero`, reduced as a sub-image of their own, are the same pixels.
    const int kx = static_cast<int>(std::lround(sx)), ky = static_cast<int>(std::lround(sy));
    const int dx0 = nonzero.x / kx, dy0 = nonzero.y / ky;
    const int dx1 = std::min(size.width, (nonzero.x + nonzero.width + kx - 1) / kx);
    const int dy1 = std::min(size.height, (nonzero.y + nonzero.height + ky - 1) / ky);
    dst->create(size, src.type());
    dst->setTo(0);
    if (dx0 < dx1 && dy0 < dy1) {
      cv::Mat block = (*dst)(cv::Rect(dx0, dy0, dx1 - dx0, dy1 - dy0));
      cv::resize(src(cv::Rect(dx0 * kx, dy0 * ky, (dx1 - dx0) * kx, (dy1 - dy0) * ky)), block,
                 block.size(), 0, 0, cv::INTER_AREA);
    }
    return;
  }
  if (src.type() != CV_8UC1 || integer || size.width > src.cols || size.height > src.rows) {
    cv::resize(src, *dst, size, 0, 0, cv::INTER_AREA);
    return;
  }
  if (x_.src != src.cols || x_.dst != size.width) Build(src.cols, size.width, &x_);
  if (y_.src != src.rows || y_.dst != size.height) Build(src.rows, size.height, &y_);
  // `dst` may be `src` itself: the output then goes to a buffer of its own.
  cv::Mat out;
  if (dst->data == src.data) {
    out.create(size, CV_8UC1);
  } else {
    dst->create(size, CV_8UC1);
    out = *dst;
  }
  // Outside the outputs that reach into `nonzero` every tap is zero, and so is the output: the
  // taps' sums start from zero and add only non-negative products.
  int dx0 = 0, dx1 = 0, dy0 = 0, dy1 = 0;
  Reach(x_, nonzero.x, nonzero.x + nonzero.width, &dx0, &dx1);
  Reach(y_, nonzero.y, nonzero.y + nonzero.height, &dy0, &dy1);
  if (dx0 >= dx1 || dy0 >= dy1) {
    out.setTo(0);
    if (out.data != dst->data) *dst = out;
    return;
  }
  if (dx0 > 0 || dx1 < size.width || dy0 > 0 || dy1 < size.height) out.setTo(0);
  const int w = size.width;
  row_.resize(w);
  sum_.resize(w);
  for (int dy = dy0; dy < dy1; ++dy) {
    for (int ky = 0; ky < y_.count[dy]; ++ky) {
      const unsigned char* s = src.ptr<unsigned char>(y_.first[dy] + ky);
      // The source row reduced along x: each output pixel's taps added in order, from zero.
      for (int dx = dx0; dx < dx1; ++dx) {
        const unsigned char* p = s + x_.first[dx];
        const float* wx = x_.weight.data() + x_.offset[dx];
        float acc = static_cast<float>(p[0]) * wx[0];
        for (int k = 1; k < x_.count[dx]; ++k) acc += static_cast<float>(p[k]) * wx[k];
        row_[dx] = acc;
      }
      const float beta = y_.weight[y_.offset[dy] + ky];
      if (ky == 0) {
        for (int dx = dx0; dx < dx1; ++dx) sum_[dx] = beta * row_[dx];
      } else {
        for (int dx = dx0; dx < dx1; ++dx) sum_[dx] += beta * row_[dx];
      }
    }
    unsigned char* d = out.ptr<unsigned char>(dy);
    for (int dx = dx0; dx < dx1; ++dx) d[dx] = cv::saturate_cast<unsigned char>(sum_[dx]);
  }
  if (out.data != dst->data) *dst = out;
}

}  // namespace foeground
