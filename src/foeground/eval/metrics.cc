#include "foeground/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <tuple>

namespace foeground::eval {
namespace {

double Ratio(double num, double den) {
  return den > 0.0 ? num / den : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

CdnetMetrics ComputeCdnetMetrics(const ConfusionCounts& c) {
  const double tp = c.tp, fp = c.fp, tn = c.tn, fn = c.fn;
  CdnetMetrics m;
  m.recall = Ratio(tp, tp + fn);
  m.specificity = Ratio(tn, tn + fp);
  m.fpr = Ratio(fp, fp + tn);
  m.fnr = Ratio(fn, tp + fn);
  m.pwc = 100.0 * Ratio(fn + fp, tp + fn + fp + tn);
  m.precision = Ratio(tp, tp + fp);
  // CDnet's F-measure from precision and recall; with no true and no predicted positives it
  // is undefined (NaN) rather than 0 or 1.
  m.f_measure = Ratio(2.0 * m.precision * m.recall, m.precision + m.recall);
  if (std::isnan(m.precision) || std::isnan(m.recall)) {
    m.f_measure = std::numeric_limits<double>::quiet_NaN();
  }
  return m;
}

ConfusionCounts CountMaskPixels(const cv::Mat& prediction, const cv::Mat& groundtruth,
                                const cv::Mat& roi) {
  if (prediction.type() != CV_8U || groundtruth.type() != CV_8U) {
    throw std::invalid_argument("masks must be 8-bit single-channel");
  }
  if (prediction.size() != groundtruth.size()) {
    throw std::invalid_argument("prediction " + std::to_string(prediction.cols) + "x" +
                                std::to_string(prediction.rows) + " and ground truth " +
                                std::to_string(groundtruth.cols) + "x" +
                                std::to_string(groundtruth.rows) + " differ in size");
  }
  if (!roi.empty() && (roi.type() != CV_8U || roi.size() != groundtruth.size())) {
    throw std::invalid_argument("ROI must be 8-bit and the size of the ground truth");
  }
  ConfusionCounts c;
  for (int y = 0; y < groundtruth.rows; ++y) {
    const unsigned char* p = prediction.ptr<unsigned char>(y);
    const unsigned char* g = groundtruth.ptr<unsigned char>(y);
    const unsigned char* r = roi.empty() ? nullptr : roi.ptr<unsigned char>(y);
    for (int x = 0; x < groundtruth.cols; ++x) {
      if (r && r[x] == 0) continue;
      if (g[x] == kGtIgnore) continue;
      const bool truth = g[x] == kGtForeground;
      const bool pred = p[x] != 0;
      if (truth) {
        pred ? ++c.tp : ++c.fn;
      } else {
        pred ? ++c.fp : ++c.tn;
      }
    }
  }
  return c;
}

double IoU(const BoxPx& a, const BoxPx& b) {
  const double ix = std::max(0.0, std::min(a.x + a.w, b.x + b.w) - std::max(a.x, b.x));
  const double iy = std::max(0.0, std::min(a.y + a.h, b.y + b.h) - std::max(a.y, b.y));
  const double inter = ix * iy;
  const double uni =
      std::max(0.0, a.w) * std::max(0.0, a.h) + std::max(0.0, b.w) * std::max(0.0, b.h) - inter;
  return uni > 0.0 ? inter / uni : 0.0;
}

BoxMatch MatchBoxes(const std::vector<BoxPx>& predictions, const std::vector<BoxPx>& truths,
                    double min_iou) {
  std::vector<std::tuple<double, int, int>> candidates;
  for (int i = 0; i < static_cast<int>(predictions.size()); ++i) {
    for (int j = 0; j < static_cast<int>(truths.size()); ++j) {
      const double iou = IoU(predictions[i], truths[j]);
      if (iou >= min_iou && iou > 0.0) candidates.emplace_back(iou, i, j);
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const auto& a, const auto& b) {
    if (std::get<0>(a) != std::get<0>(b)) return std::get<0>(a) > std::get<0>(b);
    if (std::get<1>(a) != std::get<1>(b)) return std::get<1>(a) < std::get<1>(b);
    return std::get<2>(a) < std::get<2>(b);
  });
  std::vector<char> used_p(predictions.size(), 0), used_t(truths.size(), 0);
  BoxMatch m;
  for (const auto& [iou, i, j] : candidates) {
    if (used_p[i] || used_t[j]) continue;
    used_p[i] = used_t[j] = 1;
    m.pairs.emplace_back(i, j);
  }
  m.tp = static_cast<int>(m.pairs.size());
  m.fp = static_cast<int>(predictions.size()) - m.tp;
  m.fn = static_cast<int>(truths.size()) - m.tp;
  return m;
}

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double pos = std::clamp(q, 0.0, 1.0) * (values.size() - 1);
  const auto lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (pos - lo) * (values[hi] - values[lo]);
}

}  // namespace foeground::eval
