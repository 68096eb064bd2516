#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

namespace foeground::eval {

// Confusion counts of a binary "moving" decision (pixels or flow vectors).
struct ConfusionCounts {
  std::int64_t tp = 0, fp = 0, tn = 0, fn = 0;

  ConfusionCounts& operator+=(const ConfusionCounts& o) {
    tp += o.tp;
    fp += o.fp;
    tn += o.tn;
    fn += o.fn;
    return *this;
  }
  std::int64_t total() const { return tp + fp + tn + fn; }
};

// The CDnet 2014 metrics. A ratio whose denominator is 0 is NaN (JSON null, "n/a").
struct CdnetMetrics {
  double recall = 0.0;       // TP / (TP + FN)
  double specificity = 0.0;  // TN / (TN + FP)
  double fpr = 0.0;          // FP / (FP + TN)
  double fnr = 0.0;          // FN / (TP + FN)
  double pwc = 0.0;          // percentage of wrong classifications, 100 (FN + FP) / total
  double precision = 0.0;    // TP / (TP + FP)
  double f_measure = 0.0;    // 2 precision recall / (precision + recall)
};

CdnetMetrics ComputeCdnetMetrics(const ConfusionCounts& c);

// Ground-truth label of a pixel after reading (ReadGroundTruthMask maps every format to this).
inline constexpr unsigned char kGtBackground = 0;
inline constexpr unsigned char kGtForeground = 255;
inline constexpr unsigned char kGtIgnore = 170;

// Counts one frame. `prediction`: CV_8U, non-zero = moving. `groundtruth`: CV_8U with
// kGtBackground / kGtForeground / kGtIgnore (ignored pixels are not counted). `roi`: empty
// or CV_8U, zero = outside the region of interest (not counted). Sizes must match (throws
// std::invalid_argument).
ConfusionCounts CountMaskPixels(const cv::Mat& prediction, const cv::Mat& groundtruth,
                                const cv::Mat& roi = cv::Mat());

// An axis-aligned box in pixels covering [x, x + w) x [y, y + h).
struct BoxPx {
  double x = 0.0, y = 0.0, w = 0.0, h = 0.0;
};

double IoU(const BoxPx& a, const BoxPx& b);

struct BoxMatch {
  int tp = 0;                              // matched pairs
  int fp = 0;                              // unmatched predictions
  int fn = 0;                              // unmatched truths
  std::vector<std::pair<int, int>> pairs;  // (prediction index, truth index), by falling IoU
};

// Greedy one-to-one matching: all pairs with IoU >= min_iou, highest IoU first (ties: lower
// prediction index, then lower truth index), each box used at most once.
BoxMatch MatchBoxes(const std::vector<BoxPx>& predictions, const std::vector<BoxPx>& truths,
                    double min_iou = 0.5);

// Median and q-quantile (linear interpolation between order statistics, q in [0, 1]) of a
// sample; NaN for an empty one.
double Quantile(std::vector<double> values, double q);

}  // namespace foeground::eval
