#pragma once

#include <vector>

namespace foeground {

// p-th percentile (p in [0, 100]) with linear interpolation between order statistics (the
// definition of numpy's default and of MATLAB's prctile for large n). Takes a copy because it
// partially sorts. Empty input returns NaN: callers check emptiness first.
double Percentile(std::vector<double> values, double p);

// Median = 50th percentile.
double Median(std::vector<double> values);

// The same values without the copy, for buffers the caller reuses: *values is reordered (a
// permutation of what it held). Empty input returns NaN.
double PercentileInPlace(std::vector<double>* values, double p);
double MedianInPlace(std::vector<double>* values);

}  // namespace foeground
