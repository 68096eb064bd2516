#include "foeground/estimators/scale_translation.h"

#include <stdexcept>
#include <string>

#include "foeground/estimators/statistics.h"

namespace foeground {

void ScaleTranslationOptions::Check() const {
  auto fail = [](const char* field, const char* what) {
    throw std::invalid_argument(std::string("ScaleTranslationOptions.") + field + " " + what);
  };
  if (min_points < 2) fail("min_points", "must be >= 2");
  if (rounds < 1) fail("rounds", "must be >= 1");
  if (!(trim_factor > 0.0)) fail("trim_factor", "must be > 0");
  if (!(trim_floor_px >= 0.0)) fail("trim_floor_px", "must be >= 0");
}

ScaleTranslationReport FitScaleTranslation(const std::vector<Eigen::Vector2d>& a,
                                           const std::vector<Eigen::Vector2d>& b,
                                           const ScaleTranslationOptions& options) {
  options.Check();
  if (a.size() != b.size()) {
    throw std::invalid_argument("FitScaleTranslation: a and b differ in size");
  }
  ScaleTranslationReport report;
  if (static_cast<int>(a.size()) < options.min_points) return report;
  std::vector<size_t> set(a.size());
  for (size_t i = 0; i < set.size(); ++i) set[i] = i;
  // Sized once for the whole set: the rounds only shrink it (no reallocation per round or per
  // kept point; the median works on a copy in `sorted`, which nth_element reorders).
  std::vector<double> residuals, sorted;
  std::vector<size_t> kept;
  residuals.reserve(a.size());
  sorted.reserve(a.size());
  kept.reserve(a.size());
  for (int round = 0; round < options.rounds; ++round) {
    Eigen::Vector2d ma = Eigen::Vector2d::Zero(), mb = Eigen::Vector2d::Zero();
    for (size_t i : set) {
      ma += a[i];
      mb += b[i];
    }
    ma /= static_cast<double>(set.size());
    mb /= static_cast<double>(set.size());
    // Minimises sum |s a + t - b|^2: t = mb - s ma, s = sum <a - ma, b - mb> / sum |a - ma|^2.
    double num = 0.0, den = 0.0;
    for (size_t i : set) {
      num += (a[i] - ma).dot(b[i] - mb);
      den += (a[i] - ma).squaredNorm();
    }
    report.scale = den > 1e-6 ? num / den : 1.0;
    report.translation = mb - report.scale * ma;
    residuals.resize(set.size());
    for (size_t k = 0; k < set.size(); ++k) {
      residuals[k] = (report.scale * a[set[k]] + report.translation - b[set[k]]).norm();
    }
    sorted.assign(residuals.begin(), residuals.end());
    report.median_residual_px = MedianInPlace(&sorted);
    const double limit = options.trim_factor * report.median_residual_px + options.trim_floor_px;
    kept.clear();
    for (size_t k = 0; k < set.size(); ++k) {
      if (residuals[k] <= limit) kept.push_back(set[k]);
    }
    if (static_cast<int>(kept.size()) < options.min_points) break;
    const bool converged = kept.size() == set.size();
    set.swap(kept);
    if (converged) break;
  }
  report.success = true;
  report.inliers = std::move(set);
  return report;
}

}  // namespace foeground
