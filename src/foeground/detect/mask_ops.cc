#include "foeground/detect/mask_ops.h"

#include <algorithm>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace foeground {

void DilateNearSetPixels(const cv::Mat& mask, const cv::Mat& kernel, cv::Mat* out) {
  if (mask.type() != CV_8UC1) throw std::invalid_argument("DilateNearSetPixels: 8-bit mask");
  if (kernel.cols % 2 == 0 || kernel.rows % 2 == 0) {
    throw std::invalid_argument("DilateNearSetPixels: odd-sized kernel");
  }
  out->create(mask.size(), CV_8UC1);
  out->setTo(0);
  const cv::Rect box = cv::boundingRect(mask);
  if (box.empty()) return;
  const int rx = kernel.cols / 2, ry = kernel.rows / 2;
  const cv::Rect roi = cv::Rect(box.x - rx, box.y - ry, box.width + 2 * rx, box.height + 2 * ry) &
                       cv::Rect(0, 0, mask.cols, mask.rows);
  // Inside roi the result is the whole frame's: OpenCV reads the pixels around a sub-matrix
  // from the full image, and those within reach of roi but outside it are 0 anyway.
  cv::Mat dst = (*out)(roi);
  cv::dilate(mask(roi), dst, kernel);
}

void LabelComponentsInBox(const cv::Mat& mask, BoxedComponents* out) {
  if (mask.type() != CV_8UC1) throw std::invalid_argument("LabelComponentsInBox: 8-bit mask");
  cv::Rect box = cv::boundingRect(mask);
  if (box.empty()) {
    out->box = cv::Rect();
    out->count = 1;
    out->stats = cv::Mat::zeros(1, 5, CV_32S);
    out->labels.release();
    return;
  }
  box = cv::Rect(cv::Point(box.x & ~1, box.y & ~1), box.br());
  out->box = box;
  // Labels go into a buffer of the mask's size, kept from call to call: the box's size changes
  // every frame, and a fresh buffer for it would be page-faulted in each time.
  if (out->storage.rows < mask.rows || out->storage.cols < mask.cols) {
    out->storage.create(mask.size(), CV_32S);
  }
  out->labels = out->storage(cv::Rect(0, 0, box.width, box.height));
  out->count = cv::connectedComponentsWithStats(mask(box), out->labels, out->stats, out->centroids,
                                                8, CV_32S);
  // The components' rows only: row 0 (the background) may hold OpenCV's "no pixel" values
  // (INT_MAX for left / top when the box has no background pixel), which must stay as they are.
  for (int c = 1; c < out->count; ++c) {
    out->stats.at<int>(c, cv::CC_STAT_LEFT) += box.x;
    out->stats.at<int>(c, cv::CC_STAT_TOP) += box.y;
  }
}

void FillHoles(cv::Mat* mask, cv::Mat* scratch) {
  if (mask->type() != CV_8UC1) throw std::invalid_argument("FillHoles: 8-bit mask");
  const cv::Rect box = cv::boundingRect(*mask);
  if (box.empty()) return;
  // The box with a one-pixel frame of background, which stands for everything outside the box
  // (all background, since the box holds every set pixel) and outside the image.
  const cv::Size padded(box.width + 2, box.height + 2);
  if (scratch->rows < padded.height || scratch->cols < padded.width) {
    scratch->create(
        cv::Size(std::max(scratch->cols, padded.width), std::max(scratch->rows, padded.height)),
        CV_8UC1);
  }
  cv::Mat work = (*scratch)(cv::Rect(0, 0, padded.width, padded.height));
  work.setTo(0);
  cv::Mat inner = work(cv::Rect(1, 1, box.width, box.height));
  (*mask)(box).copyTo(inner);
  // The outside, and every zero pixel it reaches, becomes 1; what stays 0 is a hole.
  cv::floodFill(work, cv::Point(0, 0), 1, nullptr, 0, 0, 4);
  cv::Mat target = (*mask)(box);
  for (int y = 0; y < box.height; ++y) {
    const unsigned char* w = inner.ptr<unsigned char>(y);
    unsigned char* m = target.ptr<unsigned char>(y);
    for (int x = 0; x < box.width; ++x) {
      if (w[x] == 0) m[x] = 255;
    }
  }
}

}  // namespace foeground
