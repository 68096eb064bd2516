#include "foeground/flow/pyramidal_lk.h"

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include <opencv2/core/utility.hpp>

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define FOEGROUND_LK_AVX2 1
#include <immintrin.h>

#include "foeground/core/cpu_features.h"
#else
#define FOEGROUND_LK_AVX2 0
#endif

// This file is compiled with -ffp-contract=off (src/foeground/flow/CMakeLists.txt): OpenCV's
// lkpyramid.cpp is built for baseline x86-64, where no multiply-add is fused, and every float
// operation below must round as its counterpart there does.

namespace foeground {
namespace {

constexpr int kWBits = 14;                      // bilinear weights in units of 1/2^14
constexpr float kFloatScale = 1.f / (1 << 20);  // OpenCV's FLT_SCALE: sums to float units
constexpr int kFast = 16;                       // windows up to 16 x 16 take the AVX2 path
constexpr std::int64_t kExact = 1 << 24;        // integers below this are exact in float

std::atomic<long long> g_integer_iterations{0};
std::atomic<long long> g_ordered_iterations{0};
std::atomic<long long> g_integer_covariances{0};
std::atomic<long long> g_ordered_covariances{0};

struct Weights {
  int w00, w01, w10, w11;
};

// OpenCV's weights for the sub-pixel offset (a, b), rounded the same way.
inline Weights BilinearWeights(float a, float b) {
  Weights w;
  w.w00 = cvRound((1.f - a) * (1.f - b) * (1 << kWBits));
  w.w01 = cvRound(a * (1.f - b) * (1 << kWBits));
  w.w10 = cvRound((1.f - a) * b * (1 << kWBits));
  w.w11 = (1 << kWBits) - w.w00 - w.w01 - w.w10;
  return w;
}

// The window in the previous image: intensities (1/32 units) and derivatives, row stride
// `stride`; storage columns not holding a window column hold zeros. In the AVX2 layout (stride
// 16) the columns of each whole 8-pixel block are stored as 0 4 1 5 2 6 3 7, so that a pairwise
// multiply-add gives the sums of pixel pairs (k, k + 4) that OpenCV keeps in float lane k.
struct Patch {
  int width = 0, height = 0, stride = 0;
  int blocks = 0;            // whole 8-pixel blocks of a row: OpenCV's vector loop
  const int* col = nullptr;  // storage column of window column x (nullptr: x)
  short* ival = nullptr;
  short* ix = nullptr;
  short* iy = nullptr;
  short* abs_ix = nullptr;  // |ix|, |iy|: the AVX2 path's magnitude bounds
  short* abs_iy = nullptr;
  short* diff = nullptr;  // the last iteration's J - I
  int Col(int x) const { return col != nullptr ? col[x] : x; }
};

// One level's images: the 8-bit level and (previous image only) its derivatives.
struct Level {
  const cv::Mat* image = nullptr;
  const cv::Mat* deriv = nullptr;
  int right_slack = 0;  // readable pixels right of the level's last column (the pyramid border)
  int deriv_right_slack = 0;  // the same for the derivatives (previous image only)
};

// --- The exact order: OpenCV's sums as its loops take them --------------------------------------

// Extracts the patch at integer corner (x0, y0) of the previous level with weights w: OpenCV's
// fixed-point intensities and derivatives (its vector and scalar loops compute the same values),
// each window column x stored at p->Col(x), the free columns zero.
void ExtractPatch(const Level& level, int x0, int y0, const Weights& w, Patch* p) {
  const cv::Mat& img = *level.image;
  const cv::Mat& der = *level.deriv;
  const int step = static_cast<int>(img.step);
  const int dstep = static_cast<int>(der.step / der.elemSize1());
  for (int y = 0; y < p->height; ++y) {
    const uchar* src = img.ptr() + static_cast<std::ptrdiff_t>(y + y0) * step + x0;
    const short* d = der.ptr<short>() + static_cast<std::ptrdiff_t>(y + y0) * dstep + 2 * x0;
    short* iv = p->ival + y * p->stride;
    short* ix = p->ix + y * p->stride;
    short* iy = p->iy + y * p->stride;
    for (int x = p->width; x < p->stride; ++x) ix[x] = iy[x] = iv[x] = 0;  // the free columns
    for (int x = 0; x < p->width; ++x) {
      const int c = p->Col(x);
      iv[c] = static_cast<short>((src[x] * w.w00 + src[x + 1] * w.w01 + src[x + step] * w.w10 +
                                  src[x + step + 1] * w.w11 + (1 << (kWBits - 5 - 1))) >>
                                 (kWBits - 5));
      const short* q = d + 2 * x;
      ix[c] = static_cast<short>((q[0] * w.w00 + q[2] * w.w01 + q[dstep] * w.w10 +
                                  q[dstep + 2] * w.w11 + (1 << (kWBits - 1))) >>
                                 kWBits);
      iy[c] = static_cast<short>((q[1] * w.w00 + q[3] * w.w01 + q[dstep + 1] * w.w10 +
                                  q[dstep + 3] * w.w11 + (1 << (kWBits - 1))) >>
                                 kWBits);
    }
    short* ax = p->abs_ix + y * p->stride;
    short* ay = p->abs_iy + y * p->stride;
    for (int x = 0; x < p->stride; ++x) {
      ax[x] = static_cast<short>(std::abs(ix[x]));
      ay[x] = static_cast<short>(std::abs(iy[x]));
    }
  }
}

// The covariance sums (before FLT_SCALE) in OpenCV's order: per row, the pixels of whole 8-pixel
// blocks into four float lanes (pixel k of each half-block into lane k), the rest into one
// scalar sum; the lanes reduced as (l0 + l2) + (l1 + l3) and added to the scalar sum.
void CovarianceSums(const Patch& p, float* a11, float* a12, float* a22) {
  const int blocked = p.blocks * 8;
  float l11[4] = {0.f, 0.f, 0.f, 0.f}, l12[4] = {0.f, 0.f, 0.f, 0.f}, l22[4] = {0.f, 0.f, 0.f, 0.f};
  float s11 = 0.f, s12 = 0.f, s22 = 0.f;
  for (int y = 0; y < p.height; ++y) {
    const short* ix = p.ix + y * p.stride;
    const short* iy = p.iy + y * p.stride;
    for (int x = 0; x < blocked; x += 4) {
      for (int k = 0; k < 4; ++k) {
        // Products of values below 2^12 in magnitude: exact in float, as OpenCV's are.
        const int c = p.Col(x + k);
        const float fx = ix[c], fy = iy[c];
        l22[k] = l22[k] + fy * fy;
        l12[k] = l12[k] + fx * fy;
        l11[k] = l11[k] + fx * fx;
      }
    }
    for (int x = blocked; x < p.width; ++x) {
      const int c = p.Col(x);
      s11 += static_cast<float>(ix[c] * ix[c]);
      s12 += static_cast<float>(ix[c] * iy[c]);
      s22 += static_cast<float>(iy[c] * iy[c]);
    }
  }
  *a11 = s11 + ((l11[0] + l11[2]) + (l11[1] + l11[3]));
  *a12 = s12 + ((l12[0] + l12[2]) + (l12[1] + l12[3]));
  *a22 = s22 + ((l22[0] + l22[2]) + (l22[1] + l22[3]));
}

// J - I over the window at (x0, y0) of the next image, into p->diff (window column x at Col(x)).
void Differences(const cv::Mat& next, int x0, int y0, const Weights& w, Patch* p) {
  const int step = static_cast<int>(next.step);
  for (int y = 0; y < p->height; ++y) {
    const uchar* src = next.ptr() + static_cast<std::ptrdiff_t>(y + y0) * step + x0;
    const short* iv = p->ival + y * p->stride;
    short* df = p->diff + y * p->stride;
    for (int x = p->width; x < p->stride; ++x) df[x] = 0;
    for (int x = 0; x < p->width; ++x) {
      const int j = (src[x] * w.w00 + src[x + 1] * w.w01 + src[x + step] * w.w10 +
                     src[x + step + 1] * w.w11 + (1 << (kWBits - 5 - 1))) >>
                    (kWBits - 5);
      const int c = p->Col(x);
      df[c] = static_cast<short>(j - iv[c]);
    }
  }
}

// The mismatch vector from p.diff in OpenCV's order: per row and 8-pixel block, pixel pairs
// (k, k + 4) summed in integers, each pair converted and added to its float lane (x and y
// products of pixels 0/4, 1/5 into the first four lanes, 2/6, 3/7 into the second four); the rest
// of the row into one scalar sum each; at the end the lanes of both halves added pairwise and the
// x (y) lanes to the scalar sum.
void OrderedMismatch(const Patch& p, float* b1, float* b2) {
  const int blocked = p.blocks * 8;
  float q0[4] = {0.f, 0.f, 0.f, 0.f}, q1[4] = {0.f, 0.f, 0.f, 0.f};
  float s1 = 0.f, s2 = 0.f;
  for (int y = 0; y < p.height; ++y) {
    const short* d = p.diff + y * p.stride;
    const short* ix = p.ix + y * p.stride;
    const short* iy = p.iy + y * p.stride;
    for (int x = 0; x < blocked; x += 8) {
      int e[8], gx[8], gy[8];
      for (int k = 0; k < 8; ++k) {
        const int c = p.Col(x + k);
        e[k] = d[c];
        gx[k] = ix[c];
        gy[k] = iy[c];
      }
      q0[0] += static_cast<float>(e[0] * gx[0] + e[4] * gx[4]);
      q0[1] += static_cast<float>(e[0] * gy[0] + e[4] * gy[4]);
      q0[2] += static_cast<float>(e[1] * gx[1] + e[5] * gx[5]);
      q0[3] += static_cast<float>(e[1] * gy[1] + e[5] * gy[5]);
      q1[0] += static_cast<float>(e[2] * gx[2] + e[6] * gx[6]);
      q1[1] += static_cast<float>(e[2] * gy[2] + e[6] * gy[6]);
      q1[2] += static_cast<float>(e[3] * gx[3] + e[7] * gx[7]);
      q1[3] += static_cast<float>(e[3] * gy[3] + e[7] * gy[7]);
    }
    for (int x = blocked; x < p.width; ++x) {
      const int c = p.Col(x);
      s1 += static_cast<float>(d[c] * ix[c]);
      s2 += static_cast<float>(d[c] * iy[c]);
    }
  }
  const float t0 = q0[0] + q1[0], t1 = q0[1] + q1[1], t2 = q0[2] + q1[2], t3 = q0[3] + q1[3];
  *b1 = s1 + (t0 + t2);
  *b2 = s2 + (t1 + t3);
}

// The patch error: the mean absolute difference in intensity units. OpenCV sums |J - I| in
// float, pixel by pixel; below 2^24 (windows up to 45 x 45) the integer sum is the same number.
float PatchError(const cv::Mat& next, int x0, int y0, const Weights& w, Patch* p) {
  Differences(next, x0, y0, w, p);
  const int n = p->width * p->height;
  float sum = 0.f;
  if (static_cast<std::int64_t>(n) * 8160 < kExact) {
    std::int64_t s = 0;
    for (int y = 0; y < p->height; ++y) {
      const short* d = p->diff + y * p->stride;
      for (int x = 0; x < p->width; ++x) s += std::abs(d[x]);
    }
    sum = static_cast<float>(s);
  } else {
    for (int y = 0; y < p->height; ++y) {
      const short* d = p->diff + y * p->stride;
      for (int x = 0; x < p->width; ++x) sum += std::abs(static_cast<float>(d[p->Col(x)]));
    }
  }
  return sum * 1.f / static_cast<float>(32 * n);
}

#if FOEGROUND_LK_AVX2
#define FOEGROUND_AVX2 __attribute__((target("avx2")))
#define FOEGROUND_AVX2_INLINE inline __attribute__((target("avx2"), always_inline))

// madd weight pairs: (pixel, right neighbour) x (w00, w01), the row below x (w10, w11).
FOEGROUND_AVX2_INLINE __m256i WeightPair(int left, int right) {
  return _mm256_set1_epi32(static_cast<int>((static_cast<unsigned>(right) << 16) |
                                            (static_cast<unsigned>(left) & 0xffffu)));
}

FOEGROUND_AVX2_INLINE __m256i LoadShorts(const short* p) {
  return _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p));
}

