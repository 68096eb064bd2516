#pragma once

#include <Eigen/Core>
#include <vector>

namespace foeground {

// The image motion of a rigid object that moves mostly along the line of sight, between two
// frames: a uniform scale and a translation, b = s a + t (a similarity without rotation; the
// scale is 1 + the object's expansion rate). Fitted by least squares (closed form: s from the
// centred coordinates, t from the centroids), then trimmed of the pairs whose residual exceeds
// trim_factor x the median residual + trim_floor_px, and refitted, until the trim keeps every
// pair it was given or after `rounds` fits.
struct ScaleTranslationOptions {
  // Fewer pairs than this (also after a trim) are too few to fit; >= 2.
  int min_points = 3;
  // Rounds of fit-and-trim, at most; >= 1.
  int rounds = 5;
  // A pair is kept when its residual is at most trim_factor x the median residual +
  // trim_floor_px (pixels; > 0 and >= 0). The first fit is plain least squares, so this removes a
  // minority of mismatches (one pair in six, in the test), not a third all off the same way.
  double trim_factor = 3.0;
  double trim_floor_px = 1.0;

  void Check() const;  // throws std::invalid_argument naming the field
};

struct ScaleTranslationReport {
  bool success = false;  // false with fewer than min_points pairs
  double scale = 1.0;
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();
  // Indices (into the input) of the pairs the last round kept: those the last fit passes
  // within the trim, or, when that trim would leave fewer than min_points, those it was
  // fitted to.
  std::vector<size_t> inliers;
  double median_residual_px = 0.0;  // of the last fit over the pairs it was fitted to
};

// Fits b[i] ~ s a[i] + t as above. Pairs whose a's all coincide fix no scale: s = 1 and t is
// the mean displacement. Throws std::invalid_argument when a and b differ in size.
ScaleTranslationReport FitScaleTranslation(const std::vector<Eigen::Vector2d>& a,
                                           const std::vector<Eigen::Vector2d>& b,
                                           const ScaleTranslationOptions& options = {});

}  // namespace foeground
