#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace foeground {

// Buffers CornerMinEigenVal reuses from call to call: once they have grown to the largest
// region asked for, a call allocates nothing.
struct MinEigenScratch {
  std::vector<float> window;          // the region and a 1 px border, as float
  std::vector<float> diff, smooth;    // Sobel's row passes: [-1 0 1] and [1 2 1] x scale
  std::vector<float> xx, xy, yy;      // gradient products
  std::vector<double> sx, sy, sz;     // their row sums over the block
  std::vector<double> ext, column;    // one border-extended row; the running column sums
  std::vector<float> xx_box, xy_box;  // block sums of the products
  std::vector<float> eig;             // the result
};

// Shi and Tomasi's corner response, the smaller eigenvalue of the gradient covariance over a
// block_size x block_size block, at every pixel of `roi` in `gray` (CV_8UC1): the values of
// cv::cornerMinEigenVal(gray(roi), eig, block_size, 3) in OpenCV 4.6, bit for bit, without its
// temporaries (about 50 allocations a call, 3.6k a frame in the tracker's per-cell detection).
//
// What OpenCV computes, and so this: Sobel 3x3 derivatives scaled by 1 / (4 block_size 255),
// reading the image around the region (reflected, 101, only at the image's own border); the
// products dx^2, dx dy, dy^2 as float; their unnormalised box sums over the block, reflected
// (101) at the region's border, in double (rows summed directly for blocks of 3 and 5, running
// sums otherwise; columns always as running sums), rounded to float; then
// (a + c) - sqrt((a - c)^2 + b^2) with a, c half the squared sums and b the cross sum. The
// Sobel passes round as OpenCV's AVX2 filter code does (fused multiply-adds); on a machine where
// OpenCV takes its SSE path instead the two differ in the last bits (about 2e-5 of a region's
// largest value), and this one gives the same result everywhere.
//
// Returns a CV_32FC1 header of roi's size on scratch->eig, valid until the next call with that
// scratch. block_size: odd, >= 3. roi: inside gray and not empty.
cv::Mat CornerMinEigenVal(const cv::Mat& gray, const cv::Rect& roi, int block_size,
                          MinEigenScratch* scratch);

}  // namespace foeground
