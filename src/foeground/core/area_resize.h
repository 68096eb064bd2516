#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace foeground {

// Reduces an 8-bit one-channel image by area averaging, the same pixels as
// cv::resize(src, dst, size, 0, 0, cv::INTER_AREA) (tested bit for bit), faster where the
// factor is not an integer.
//
// Why: OpenCV reduces by an integer factor with a fast block average, but by any other factor
// (854 -> 213 columns: the DAVIS clip's 854x480 frames at geometric mode's dense quarter size)
// with a generic loop that scatters each source pixel's weighted value into its output, a chain
// of dependent float additions: 0.41 ms a call at 854x480 -> 213x120 against 0.11 at an exact
// 852 -> 213 (2 cores, 2.1 GHz). Here each output pixel gathers its few weighted sources
// instead (the same weights, added in the same order, so the same floats), and output rows
// come from precomputed row weights: docs/bench.md, "Session 36".
//
// Integer factors, enlargements and other types go to cv::resize. The tables are kept in the
// object for the sizes of the last call.
class AreaResizer {
 public:
  // `dst` is (re)allocated to `size` (each side >= 1), of src's type; std::invalid_argument on
  // an empty `src` or size. `dst` may be `src`.
  void Resize(const cv::Mat& src, cv::Size size, cv::Mat* dst);
  // The same pixels, for a `src` that is zero outside `nonzero` (not checked): only the output
  // pixels whose taps reach into it are computed, the others are set to zero. A mask of a few
  // objects' discs and hulls is the use (GeometricClassifier's dense support, each frame).
  void Resize(const cv::Mat& src, const cv::Rect& nonzero, cv::Size size, cv::Mat* dst);

 private:
  // One axis's taps: output index i takes sources first[i] .. first[i] + count[i] - 1 with
  // weights weight[offset[i] ...].
  struct Axis {
    int src = 0, dst = 0;
    std::vector<int> first, count, offset;
    std::vector<float> weight;
  };
  static void Build(int src_size, int dst_size, Axis* axis);
  // The output indices [*begin, *end) whose taps reach into the sources [lo, hi).
  static void Reach(const Axis& axis, int lo, int hi, int* begin, int* end);
  void ResizeTaps(const cv::Mat& src, const cv::Rect& nonzero, cv::Size size, cv::Mat* dst);

  Axis x_, y_;
  std::vector<float> row_, sum_;
};

}  // namespace foeground
