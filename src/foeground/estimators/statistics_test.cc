#include "foeground/estimators/statistics.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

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

TEST(Statistics, EmptyIsNaN) {
  EXPECT_TRUE(std::isnan(Median({})));
  std::vector<double> empty;
  EXPECT_TRUE(std::isnan(MedianInPlace(&empty)));
}

// In place: the same value, bit for bit, as on a copy, whatever the order; the buffer keeps
// its values (permuted) and its memory.
TEST(Statistics, InPlaceEqualsCopyAndPermutes) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (int n : {1, 2, 3, 10, 101}) {
    std::vector<double> v(n);
    for (double& x : v) x = u(rng);
    if (n > 3) v[1] = v[2];  // a tie
    for (double p : {0.0, 10.0, 50.0, 90.0, 100.0}) {
      std::vector<double> w = v;
      const double* data = w.data();
      EXPECT_EQ(PercentileInPlace(&w, p), Percentile(v, p)) << n << " " << p;
      EXPECT_EQ(w.data(), data);
      std::vector<double> a = v, b = w;
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      EXPECT_EQ(a, b);
    }
    std::vector<double> w = v;
    EXPECT_EQ(MedianInPlace(&w), Median(v));
  }
}

}  // namespace
}  // namespace foeground
