#include "foeground/estimators/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace foeground {

double PercentileInPlace(std::vector<double>* values, double p) {
  std::vector<double>& v = *values;
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  p = std::clamp(p, 0.0, 100.0);
  const double rank = p / 100.0 * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(rank));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  // nth_element, then the smallest of the rest: O(n) on average, no full sort. The two order
  // statistics do not depend on the input's order, so neither does the result.
  std::nth_element(v.begin(), v.begin() + lo, v.end());
  const double v_lo = v[lo];
  if (hi == lo) return v_lo;
  const double v_hi = *std::min_element(v.begin() + lo + 1, v.end());
  return v_lo + (rank - static_cast<double>(lo)) * (v_hi - v_lo);
}

double MedianInPlace(std::vector<double>* values) { return PercentileInPlace(values, 50.0); }

double Percentile(std::vector<double> values, double p) { return PercentileInPlace(&values, p); }

double Median(std::vector<double> values) { return PercentileInPlace(&values, 50.0); }

}  // namespace foeground
