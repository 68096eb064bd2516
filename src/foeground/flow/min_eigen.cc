#include "foeground/flow/min_eigen.h"

#include <cmath>
#include <stdexcept>
#include <string>

// This file is compiled with -ffp-contract=off (src/foeground/flow/CMakeLists.txt): every
// multiply-add below that OpenCV fuses is an explicit std::fma, and every one it does not fuse
// must stay two roundings, whatever instructions the compiler may use.

namespace foeground {
namespace {

// OpenCV's BORDER_REFLECT_101 (cv::borderInterpolate): ... 2 1 | 0 1 2 ... n-1 | n-2 ...
inline int Reflect101(int p, int len) {
  if (len == 1) return 0;
  while (p < 0 || p >= len) p = p < 0 ? -p : 2 * len - 2 - p;
  return p;
}

// The same arithmetic in every clone (fma is exact by definition, contraction is off); the
// x86-64-v3 clone (AVX2 and FMA, 2013 on) computes the fused multiply-adds in one instruction and
// vectorises the loops, where the baseline one calls the C library's fmaf.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define FOEGROUND_FMA_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define FOEGROUND_FMA_CLONES
#endif
// The helpers are inlined into each clone, so that they are compiled for its instructions.
// Their row pointers never alias (distinct buffers, or rows read only): saying so lets the
// compiler vectorise the loops that write three planes at once.
#if defined(__GNUC__)
#define FOEGROUND_INLINE inline __attribute__((always_inline))
#define FOEGROUND_RESTRICT __restrict__
#else
#define FOEGROUND_INLINE inline
#define FOEGROUND_RESTRICT
#endif

// Block sums of one product plane along its rows, in double, reflected at the region's left and
// right edges, as OpenCV's RowSum<float, double>: a direct sum, left to right, for blocks of 3 and
// 5; for larger blocks a running sum (add the entering value minus the leaving one).
template <int kBlock>  // 0: any block (running sums), else 3 or 5 (direct sums)
FOEGROUND_INLINE void RowSums(const float* plane, int w, int h, int block, std::vector<double>* ext,
                              std::vector<double>* sums) {
  const int r = block / 2;
  ext->resize(static_cast<size_t>(w) + 2 * r);
  sums->resize(static_cast<size_t>(w) * h);
  double* e = ext->data();
  for (int y = 0; y < h; ++y) {
    const float* row = plane + static_cast<size_t>(y) * w;
    for (int i = 0; i < r; ++i) {
      e[i] = row[Reflect101(i - r, w)];
      e[w + r + i] = row[Reflect101(w + i, w)];
    }
    for (int x = 0; x < w; ++x) e[r + x] = row[x];
    double* d = sums->data() + static_cast<size_t>(y) * w;
    if constexpr (kBlock == 3) {
      for (int x = 0; x < w; ++x) d[x] = e[x] + e[x + 1] + e[x + 2];
    } else if constexpr (kBlock == 5) {
      for (int x = 0; x < w; ++x) d[x] = e[x] + e[x + 1] + e[x + 2] + e[x + 3] + e[x + 4];
    } else {
      double s = 0.0;
      for (int j = 0; j < block; ++j) s += e[j];
      d[0] = s;
      for (int x = 0; x + 1 < w; ++x) {
        s += e[x + block] - e[x];
        d[x + 1] = s;
      }
    }
  }
}

// The row sums' running sums down the columns, reflected at the region's top and bottom, as
// OpenCV's ColumnSum<double, float>: the first block - 1 rows summed, then per output row add the
// entering row, round to float, subtract the leaving row. Calls out(y, x, value) per pixel.
template <typename Out>
FOEGROUND_INLINE void ColumnSums(const std::vector<double>& sums, int w, int h, int block,
                                 std::vector<double>* column, Out out) {
  const int r = block / 2;
  column->assign(w, 0.0);
  double* c = column->data();
  for (int j = 0; j < block - 1; ++j) {
    const double* row = sums.data() + static_cast<size_t>(Reflect101(j - r, h)) * w;
    for (int x = 0; x < w; ++x) c[x] += row[x];
  }
  for (int y = 0; y < h; ++y) {
    const double* in = sums.data() + static_cast<size_t>(Reflect101(y + r, h)) * w;
    const double* leaving = sums.data() + static_cast<size_t>(Reflect101(y - r, h)) * w;
    for (int x = 0; x < w; ++x) {
      const double s = c[x] + in[x];
      out(y, x, static_cast<float>(s));
      c[x] = s - leaving[x];
    }
  }
}

// One row of the column passes (dx: smoothing, dy: [-1 0 1]) and the gradient products. The
// pointers as restrict parameters: GCC vectorises the loop then, not with the same pointers
// derived inside the caller.
FOEGROUND_INLINE void ProductsRow(const float* FOEGROUND_RESTRICT up,
                                  const float* FOEGROUND_RESTRICT mid,
                                  const float* FOEGROUND_RESTRICT down,
                                  const float* FOEGROUND_RESTRICT s_up,
                                  const float* FOEGROUND_RESTRICT s_down,
                                  float* FOEGROUND_RESTRICT xx, float* FOEGROUND_RESTRICT xy,
                                  float* FOEGROUND_RESTRICT yy, int w, float k1, float k2) {
  for (int x = 0; x < w; ++x) {
    const float dx = std::fma(k1, up[x] + down[x], k2 * mid[x]);
    const float dy = s_down[x] - s_up[x];
    xx[x] = dx * dx;
    xy[x] = dx * dy;
    yy[x] = dy * dy;
  }
}

FOEGROUND_INLINE
void SobelProducts(const cv::Mat& gray, const cv::Rect& roi, int block_size, MinEigenScratch* s) {
  const int w = roi.width, h = roi.height;
  const int ww = w + 2, wh = h + 2;
  // The region and one pixel around it, read from the image (reflected at its own border only,
  // as OpenCV's filters read around a region of interest).
  s->window.resize(static_cast<size_t>(ww) * wh);
  const bool inside_x = roi.x >= 1 && roi.x + w + 1 <= gray.cols;
  for (int y = 0; y < wh; ++y) {
    const unsigned char* src = gray.ptr<unsigned char>(Reflect101(roi.y + y - 1, gray.rows));
    float* dst = s->window.data() + static_cast<size_t>(y) * ww;
    if (inside_x) {
      const unsigned char* p = src + roi.x - 1;
      for (int x = 0; x < ww; ++x) dst[x] = p[x];
    } else {
      for (int x = 0; x < ww; ++x) dst[x] = src[Reflect101(roi.x - 1 + x, gray.cols)];
    }
  }
  // Sobel's kernels as OpenCV scales them (cv::Sobel scales the smoothing part, [1 2 1], by
  // 1 / (4 block_size 255), in float): k1 = scale, k2 = 2 scale.
  const double scale = 1.0 / (4.0 * block_size * 255.0);
  const float k1 = static_cast<float>(scale), k2 = static_cast<float>(2.0 * scale);
  // Row passes over every window row: dx's [-1 0 1] (exact: integers) and dy's smoothing.
  s->diff.resize(static_cast<size_t>(w) * wh);
  s->smooth.resize(static_cast<size_t>(w) * wh);
  for (int y = 0; y < wh; ++y) {
    const float* FOEGROUND_RESTRICT p = s->window.data() + static_cast<size_t>(y) * ww + 1;
    float* FOEGROUND_RESTRICT diff = s->diff.data() + static_cast<size_t>(y) * w;
    float* FOEGROUND_RESTRICT smooth = s->smooth.data() + static_cast<size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      diff[x] = p[x + 1] - p[x - 1];
      smooth[x] = std::fma(k1, p[x + 1], std::fma(k2, p[x], k1 * p[x - 1]));
    }
  }
  // Column passes (dx: smoothing, dy: [-1 0 1]) and the gradient products.
  const size_t n = static_cast<size_t>(w) * h;
  s->xx.resize(n);
  s->xy.resize(n);
  s->yy.resize(n);
  for (int y = 0; y < h; ++y) {
    const size_t row = static_cast<size_t>(y) * w;
    const float* diff = s->diff.data() + row;
    const float* smooth = s->smooth.data() + row;
    ProductsRow(diff, diff + w, diff + 2 * w, smooth, smooth + 2 * w, s->xx.data() + row,
                s->xy.data() + row, s->yy.data() + row, w, k1, k2);
  }
}

// Everything after the argument checks, in one function so that it is cloned as a whole.
FOEGROUND_FMA_CLONES
void Compute(const cv::Mat& gray, const cv::Rect& roi, int block_size, MinEigenScratch* s) {
  const int w = roi.width, h = roi.height;
  SobelProducts(gray, roi, block_size, s);
  const size_t n = static_cast<size_t>(w) * h;
  s->xx_box.resize(n);
  s->xy_box.resize(n);
  s->eig.resize(n);
  for (int k = 0; k < 3; ++k) {
    const float* plane = (k == 0 ? s->xx : k == 1 ? s->xy : s->yy).data();
    std::vector<double>* sums = k == 0 ? &s->sx : k == 1 ? &s->sy : &s->sz;
    if (block_size == 3) {
      RowSums<3>(plane, w, h, block_size, &s->ext, sums);
    } else if (block_size == 5) {
      RowSums<5>(plane, w, h, block_size, &s->ext, sums);
    } else {
      RowSums<0>(plane, w, h, block_size, &s->ext, sums);
    }
  }
  float* xx_box = s->xx_box.data();
  float* xy_box = s->xy_box.data();
  float* eig = s->eig.data();
  ColumnSums(s->sx, w, h, block_size, &s->column,
             [&](int y, int x, float v) { xx_box[static_cast<size_t>(y) * w + x] = v; });
  ColumnSums(s->sy, w, h, block_size, &s->column,
             [&](int y, int x, float v) { xy_box[static_cast<size_t>(y) * w + x] = v; });
  // OpenCV's calcMinEigenVal: a = sum dx^2 / 2, b = sum dx dy, c = sum dy^2 / 2.
  ColumnSums(s->sz, w, h, block_size, &s->column, [&](int y, int x, float v) {
    const size_t i = static_cast<size_t>(y) * w + x;
    const float a = xx_box[i] * 0.5f, b = xy_box[i], c = v * 0.5f;
    const float t = a - c;
    eig[i] = (a + c) - std::sqrt(t * t + b * b);
  });
}

}  // namespace

cv::Mat CornerMinEigenVal(const cv::Mat& gray, const cv::Rect& roi, int block_size,
                          MinEigenScratch* scratch) {
  if (gray.empty() || gray.type() != CV_8UC1) {
    throw std::invalid_argument("CornerMinEigenVal: needs a CV_8UC1 image");
  }
  if (block_size < 3 || block_size % 2 == 0) {
    throw std::invalid_argument("CornerMinEigenVal: block_size must be odd and >= 3, got " +
                                std::to_string(block_size));
  }
  if (roi.empty() || (roi & cv::Rect(0, 0, gray.cols, gray.rows)) != roi) {
    throw std::invalid_argument(
        "CornerMinEigenVal: the region must be non-empty and inside the image");
  }
  Compute(gray, roi, block_size, scratch);
  return cv::Mat(roi.height, roi.width, CV_32FC1, scratch->eig.data());
}

}  // namespace foeground