FOEGROUND_AVX2_INLINE __m256i Load16(const uchar* p) {
  return _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
}

// A row's pixels paired with their right neighbours, as the multiply-adds take them: the
// bilinear interpolation of row y is (row y pairs) x (w00, w01) + (row y + 1 pairs) x (w10, w11),
// so each row's pairs serve twice, as the bottom of one output row and the top of the next.
// unpack and pack both work within 128-bit halves, so the pixel order comes back intact.
struct RowPairs {
  __m256i lo, hi;
};

// 16 pixels of an 8-bit row (reads 17 bytes).
FOEGROUND_AVX2_INLINE RowPairs IntensityPairs(const uchar* row) {
  const __m256i a = Load16(row), b = Load16(row + 1);
  return {_mm256_unpacklo_epi16(a, b), _mm256_unpackhi_epi16(a, b)};
}

// 8 pixels of an interleaved (x, y) derivative row (reads 9 pixels): (x_i, x_i+1) and
// (y_i, y_i+1) pairs, so the results come out as x0 y0 x1 y1 | x4 y4 x5 y5 (lo) and
// x2 y2 x3 y3 | x6 y6 x7 y7 (hi), and pack to x0 y0 ... x3 y3 | x4 y4 ... x7 y7.
FOEGROUND_AVX2_INLINE RowPairs DerivativePairs(const short* row) {
  const __m256i a = LoadShorts(row), b = LoadShorts(row + 2);
  return {_mm256_unpacklo_epi16(a, b), _mm256_unpackhi_epi16(a, b)};
}

