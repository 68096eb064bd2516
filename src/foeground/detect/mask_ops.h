#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace foeground {

// Morphology and labelling of sparse masks (mostly background, a few object regions) at the cost
// of the regions' bounding box instead of the whole frame, with exactly OpenCV's results.

// cv::dilate(mask, *out, kernel) for an 8-bit single-channel mask and an odd-sized kernel with
// the default (centre) anchor and border: only the mask's non-zero bounding box, grown by the
// kernel's half-size, is dilated; nothing farther from a set pixel can be set. *out gets the
// mask's size.
void DilateNearSetPixels(const cv::Mat& mask, const cv::Mat& kernel, cv::Mat* out);

// A run of set (or, for FillHoles, unset) pixels of one row: box pixels, x1 inclusive.
struct PixelRun {
  int y, x0, x1;
};

// cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S) computed on the
// mask's non-zero bounding box only: the same components, labels, stats and centroids, bit for
// bit. OpenCV's default for 8-connectivity (Spaghetti) scans 2x2 blocks and numbers the
// components in the raster order of the blocks (pairs of rows), not of the pixels: the first of
// two components can be the one that starts a row lower. The box's corner is rounded down to
// even coordinates so that its blocks are the whole frame's.
// The labelling itself works on the mask's runs of set pixels (union-find of the runs that touch
// on consecutive rows), at the cost of the runs, not of the pixels: OpenCV's scan, with its
// statistics, was a millisecond or more a frame (docs/bench.md, "Session 32"). A box with no
// background pixel at all, whose background row OpenCV fills with its "no pixel" values, is
// left to OpenCV.
struct BoxedComponents {
  cv::Rect box;    // where labels were computed (frame pixels); empty for an empty mask
  int count = 1;   // number of labels, background (0) included
  cv::Mat labels;  // CV_32S, box.size(): labels of the pixels of `box`
  // As OpenCV's, left / top in frame pixels for the components (rows >= 1); row 0 (the
  // background) is OpenCV's over the box, in the box's pixels (all zero for an empty mask).
  cv::Mat stats;
  cv::Mat centroids;  // as OpenCV's, in the box's pixels
  cv::Mat storage;    // CV_32S, at least the mask's size: `labels` is its top-left corner
  // The labelling's buffers, kept from call to call.
  std::vector<PixelRun> runs;
  std::vector<int> row_begin;  // per box row, its first run (and one past the last row)
  std::vector<int> parent;     // union-find over runs, then the run's final label
  std::vector<int> order;      // the root runs, in label order
  struct Sums {                // per label: bounds, area and coordinate sums (box pixels)
    int left, top, right, bottom;
    std::int64_t area, sum_x, sum_y;
  };
  std::vector<Sums> sums;
  // Label of a frame pixel (0 outside the box).
  int LabelAt(const cv::Point& p) const {
    return box.contains(p) ? labels.at<int>(p - box.tl()) : 0;
  }
  cv::Rect Bounds(int label) const {
    return cv::Rect(stats.at<int>(label, cv::CC_STAT_LEFT), stats.at<int>(label, cv::CC_STAT_TOP),
                    stats.at<int>(label, cv::CC_STAT_WIDTH),
                    stats.at<int>(label, cv::CC_STAT_HEIGHT));
  }
  int Area(int label) const { return stats.at<int>(label, cv::CC_STAT_AREA); }
};
// Reuses `out`'s buffers from call to call.
void LabelComponentsInBox(const cv::Mat& mask, BoxedComponents* out);

// Sets the holes of an 8-bit single-channel mask to 255: every zero pixel from which no path of
// zero pixels (4-connected, the complement of the regions' 8-connectivity) leads out of the
// image. Background that reaches the image's edge is not a hole (a region cut by the edge keeps
// its open side). Works on the runs of background in the mask's non-zero bounding box (cost of
// the runs; a flood fill of the box was 0.3-0.4 ms a frame, docs/bench.md "Session 32").
struct FillHolesScratch {  // FillHoles' buffers, reused from call to call
  std::vector<PixelRun> runs, background;
  std::vector<int> row_begin, background_begin, parent;
  std::vector<char> outside;
};
void FillHoles(cv::Mat* mask, FillHolesScratch* scratch);

}  // namespace foeground
