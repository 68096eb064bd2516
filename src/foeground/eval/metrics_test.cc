#include "foeground/eval/metrics.h"

#include <cmath>

#include <gtest/gtest.h>

namespace foeground::eval {
namespace {

cv::Mat FromRows(const std::vector<std::vector<int>>& rows) {
  cv::Mat m(static_cast<int>(rows.size()), static_cast<int>(rows[0].size()), CV_8U);
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x)
      m.at<unsigned char>(y, x) = static_cast<unsigned char>(rows[y][x]);
  }
  return m;
}

TEST(CountMaskPixels, CountsHandMadeMasksAndSkipsUnknownPixels) {
  const cv::Mat gt =
      FromRows({{0, 0, 255, 255, 170}, {0, 0, 255, 255, 170}, {0, 0, 0, 170, 0}, {0, 0, 0, 0, 0}});
  const cv::Mat pred = FromRows(
      {{255, 0, 255, 0, 255}, {0, 0, 255, 255, 255}, {0, 0, 0, 255, 255}, {0, 0, 0, 0, 0}});
  const ConfusionCounts c = CountMaskPixels(pred, gt);
  // Foreground: (0,2) (0,3) (1,2) (1,3): predicted at 3 of them.
  EXPECT_EQ(c.tp, 3);
  EXPECT_EQ(c.fn, 1);
  // Background (17 counted, 3 unknown skipped): predicted at (0,0) and (2,4).
  EXPECT_EQ(c.fp, 2);
  EXPECT_EQ(c.tn, 11);
  EXPECT_EQ(c.total(), 17);
  // ROI: the left two columns are outside.
  cv::Mat roi(gt.size(), CV_8U, cv::Scalar(255));
  roi.colRange(0, 2).setTo(0);
  const ConfusionCounts r = CountMaskPixels(pred, gt, roi);
  EXPECT_EQ(r.tp, 3);
  EXPECT_EQ(r.fp, 1);
  EXPECT_EQ(r.tn, 4);
  EXPECT_EQ(r.fn, 1);
  EXPECT_THROW(CountMaskPixels(pred, gt.colRange(0, 4).clone()), std::invalid_argument);
}

TEST(ComputeCdnetMetrics, MatchesTheDefinitions) {
  ConfusionCounts c;
  c.tp = 6;
  c.fp = 2;
  c.tn = 10;
  c.fn = 2;
  const CdnetMetrics m = ComputeCdnetMetrics(c);
  EXPECT_DOUBLE_EQ(m.recall, 0.75);
  EXPECT_DOUBLE_EQ(m.specificity, 10.0 / 12.0);
  EXPECT_DOUBLE_EQ(m.fpr, 2.0 / 12.0);
  EXPECT_DOUBLE_EQ(m.fnr, 0.25);
  EXPECT_DOUBLE_EQ(m.pwc, 20.0);
  EXPECT_DOUBLE_EQ(m.precision, 0.75);
  EXPECT_DOUBLE_EQ(m.f_measure, 0.75);
  // Unequal precision and recall: F is their harmonic mean.
  c.fp = 6;
  const CdnetMetrics u = ComputeCdnetMetrics(c);
  EXPECT_DOUBLE_EQ(u.precision, 0.5);
  EXPECT_DOUBLE_EQ(u.f_measure, 2 * 0.5 * 0.75 / 1.25);
}

TEST(ComputeCdnetMetrics, UndefinedRatiosAreNaN) {
  ConfusionCounts c;
  c.tn = 100;
  const CdnetMetrics m = ComputeCdnetMetrics(c);
  EXPECT_TRUE(std::isnan(m.recall));
  EXPECT_TRUE(std::isnan(m.precision));
  EXPECT_TRUE(std::isnan(m.f_measure));
  EXPECT_DOUBLE_EQ(m.specificity, 1.0);
  EXPECT_DOUBLE_EQ(m.pwc, 0.0);
  // Positives exist but none predicted: recall 0, precision undefined.
  c.fn = 5;
  const CdnetMetrics n = ComputeCdnetMetrics(c);
  EXPECT_DOUBLE_EQ(n.recall, 0.0);
  EXPECT_TRUE(std::isnan(n.precision));
}

TEST(IoU, HandMadeBoxes) {
  EXPECT_DOUBLE_EQ(IoU({0, 0, 10, 10}, {0, 0, 10, 10}), 1.0);
  EXPECT_DOUBLE_EQ(IoU({0, 0, 10, 10}, {5, 0, 10, 10}), 50.0 / 150.0);
  EXPECT_DOUBLE_EQ(IoU({0, 0, 10, 10}, {2, 2, 6, 6}), 36.0 / 100.0);
  EXPECT_DOUBLE_EQ(IoU({0, 0, 10, 10}, {10, 0, 10, 10}), 0.0);  // touching
  EXPECT_DOUBLE_EQ(IoU({0, 0, 0, 0}, {0, 0, 0, 0}), 0.0);
}

TEST(MatchBoxes, GreedyOneToOneByFallingIoU) {
  // Prediction 0 overlaps truth 1 best (IoU 0.96) and truth 0 less (0.85); prediction 1 is
  // truth 1 exactly. Matching in prediction order would give 0-1 and leave 1 unmatched;
  // greedy by IoU takes 1-1 first, then 0-0. Prediction 2 matches nothing.
  const std::vector<BoxPx> truths = {{0, 0, 10, 10}, {1, 0, 10, 10}};
  const std::vector<BoxPx> preds = {{0.8, 0, 10, 10}, {1, 0, 10, 10}, {50, 50, 5, 5}};
  const BoxMatch m = MatchBoxes(preds, truths, 0.5);
  ASSERT_EQ(m.pairs.size(), 2u);
  EXPECT_EQ(m.pairs[0], std::make_pair(1, 1));
  EXPECT_EQ(m.pairs[1], std::make_pair(0, 0));
  EXPECT_EQ(m.tp, 2);
  EXPECT_EQ(m.fp, 1);
  EXPECT_EQ(m.fn, 0);
  // One truth, two candidates: only one may match.
  const BoxMatch one = MatchBoxes({{0, 0, 10, 10}, {0, 0, 10, 9}}, {{0, 0, 10, 10}}, 0.5);
  EXPECT_EQ(one.tp, 1);
  EXPECT_EQ(one.fp, 1);
  EXPECT_EQ(one.pairs[0], std::make_pair(0, 0));
  // Below the threshold: no match.
  const BoxMatch none = MatchBoxes({{5, 0, 10, 10}}, {{0, 0, 10, 10}}, 0.5);
  EXPECT_EQ(none.tp, 0);
  EXPECT_EQ(none.fp, 1);
  EXPECT_EQ(none.fn, 1);
}

TEST(Quantile, InterpolatesOrderStatistics) {
  EXPECT_DOUBLE_EQ(Quantile({3, 1, 2}, 0.5), 2.0);
  EXPECT_DOUBLE_EQ(Quantile({1, 2, 3, 4}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(Quantile({0, 10}, 0.9), 9.0);
  EXPECT_TRUE(std::isnan(Quantile({}, 0.5)));
}

}  // namespace
}  // namespace foeground::eval
