#pragma once

#include <vector>

#include <opencv2/core.hpp>

namespace foeground {

// Pyramidal Lucas-Kanade (Bouguet's formulation), giving the results of OpenCV 4.6's
// cv::calcOpticalFlowPyrLK(prev_pyramid, next_pyramid, prev_points, *next_points, *status, *error,
// window, max_level, criteria, cv::OPTFLOW_USE_INITIAL_FLOW, 1e-4) bit for bit: the same
// positions, status and patch errors, in less time.
//
// Why: LK was 42-45 % of the CPU of a frame, and most of that in OpenCV's scalar loop over the
// pixels of each window row that its 8-pixel vector loop leaves over (7 of 15 at the pipeline's
// 15 px window). A 16 px window avoids that loop but changes every result (27-scene mask F
// 0.8549 -> 0.8437). This keeps the 15 px results: 3.0 against OpenCV's 8.8 ms for 1500 points
// on one thread (bench/pyramidal_lk_bench.cc).
//
// OpenCV computes in fixed point (bilinear weights of 1/2^14, intensities of 1/32, Scharr
// derivatives) but sums the window's products in float, in the order its loops take: four vector
// lanes over the 8-pixel blocks of each row (pixels k and k + 4 into lane k), one scalar sum over
// the rest, then fixed final additions. Where the products' magnitudes summed over one of those
// accumulators stay below 2^24, each of its partial float sums is an exact integer, so its result
// is the integer sum: then the sums are 32-bit integer sums with AVX2, and only the final
// additions are made in float, as OpenCV makes them (75 % of the iterations and 56 % of the
// covariance sums on the shipped clip). Elsewhere OpenCV's order is followed step by step.
//
// The pyramids are as cv::buildOpticalFlowPyramid(image, pyramid, window, levels, true) builds
// them: 8-bit single-channel levels with their Scharr derivatives (CV_16SC2) and a border of the
// window's size. `next_points` holds the initial guesses on entry (same size as prev_points) and
// the results on return; `error` may be nullptr (no patch errors computed, as cv::noArray()).
// An empty prev_points empties the outputs, as OpenCV does.
//
// Points are tracked in parallel (cv::parallel_for_); each point's result depends on that point
// alone, so the thread count never changes a result. Without AVX2 (or a non-GCC compiler) every
// sum takes the exact order: same results, slower.
//
// `use_avx2` = false takes the portable code even where AVX2 is available (for tests and
// comparisons; the results are the same).
//
// Throws std::invalid_argument for pyramids without derivatives or of different shapes, a window
// of 2 px or less, a negative max_level, or next_points of the wrong size.
void TrackPyramidalLK(const std::vector<cv::Mat>& prev_pyramid,
                      const std::vector<cv::Mat>& next_pyramid,
                      const std::vector<cv::Point2f>& prev_points,
                      std::vector<cv::Point2f>* next_points, std::vector<unsigned char>* status,
                      std::vector<float>* error, cv::Size window, int max_level,
                      const cv::TermCriteria& criteria, bool use_avx2 = true);

// How TrackPyramidalLK summed (for tests and benchmarks): LK iterations (mismatch vectors) and
// patches (covariance sums) whose sums took the integer path, and those that took OpenCV's order.
struct PyramidalLKCounters {
  long long integer_iterations = 0;
  long long ordered_iterations = 0;
  long long integer_covariances = 0;
  long long ordered_covariances = 0;
};
// Counters of all calls since the last ResetPyramidalLKCounters(), over all threads.
PyramidalLKCounters GetPyramidalLKCounters();
void ResetPyramidalLKCounters();

}  // namespace foeground