// The bilinear values of an output row from its top and bottom rows' pairs, descaled by kShift
// bits with rounding, packed to 16 bits.
template <int kShift>
FOEGROUND_AVX2_INLINE __m256i Bilinear(const RowPairs& upper, const RowPairs& lower, __m256i top,
                                       __m256i bottom) {
  const __m256i half = _mm256_set1_epi32(1 << (kShift - 1));
  __m256i lo =
      _mm256_add_epi32(_mm256_madd_epi16(upper.lo, top), _mm256_madd_epi16(lower.lo, bottom));
  __m256i hi =
      _mm256_add_epi32(_mm256_madd_epi16(upper.hi, top), _mm256_madd_epi16(lower.hi, bottom));
  lo = _mm256_srai_epi32(_mm256_add_epi32(lo, half), kShift);
  hi = _mm256_srai_epi32(_mm256_add_epi32(hi, half), kShift);
  return _mm256_packs_epi32(lo, hi);
}

// Interleaved x0 y0 ... x3 y3 | x4 y4 ... x7 y7 to x0..x7 | y0..y7.
FOEGROUND_AVX2_INLINE __m256i SplitXY(__m256i xy) {
  const __m256i split = _mm256_setr_epi8(0, 1, 4, 5, 8, 9, 12, 13, 2, 3, 6, 7, 10, 11, 14, 15, 0, 1,
                                         4, 5, 8, 9, 12, 13, 2, 3, 6, 7, 10, 11, 14, 15);
  return _mm256_permute4x64_epi64(_mm256_shuffle_epi8(xy, split), 0xd8);
}

