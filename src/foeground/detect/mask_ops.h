#pragma once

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

// cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S) computed on the
// mask's non-zero bounding box only: the same components, numbered in the same (raster) order.
// The box's corner is rounded down to even coordinates so that a 2x2-block scan (OpenCV's
// default for 8-connectivity) pairs the same rows and columns as over the whole frame; the
// test finds the same labels without the rounding too, so it is a precaution, not a need.
struct BoxedComponents {
  cv::Rect box;    // where labels were computed (frame pixels); empty for an empty mask
  int count = 1;   // number of labels, background (0) included
  cv::Mat labels;  // CV_32S, box.size(): labels of the pixels of `box`
  // As OpenCV's, left / top in frame pixels for the components (rows >= 1); row 0 (the
  // background) is OpenCV's over the box, in the box's pixels (all zero for an empty mask).
  cv::Mat stats;
  cv::Mat centroids;  // as OpenCV's, in the box's pixels
  cv::Mat storage;    // CV_32S, at least the mask's size: `labels` is its top-left corner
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
// its open side). Works on the mask's non-zero bounding box, padded by one pixel of background;
// `scratch` is reused from call to call.
void FillHoles(cv::Mat* mask, cv::Mat* scratch);

}  // namespace foeground
