#include "foeground/estimators/statistics.h"

#include <cmath>

#include <gtest/gtest.h>

namespace foeground {
namespace {

TEST(Statistics, PercentileInterpolatesLikeNumpy) {
  // numpy.percentile([1, 2, 3, 4], 90) = 3.7, median = 2.5.
  EXPECT_DOUBLE_EQ(Percentile({4, 1, 3, 2}, 90.0), 3.7);
  EXPECT_DOUBLE_EQ(Median({4, 1, 3, 2}), 2.5);
  EXPECT_DOUBLE_EQ(Median({5, 1, 3}), 3.0);
  EXPECT_DOUBLE_EQ(Percentile({5, 1, 3}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(Percentile({5, 1, 3}, 100.0), 5.0);
  EXPECT_DOUBLE_EQ(Percentile({7}, 90.0), 7.0);
}

TEST(Statistics, EmptyIsNaN) { EXPECT_TRUE(std::isnan(Median({}))); }

}  // namespace
}  // namespace foeground