// The AVX2 layout's column order (Patch): a byte shuffle within each 128-bit half, which holds
// one 8-pixel block; halves that are not whole blocks of the window keep their order.
FOEGROUND_AVX2_INLINE __m256i BlockOrder(int blocks) {
  const __m256i identity = _mm256_setr_epi8(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 0,
                                            1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m256i low = _mm256_setr_epi8(0, 1, 8, 9, 2, 3, 10, 11, 4, 5, 12, 13, 6, 7, 14, 15, 0, 1,
                                       2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m256i both = _mm256_setr_epi8(0, 1, 8, 9, 2, 3, 10, 11, 4, 5, 12, 13, 6, 7, 14, 15, 0, 1,
                                        8, 9, 2, 3, 10, 11, 4, 5, 12, 13, 6, 7, 14, 15);
  return blocks == 0 ? identity : blocks == 1 ? low : both;
}

// 0xffff in the storage columns that hold window columns (0 .. width - 1 in every layout).
FOEGROUND_AVX2_INLINE __m256i ValidColumns(int width) {
  const __m256i index = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  return _mm256_cmpgt_epi16(_mm256_set1_epi16(static_cast<short>(width)), index);
}

// ExtractPatch for windows up to 16 px wide (stride 16), the same values in the AVX2 layout.
// Reads 17 pixels of each row.
FOEGROUND_AVX2 void ExtractPatchAvx2(const Level& level, int x0, int y0, const Weights& w,
                                     Patch* p) {
  const cv::Mat& img = *level.image;
  const cv::Mat& der = *level.deriv;
  const int step = static_cast<int>(img.step);
  const int dstep = static_cast<int>(der.step / der.elemSize1());
  const __m256i top = WeightPair(w.w00, w.w01), bottom = WeightPair(w.w10, w.w11);
  const __m256i valid = ValidColumns(p->width);
  const __m256i order = BlockOrder(p->blocks);
  const uchar* src = img.ptr() + static_cast<std::ptrdiff_t>(y0) * step + x0;
  const short* d = der.ptr<short>() + static_cast<std::ptrdiff_t>(y0) * dstep + 2 * x0;
  RowPairs upper = IntensityPairs(src);
  RowPairs upper_d0 = DerivativePairs(d), upper_d1 = DerivativePairs(d + 16);
  for (int y = 0; y < p->height; ++y) {
    src += step;
    d += dstep;
    const RowPairs lower = IntensityPairs(src);
    const RowPairs lower_d0 = DerivativePairs(d), lower_d1 = DerivativePairs(d + 16);
    const int o = y * kFast;
    const __m256i iv = _mm256_and_si256(
        _mm256_shuffle_epi8(Bilinear<kWBits - 5>(upper, lower, top, bottom), order), valid);
    const __m256i first = SplitXY(Bilinear<kWBits>(upper_d0, lower_d0, top, bottom));
    const __m256i second = SplitXY(Bilinear<kWBits>(upper_d1, lower_d1, top, bottom));
    upper = lower;
    upper_d0 = lower_d0;
    upper_d1 = lower_d1;
    const __m256i gx = _mm256_and_si256(
        _mm256_shuffle_epi8(_mm256_permute2x128_si256(first, second, 0x20), order), valid);
    const __m256i gy = _mm256_and_si256(
        _mm256_shuffle_epi8(_mm256_permute2x128_si256(first, second, 0x31), order), valid);
    _mm256_store_si256(reinterpret_cast<__m256i*>(p->ival + o), iv);
    _mm256_store_si256(reinterpret_cast<__m256i*>(p->ix + o), gx);
    _mm256_store_si256(reinterpret_cast<__m256i*>(p->iy + o), gy);
    _mm256_store_si256(reinterpret_cast<__m256i*>(p->abs_ix + o), _mm256_abs_epi16(gx));
    _mm256_store_si256(reinterpret_cast<__m256i*>(p->abs_iy + o), _mm256_abs_epi16(gy));
  }
}

// J - I of the window at (x0, y0) into p->diff (AVX2 layout), zero in the free columns. Reads 17
// pixels a row.
FOEGROUND_AVX2_INLINE void DifferencesAvx2(const cv::Mat& next, int x0, int y0, const Weights& w,
                                           Patch* p) {
  const int step = static_cast<int>(next.step);
  const __m256i top = WeightPair(w.w00, w.w01), bottom = WeightPair(w.w10, w.w11);
  const __m256i valid = ValidColumns(p->width);
  const __m256i order = BlockOrder(p->blocks);
  const uchar* row = next.ptr() + static_cast<std::ptrdiff_t>(y0) * step + x0;
  RowPairs upper = IntensityPairs(row);
  for (int y = 0; y < p->height; ++y) {
    row += step;
    const RowPairs lower = IntensityPairs(row);
    const int o = y * kFast;
    const __m256i iv = _mm256_load_si256(reinterpret_cast<const __m256i*>(p->ival + o));
    const __m256i j = _mm256_shuffle_epi8(Bilinear<kWBits - 5>(upper, lower, top, bottom), order);
    upper = lower;
    _mm256_store_si256(reinterpret_cast<__m256i*>(p->diff + o),
                       _mm256_and_si256(_mm256_sub_epi16(j, iv), valid));
  }
}

// Sums of the eight 32-bit lanes of a pairwise multiply-add over the rows of the AVX2 layout:
// lanes 0-3 are the pixel pairs (k, k + 4) of the first block, lanes 4-7 those of the second
// block or the pairs of the rest of the row.
struct LaneSums {
  std::int64_t lane[8];
};

FOEGROUND_AVX2_INLINE LaneSums Lanes(__m256i v) {
  alignas(32) int l[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(l), v);
  LaneSums s;
  for (int k = 0; k < 8; ++k) s.lane[k] = l[k];
  return s;
}

// OpenCV's final additions of one quantity, the same for the mismatch vector (OrderedMismatch:
// its lanes x(0,4) + x(2,6) and x(1,5) + x(3,7), their sum added to the scalar sum) and the
// covariance sums (CovarianceSums: (l0 + l2) + (l1 + l3) added to the scalar sum). l_k: OpenCV's
// float lane k (pixels k, k + 4 of every block), rest: its scalar sum.
FOEGROUND_AVX2_INLINE float FinalAdditions(float l0, float l1, float l2, float l3, float rest) {
  return rest + ((l0 + l2) + (l1 + l3));
}

// OpenCV's float sum of one quantity from its exact lane sums, where each of its accumulators
// (float lane k: pixels k, k + 4 of every block; the scalar sum: the rest) stays below 2^24 in
// magnitude (`bound`: the lane sums of the products' magnitudes): then each accumulator is exact,
// and only the final additions round, as these do. Returns false where an accumulator may have
// rounded.
FOEGROUND_AVX2_INLINE bool ExactSum(const LaneSums& sum, const LaneSums& bound, int blocks,
                                    float* result) {
  std::int64_t acc[4] = {0, 0, 0, 0}, acc_bound[4] = {0, 0, 0, 0};
  std::int64_t rest = 0, rest_bound = 0;
  for (int k = 0; k < 4; ++k) {
    if (blocks >= 1) {
      acc[k] += sum.lane[k];
      acc_bound[k] += bound.lane[k];
    } else {
      rest += sum.lane[k];
      rest_bound += bound.lane[k];
    }
    if (blocks >= 2) {
      acc[k] += sum.lane[k + 4];
      acc_bound[k] += bound.lane[k + 4];
    } else {
      rest += sum.lane[k + 4];
      rest_bound += bound.lane[k + 4];
    }
  }
  if (rest_bound >= kExact) return false;
  for (int k = 0; k < 4; ++k) {
    if (acc_bound[k] >= kExact) return false;
  }
  *result = FinalAdditions(static_cast<float>(acc[0]), static_cast<float>(acc[1]),
                           static_cast<float>(acc[2]), static_cast<float>(acc[3]),
                           static_cast<float>(rest));
  return true;
}

// The mismatch vector with AVX2 (stride 16), summed in 32-bit lanes (exact: at most 16 rows of
// pairs of |8160 x 4080|), with their magnitudes. Returns false, leaving p->diff filled, when an
// accumulator of OpenCV's may have rounded: then only its order gives its result.
FOEGROUND_AVX2 bool IntegerMismatch(const cv::Mat& next, int x0, int y0, const Weights& w, Patch* p,
                                    float* b1, float* b2) {
  const int step = static_cast<int>(next.step);
  const __m256i top = WeightPair(w.w00, w.w01), bottom = WeightPair(w.w10, w.w11);
  const __m256i valid = ValidColumns(p->width);
  const __m256i order = BlockOrder(p->blocks);
  __m256i sx = _mm256_setzero_si256(), sy = _mm256_setzero_si256();
  __m256i ax = _mm256_setzero_si256(), ay = _mm256_setzero_si256();
  const uchar* row = next.ptr() + static_cast<std::ptrdiff_t>(y0) * step + x0;
  RowPairs upper = IntensityPairs(row);
  for (int y = 0; y < p->height; ++y) {
    row += step;
    const RowPairs lower = IntensityPairs(row);
    const int o = y * kFast;
    const __m256i j = _mm256_shuffle_epi8(Bilinear<kWBits - 5>(upper, lower, top, bottom), order);
    upper = lower;
    // The differences are kept for OrderedMismatchAvx2, should the sums not be exact.
    const __m256i df = _mm256_and_si256(_mm256_sub_epi16(j, LoadShorts(p->ival + o)), valid);
    _mm256_store_si256(reinterpret_cast<__m256i*>(p->diff + o), df);
    const __m256i dm = _mm256_abs_epi16(df);
    sx = _mm256_add_epi32(sx, _mm256_madd_epi16(df, LoadShorts(p->ix + o)));
    sy = _mm256_add_epi32(sy, _mm256_madd_epi16(df, LoadShorts(p->iy + o)));
    ax = _mm256_add_epi32(ax, _mm256_madd_epi16(dm, LoadShorts(p->abs_ix + o)));
    ay = _mm256_add_epi32(ay, _mm256_madd_epi16(dm, LoadShorts(p->abs_iy + o)));
  }
  if (p->blocks != 1) {
    return ExactSum(Lanes(sx), Lanes(ax), p->blocks, b1) &&
           ExactSum(Lanes(sy), Lanes(ay), p->blocks, b2);
  }
  // One block (windows of 8 to 15 px), in registers: lanes 0-3 are OpenCV's float lanes, 4-7
  // its scalar sum. Every lane's magnitude sum below 2^24 (so the four of the scalar sum add up
  // without overflow), and theirs too.
  const __m256i limit = _mm256_set1_epi32(static_cast<int>(kExact - 1));
  if (!_mm256_testz_si256(
          _mm256_or_si256(_mm256_cmpgt_epi32(ax, limit), _mm256_cmpgt_epi32(ay, limit)),
          _mm256_set1_epi32(-1))) {
    return false;
  }
  // Horizontal sums of the upper four lanes of (ax, ay, sx, sy).
  const __m128i hx = _mm256_extracti128_si256(ax, 1), hy = _mm256_extracti128_si256(ay, 1);
  const __m128i hsx = _mm256_extracti128_si256(sx, 1), hsy = _mm256_extracti128_si256(sy, 1);
  // [x rest bound, y rest bound, x rest, y rest]
  alignas(16) int r[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(r),
                  _mm_hadd_epi32(_mm_hadd_epi32(hx, hy), _mm_hadd_epi32(hsx, hsy)));
  if (r[0] >= kExact || r[1] >= kExact) return false;
  // OpenCV's final additions: rest + ((l0 + l2) + (l1 + l3)).
  const __m128 lx = _mm_cvtepi32_ps(_mm256_castsi256_si128(sx));
  const __m128 ly = _mm_cvtepi32_ps(_mm256_castsi256_si128(sy));
  const __m128 px = _mm_add_ps(lx, _mm_movehl_ps(lx, lx));  // l0 + l2, l1 + l3
  const __m128 py = _mm_add_ps(ly, _mm_movehl_ps(ly, ly));
  const float tx = _mm_cvtss_f32(_mm_add_ss(px, _mm_shuffle_ps(px, px, 1)));
  const float ty = _mm_cvtss_f32(_mm_add_ss(py, _mm_shuffle_ps(py, py, 1)));
  *b1 = static_cast<float>(r[2]) + tx;
  *b2 = static_cast<float>(r[3]) + ty;
  return true;
}

// The covariance sums with AVX2 where OpenCV's accumulators stay exact; false otherwise.
FOEGROUND_AVX2 bool IntegerCovariance(const Patch& p, float* a11, float* a12, float* a22) {
  __m256i xx = _mm256_setzero_si256(), xy = _mm256_setzero_si256();
  __m256i yy = _mm256_setzero_si256(), axy = _mm256_setzero_si256();
  for (int y = 0; y < p.height; ++y) {
    const int o = y * kFast;
    const __m256i gx = LoadShorts(p.ix + o), gy = LoadShorts(p.iy + o);
    xx = _mm256_add_epi32(xx, _mm256_madd_epi16(gx, gx));
    yy = _mm256_add_epi32(yy, _mm256_madd_epi16(gy, gy));
    xy = _mm256_add_epi32(xy, _mm256_madd_epi16(gx, gy));
    axy = _mm256_add_epi32(axy,
                           _mm256_madd_epi16(LoadShorts(p.abs_ix + o), LoadShorts(p.abs_iy + o)));
  }
  const LaneSums sxx = Lanes(xx), syy = Lanes(yy);
  return ExactSum(sxx, sxx, p.blocks, a11) && ExactSum(Lanes(xy), Lanes(axy), p.blocks, a12) &&
         ExactSum(syy, syy, p.blocks, a22);
}

// The products of the 8 shorts in the low (high) 128-bit halves of a and b, in 32-bit integers
// (exact), converted to float as OpenCV's (float)(int) converts them one by one.
FOEGROUND_AVX2_INLINE __m256 HalfProducts(__m256i a, __m256i b, bool high) {
  const __m128i ha = high ? _mm256_extracti128_si256(a, 1) : _mm256_castsi256_si128(a);
  const __m128i hb = high ? _mm256_extracti128_si256(b, 1) : _mm256_castsi256_si128(b);
  return _mm256_cvtepi32_ps(
      _mm256_mullo_epi32(_mm256_cvtepi16_epi32(ha), _mm256_cvtepi16_epi32(hb)));
}

// OrderedMismatch for the AVX2 layout, the same sums: OpenCV's four float lanes as one vector
// of the pairwise multiply-adds (the pairs it sums in integers), its scalar sums from products
// computed eight at a time and added one by one.
FOEGROUND_AVX2 void OrderedMismatchAvx2(const Patch& p, float* b1, float* b2) {
  __m128 qx = _mm_setzero_ps(), qy = _mm_setzero_ps();
  float s1 = 0.f, s2 = 0.f;
  const int rest = p.width - 8 * p.blocks;  // the columns after the blocks, in natural order
  const bool rest_high = p.blocks == 1;
  alignas(32) float tx[8], ty[8];
  for (int y = 0; y < p.height; ++y) {
    const int o = y * kFast;
    const __m256i df = LoadShorts(p.diff + o);
    const __m256i gx = LoadShorts(p.ix + o), gy = LoadShorts(p.iy + o);
    if (p.blocks >= 1) {
      const __m256 fx = _mm256_cvtepi32_ps(_mm256_madd_epi16(df, gx));
      const __m256 fy = _mm256_cvtepi32_ps(_mm256_madd_epi16(df, gy));
      qx = _mm_add_ps(qx, _mm256_castps256_ps128(fx));
      qy = _mm_add_ps(qy, _mm256_castps256_ps128(fy));
      if (p.blocks == 2) {
        qx = _mm_add_ps(qx, _mm256_extractf128_ps(fx, 1));
        qy = _mm_add_ps(qy, _mm256_extractf128_ps(fy, 1));
      }
    }
    if (rest > 0) {
      _mm256_store_ps(tx, HalfProducts(df, gx, rest_high));
      _mm256_store_ps(ty, HalfProducts(df, gy, rest_high));
      for (int k = 0; k < rest; ++k) {
        s1 += tx[k];
        s2 += ty[k];
      }
    }
  }
  alignas(16) float lx[4], ly[4];
  _mm_store_ps(lx, qx);
  _mm_store_ps(ly, qy);
  *b1 = FinalAdditions(lx[0], lx[1], lx[2], lx[3], s1);
  *b2 = FinalAdditions(ly[0], ly[1], ly[2], ly[3], s2);
}

// CovarianceSums for the AVX2 layout, the same sums: each block's derivatives back in pixel
// order, its first four and last four pixels' products added to OpenCV's four lanes in turn,
// the rest one by one.
FOEGROUND_AVX2 void OrderedCovarianceAvx2(const Patch& p, float* a11, float* a12, float* a22) {
  // The inverse of BlockOrder's block shuffle.
  const __m256i natural = _mm256_setr_epi8(0, 1, 4, 5, 8, 9, 12, 13, 2, 3, 6, 7, 10, 11, 14, 15, 0,
                                           1, 4, 5, 8, 9, 12, 13, 2, 3, 6, 7, 10, 11, 14, 15);
  __m128 q11 = _mm_setzero_ps(), q12 = _mm_setzero_ps(), q22 = _mm_setzero_ps();
  float s11 = 0.f, s12 = 0.f, s22 = 0.f;
  const int rest = p.width - 8 * p.blocks;
  const bool rest_high = p.blocks == 1;
  alignas(32) float t11[8], t12[8], t22[8];
  for (int y = 0; y < p.height; ++y) {
    const int o = y * kFast;
    const __m256i gx = LoadShorts(p.ix + o), gy = LoadShorts(p.iy + o);
    if (p.blocks >= 1) {
      const __m256i nx = _mm256_shuffle_epi8(gx, natural), ny = _mm256_shuffle_epi8(gy, natural);
      for (int b = 0; b < p.blocks; ++b) {
        const __m256 fx = _mm256_cvtepi32_ps(_mm256_cvtepi16_epi32(
            b == 0 ? _mm256_castsi256_si128(nx) : _mm256_extracti128_si256(nx, 1)));
        const __m256 fy = _mm256_cvtepi32_ps(_mm256_cvtepi16_epi32(
            b == 0 ? _mm256_castsi256_si128(ny) : _mm256_extracti128_si256(ny, 1)));
        const __m256 xx = _mm256_mul_ps(fx, fx), xy = _mm256_mul_ps(fx, fy);
        const __m256 yy = _mm256_mul_ps(fy, fy);
        q22 = _mm_add_ps(q22, _mm256_castps256_ps128(yy));
        q12 = _mm_add_ps(q12, _mm256_castps256_ps128(xy));
        q11 = _mm_add_ps(q11, _mm256_castps256_ps128(xx));
        q22 = _mm_add_ps(q22, _mm256_extractf128_ps(yy, 1));
        q12 = _mm_add_ps(q12, _mm256_extractf128_ps(xy, 1));
        q11 = _mm_add_ps(q11, _mm256_extractf128_ps(xx, 1));
      }
    }
    if (rest > 0) {
      _mm256_store_ps(t11, HalfProducts(gx, gx, rest_high));
      _mm256_store_ps(t12, HalfProducts(gx, gy, rest_high));
      _mm256_store_ps(t22, HalfProducts(gy, gy, rest_high));
      for (int k = 0; k < rest; ++k) {
        s11 += t11[k];
        s12 += t12[k];
        s22 += t22[k];
      }
    }
  }
  alignas(16) float l11[4], l12[4], l22[4];
  _mm_store_ps(l11, q11);
  _mm_store_ps(l12, q12);
  _mm_store_ps(l22, q22);
  *a11 = FinalAdditions(l11[0], l11[1], l11[2], l11[3], s11);
  *a12 = FinalAdditions(l12[0], l12[1], l12[2], l12[3], s12);
  *a22 = FinalAdditions(l22[0], l22[1], l22[2], l22[3], s22);
}

// PatchError for windows up to 16 x 16 (exact integer sum, as in PatchError).
FOEGROUND_AVX2 float PatchErrorAvx2(const cv::Mat& next, int x0, int y0, const Weights& w,
                                    Patch* p) {
  DifferencesAvx2(next, x0, y0, w, p);
  __m256i s = _mm256_setzero_si256();
  const __m256i ones = _mm256_set1_epi16(1);
  for (int y = 0; y < p->height; ++y) {
    const __m256i df = LoadShorts(p->diff + y * kFast);
    s = _mm256_add_epi32(s, _mm256_madd_epi16(_mm256_abs_epi16(df), ones));
  }
  const LaneSums l = Lanes(s);
  std::int64_t sum = 0;
  for (int k = 0; k < 8; ++k) sum += l.lane[k];
  return static_cast<float>(sum) * 1.f / static_cast<float>(32 * p->width * p->height);
}

#endif

struct Config {
  cv::Size window;
  int max_level = 0;
  int max_count = 30;
  double epsilon = 1e-4;  // squared, as OpenCV compares it
  float min_eigen = 1e-4f;
  bool avx2 = false;
};

struct Counters {
  long long integer_iterations = 0, ordered_iterations = 0;
  long long integer_covariances = 0, ordered_covariances = 0;
};

#if defined(__GNUC__)
#define FOEGROUND_LK_INLINE inline __attribute__((always_inline))
#else
#define FOEGROUND_LK_INLINE inline
#endif

// One point through all levels, as OpenCV's LKTrackerInvoker takes it through each in turn, one
// step at a time (a level's set-up, or one iteration). Each iteration depends on the one before,
// so one point alone keeps the core waiting on its chain of dependent operations; TrackRange
// advances two points in alternation, whose steps are independent and overlap.
class PointTrack {
 public:
  PointTrack(const Config& cfg, const std::vector<Level>& prev, const std::vector<Level>& next,
             Patch* patch, Counters* counters)
      : cfg_(cfg),
        prev_(prev),
        next_(next),
        p_(patch),
        counters_(counters),
        half_win_((cfg.window.width - 1) * 0.5f, (cfg.window.height - 1) * 0.5f),
        fast_window_(cfg.avx2 && patch->stride == kFast) {}

  // Starts a point; false if it is already done (every level failed its set-up).
  FOEGROUND_LK_INLINE bool Begin(const cv::Point2f& prev_point, cv::Point2f* next_point,
                                 unsigned char* status, float* error) {
    prev_point_ = prev_point;
    next_point_ = next_point;
    status_ = status;
    error_ = error;
    *status_ = 1;
    next_pt_out_ = *next_point;
    level_ = cfg_.max_level;
    return SetUpLevel();
  }

  // One LK iteration, and at the level's end the next level's set-up; false when the point is
  // done.
  FOEGROUND_LK_INLINE bool Step() {
    if (Iterate()) return true;
    EndLevel();
    --level_;
    return SetUpLevel();
  }

 private:
  // From level_ down: the set-up of each level until one has iterations to run. False when no
  // level is left (the result is then written).
  FOEGROUND_LK_INLINE bool SetUpLevel() {
    const cv::Size win = cfg_.window;
    for (; level_ >= 0; --level_) {
      const cv::Mat& img_i = *prev_[level_].image;
      const cv::Point2f scaled = prev_point_ * static_cast<float>(1. / (1 << level_));
      next_pt_out_ = level_ == cfg_.max_level
                         ? next_pt_out_ * static_cast<float>(1. / (1 << level_))
                         : next_pt_out_ * 2.f;
      const cv::Point2f prev_pt = scaled - half_win_;
      const int ix0 = cvFloor(prev_pt.x), iy0 = cvFloor(prev_pt.y);
      if (ix0 < -win.width || ix0 >= img_i.cols || iy0 < -win.height || iy0 >= img_i.rows) {
        if (level_ == 0) {
          *status_ = 0;
          if (error_ != nullptr) *error_ = 0.f;
        }
        continue;
      }
      const Weights wp = BilinearWeights(prev_pt.x - ix0, prev_pt.y - iy0);
#if FOEGROUND_LK_AVX2
      // The vector loads read 17 pixels of a row from the window's left edge: within the
      // pyramid's border unless the window hangs over the right edge of the bordered level.
      if (fast_window_ && ix0 + kFast + 1 <= img_i.cols + prev_[level_].right_slack &&
          ix0 + kFast + 1 <= img_i.cols + prev_[level_].deriv_right_slack) {
        ExtractPatchAvx2(prev_[level_], ix0, iy0, wp, p_);
      } else {
        ExtractPatch(prev_[level_], ix0, iy0, wp, p_);
      }
#else
      ExtractPatch(prev_[level_], ix0, iy0, wp, p_);
#endif
      float s11, s12, s22;
      bool exact = false;
#if FOEGROUND_LK_AVX2
      if (fast_window_) {
        exact = IntegerCovariance(*p_, &s11, &s12, &s22);
        if (!exact) OrderedCovarianceAvx2(*p_, &s11, &s12, &s22);
      } else {
        CovarianceSums(*p_, &s11, &s12, &s22);
      }
#else
      CovarianceSums(*p_, &s11, &s12, &s22);
#endif
      ++(exact ? counters_->integer_covariances : counters_->ordered_covariances);
      a11_ = s11 * kFloatScale;
      a12_ = s12 * kFloatScale;
      a22_ = s22 * kFloatScale;
      det_ = a11_ * a22_ - a12_ * a12_;
      const float min_eig =
          (a22_ + a11_ - std::sqrt((a11_ - a22_) * (a11_ - a22_) + 4.f * a12_ * a12_)) /
          static_cast<float>(2 * win.width * win.height);
      if (min_eig < cfg_.min_eigen || det_ < FLT_EPSILON) {
        if (level_ == 0) *status_ = 0;
        continue;
      }
      det_ = 1.f / det_;
      next_pt_ = next_pt_out_ - half_win_;
      j_ = 0;
      if (cfg_.max_count > 0) return true;
      EndLevel();
    }
    *next_point_ = next_pt_out_;
    return false;
  }

  // Iteration j_ of this level; false when the level's iterations are over.
  FOEGROUND_LK_INLINE bool Iterate() {
    const cv::Size win = cfg_.window;
    const cv::Mat& img_j = *next_[level_].image;
    const int jx = cvFloor(next_pt_.x), jy = cvFloor(next_pt_.y);
    if (jx < -win.width || jx >= img_j.cols || jy < -win.height || jy >= img_j.rows) {
      if (level_ == 0) *status_ = 0;
      return false;
    }
    const Weights wn = BilinearWeights(next_pt_.x - jx, next_pt_.y - jy);
    float b1 = 0.f, b2 = 0.f;
    bool done = false;
#if FOEGROUND_LK_AVX2
    if (fast_window_ && jx + kFast + 1 <= img_j.cols + next_[level_].right_slack) {
      const bool exact = IntegerMismatch(img_j, jx, jy, wn, p_, &b1, &b2);
      if (!exact) OrderedMismatchAvx2(*p_, &b1, &b2);
      ++(exact ? counters_->integer_iterations : counters_->ordered_iterations);
      done = true;
    }
#endif
    if (!done) {
      Differences(img_j, jx, jy, wn, p_);
      OrderedMismatch(*p_, &b1, &b2);
      ++counters_->ordered_iterations;
    }
    b1 *= kFloatScale;
    b2 *= kFloatScale;
    const cv::Point2f delta(static_cast<float>((a12_ * b2 - a22_ * b1) * det_),
                            static_cast<float>((a12_ * b1 - a11_ * b2) * det_));
    next_pt_ += delta;
    next_pt_out_ = next_pt_ + half_win_;
    if (delta.ddot(delta) <= cfg_.epsilon) return false;
    if (j_ > 0 && std::abs(delta.x + prev_delta_.x) < 0.01 &&
        std::abs(delta.y + prev_delta_.y) < 0.01) {
      next_pt_out_ -= delta * 0.5f;
      return false;
    }
    prev_delta_ = delta;
    return ++j_ < cfg_.max_count;
  }

  // The patch error after level 0's iterations.
  FOEGROUND_LK_INLINE void EndLevel() {
    if (!*status_ || error_ == nullptr || level_ != 0) return;
    const cv::Size win = cfg_.window;
    const cv::Mat& img_j = *next_[level_].image;
    const cv::Point2f q = next_pt_out_ - half_win_;
    const int ex = cvFloor(q.x), ey = cvFloor(q.y);
    if (ex < -win.width || ex >= img_j.cols || ey < -win.height || ey >= img_j.rows) {
      *status_ = 0;
      return;
    }
    const Weights we = BilinearWeights(q.x - ex, q.y - ey);
#if FOEGROUND_LK_AVX2
    if (fast_window_ && ex + kFast + 1 <= img_j.cols + next_[level_].right_slack) {
      *error_ = PatchErrorAvx2(img_j, ex, ey, we, p_);
      return;
    }
#endif
    *error_ = PatchError(img_j, ex, ey, we, p_);
  }

  const Config& cfg_;
  const std::vector<Level>& prev_;
  const std::vector<Level>& next_;
  Patch* p_;
  Counters* counters_;
  const cv::Point2f half_win_;
  const bool fast_window_;
  cv::Point2f prev_point_;
  cv::Point2f* next_point_ = nullptr;
  unsigned char* status_ = nullptr;
  float* error_ = nullptr;
  int level_ = 0, j_ = 0;
  cv::Point2f next_pt_, next_pt_out_, prev_delta_;
  float a11_ = 0.f, a12_ = 0.f, a22_ = 0.f, det_ = 0.f;
};

// Points [begin, end), two at a time in alternation (PointTrack). With an x86-64-v3 (AVX2) clone
// beside the baseline one, so that the AVX2 kernels can be inlined into it; the same arithmetic
// in both (contraction is off: no multiply-add is fused).
#if FOEGROUND_LK_AVX2 && defined(__linux__)
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
void TrackRange(const Config& cfg, const std::vector<Level>& prev, const std::vector<Level>& next,
                const std::vector<cv::Point2f>& prev_points, std::vector<cv::Point2f>* next_points,
                std::vector<unsigned char>* status, std::vector<float>* error, int begin,
                int end, Patch* patch_a, Patch* patch_b, Counters* counters) {
  PointTrack a(cfg, prev, next, patch_a, counters), b(cfg, prev, next, patch_b, counters);
  int i = begin;
  // Starts the next points on t until one needs steps; false when the range is used up.
  const auto feed = [&](PointTrack& t) {
    for (; i < end; ++i) {
      if (t.Begin(prev_points[i], &(*next_points)[i], &(*status)[i],
                  error != nullptr ? &(*error)[i] : nullptr)) {
        ++i;
        return true;
      }
    }
    return false;
  };
  bool a_live = feed(a), b_live = feed(b);
  while (a_live || b_live) {
    if (a_live && !a.Step()) a_live = feed(a);
    if (b_live && !b.Step()) b_live = feed(b);
  }
}

// The levels of a pyramid built with derivatives: image, derivative, image, ...
std::vector<Level> Levels(const std::vector<cv::Mat>& pyramid, const char* name) {
  if (pyramid.size() < 2 || pyramid.size() % 2 != 0 || pyramid[1].type() != CV_16SC2) {
    throw std::invalid_argument(std::string(name) +
                                ": a pyramid with derivatives (cv::buildOpticalFlowPyramid(..., "
                                "true)) is required");
  }
  std::vector<Level> levels(pyramid.size() / 2);
  for (size_t i = 0; i < levels.size(); ++i) {
    const cv::Mat& img = pyramid[2 * i];
    if (img.type() != CV_8UC1 || pyramid[2 * i + 1].size() != img.size()) {
      throw std::invalid_argument(std::string(name) + ": level " + std::to_string(i) +
                                  " is not 8-bit single-channel with derivatives of its size");
    }
    cv::Size whole;
    cv::Point ofs;
    img.locateROI(whole, ofs);
    levels[i].image = &pyramid[2 * i];
    levels[i].deriv = &pyramid[2 * i + 1];
    levels[i].right_slack = whole.width - ofs.x - img.cols;
    pyramid[2 * i + 1].locateROI(whole, ofs);
    levels[i].deriv_right_slack = whole.width - ofs.x - img.cols;
  }
  return levels;
}

}  // namespace

void TrackPyramidalLK(const std::vector<cv::Mat>& prev_pyramid,
                      const std::vector<cv::Mat>& next_pyramid,
                      const std::vector<cv::Point2f>& prev_points,
                      std::vector<cv::Point2f>* next_points, std::vector<unsigned char>* status,
                      std::vector<float>* error, cv::Size window, int max_level,
                      const cv::TermCriteria& criteria, bool use_avx2) {
  if (window.width <= 2 || window.height <= 2) {
    throw std::invalid_argument("TrackPyramidalLK: window must be larger than 2 x 2");
  }
  if (max_level < 0) throw std::invalid_argument("TrackPyramidalLK: max_level must be >= 0");
  if (prev_points.empty()) {
    next_points->clear();
    status->clear();
    if (error != nullptr) error->clear();
    return;
  }
  if (next_points->size() != prev_points.size()) {
    throw std::invalid_argument("TrackPyramidalLK: next_points must hold one guess per point");
  }
  const std::vector<Level> prev = Levels(prev_pyramid, "prev_pyramid");
  const std::vector<Level> next = Levels(next_pyramid, "next_pyramid");
  Config cfg;
  cfg.window = window;
  cfg.max_level =
      std::min({max_level, static_cast<int>(prev.size()) - 1, static_cast<int>(next.size()) - 1});
  for (int l = 0; l <= cfg.max_level; ++l) {
    if (prev[l].image->size() != next[l].image->size()) {
      throw std::invalid_argument("TrackPyramidalLK: the pyramids' level " + std::to_string(l) +
                                  " sizes differ");
    }
  }
  // OpenCV's clamps: at most 100 iterations, epsilon in [0, 10], compared squared.
  cfg.max_count = (criteria.type & cv::TermCriteria::COUNT) == 0
                      ? 30
                      : std::min(std::max(criteria.maxCount, 0), 100);
  const double eps = (criteria.type & cv::TermCriteria::EPS) == 0
                         ? 0.01
                         : std::min(std::max(criteria.epsilon, 0.), 10.);
  cfg.epsilon = eps * eps;
#if FOEGROUND_LK_AVX2
  cfg.avx2 = use_avx2 && CpuHasAvx2();
#else
  (void)use_avx2;
#endif

  const int n = static_cast<int>(prev_points.size());
  status->resize(n);
  if (error != nullptr) error->resize(n);
  const bool fast = window.width <= kFast && window.height <= kFast;
  cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& range) {
    const int stride = fast ? kFast : window.width;
    const int rows = fast ? kFast : window.height;
    const int plane = stride * rows;
    // Two patches (the two points in flight), six planes each: intensities, derivatives, their
    // magnitudes, differences.
    alignas(32) short fixed[2 * 6 * kFast * kFast];
    std::vector<short> heap;
    short* base = fixed;
    if (!fast) {
      heap.resize(static_cast<size_t>(2) * 6 * plane);
      base = heap.data();
    }
    const int blocks = window.width / 8;
    int columns[kFast];
    if (fast) {
      // The AVX2 layout: within whole blocks, window column 8b + k at 8b + 2 (k % 4) + k / 4.
      for (int c = 0; c < window.width; ++c) {
        const int m = c % 8;
        columns[c] = c < blocks * 8 ? c - m + 2 * (m % 4) + m / 4 : c;
      }
    }
    Patch patches[2];
    for (int k = 0; k < 2; ++k) {
      Patch& p = patches[k];
      p.width = window.width;
      p.height = window.height;
      p.stride = stride;
      p.blocks = blocks;
      if (fast) p.col = columns;
      short* b = base + static_cast<size_t>(k) * 6 * plane;
      p.ival = b;
      p.ix = b + plane;
      p.iy = b + 2 * plane;
      p.abs_ix = b + 3 * plane;
      p.abs_iy = b + 4 * plane;
      p.diff = b + 5 * plane;
    }
    Counters counters;
    TrackRange(cfg, prev, next, prev_points, next_points, status, error, range.start, range.end,
               &patches[0], &patches[1], &counters);
    g_integer_iterations += counters.integer_iterations;
    g_ordered_iterations += counters.ordered_iterations;
    g_integer_covariances += counters.integer_covariances;
    g_ordered_covariances += counters.ordered_covariances;
  });
}

PyramidalLKCounters GetPyramidalLKCounters() {
  PyramidalLKCounters c;
  c.integer_iterations = g_integer_iterations.load();
  c.ordered_iterations = g_ordered_iterations.load();
  c.integer_covariances = g_integer_covariances.load();
  c.ordered_covariances = g_ordered_covariances.load();
  return c;
}

void ResetPyramidalLKCounters() {
  g_integer_iterations = 0;
  g_ordered_iterations = 0;
  g_integer_covariances = 0;
  g_ordered_covariances = 0;
}

}  // namespace foeground
