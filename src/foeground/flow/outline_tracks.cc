#include "foeground/flow/outline_tracks.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

#include "foeground/core/neighbor_grid.h"

namespace foeground {
namespace {

// Median of *v (reordered), the mean of the two middle values for an even count; v not empty.
double MedianInPlace(std::vector<double>* v) {
  const size_t m = v->size() / 2;
  std::nth_element(v->begin(), v->begin() + m, v->end());
  const double upper = (*v)[m];
  if (v->size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(v->begin(), v->begin() + m));
}

}  // namespace

void OutlineTrackOptions::Check() const {
  auto fail = [](const char* field, const char* why) {
    throw std::invalid_argument(std::string("OutlineTrackOptions.") + field + " " + why);
  };
  if (patch_radius_px < 0) fail("patch_radius_px", "must be >= 0");
  if (num_neighbors < 1) fail("num_neighbors", "must be >= 1");
  if (!(ratio > 0.0)) fail("ratio", "must be > 0");
}

void FindOutlineTracks(const cv::Mat& prev_gray, const cv::Mat& gray,
                       const std::vector<FlowVector>& vectors,
                       const std::vector<size_t>& candidates, const std::vector<size_t>& background,
                       const OutlineTrackOptions& options, OutlineTrackScratch* scratch,
                       std::vector<bool>* outline) {
  options.Check();
  outline->assign(vectors.size(), false);
  if (options.patch_radius_px == 0 || candidates.empty()) return;
  if (prev_gray.type() != CV_8UC1 || gray.type() != CV_8UC1 || prev_gray.size() != gray.size() ||
      gray.empty()) {
    throw std::invalid_argument(
        "FindOutlineTracks: prev_gray and gray must be CV_8UC1 of one size");
  }
  const size_t k = static_cast<size_t>(options.num_neighbors);
  if (background.size() < k) return;
  OutlineTrackScratch& s = *scratch;
  s.background_points.clear();
  for (size_t j : background) s.background_points.push_back(vectors.at(j).p0);
  // Cells that hold about k background tracks each, so that the k nearest are found within a
  // ring or two of cells.
  const double area = static_cast<double>(gray.cols) * gray.rows;
  const double cell = std::max(8.0, std::sqrt(area * k / s.background_points.size()));
  const NeighborGrid grid(s.background_points, cell);
  const int side = 2 * options.patch_radius_px + 1;
  const cv::Size patch_size(side, side);
  for (size_t i : candidates) {
    const FlowVector& v = vectors.at(i);
    grid.Nearest(v.p0, k, &s.nearest);
    s.flow_x.clear();
    s.flow_y.clear();
    for (size_t m : s.nearest) {
      const FlowVector& b = vectors[background[m]];
      s.flow_x.push_back(b.p1.x() - b.p0.x());
      s.flow_y.push_back(b.p1.y() - b.p0.y());
    }
    const cv::Point2f background_end(static_cast<float>(v.p0.x() + MedianInPlace(&s.flow_x)),
                                     static_cast<float>(v.p0.y() + MedianInPlace(&s.flow_y)));
    // Bilinear samples (the positions are sub-pixel), as floats so that the SADs are not
    // rounded.
    cv::getRectSubPix(prev_gray, patch_size,
                      cv::Point2f(static_cast<float>(v.p0.x()), static_cast<float>(v.p0.y())),
                      s.patch0, CV_32F);
    cv::getRectSubPix(gray, patch_size,
                      cv::Point2f(static_cast<float>(v.p1.x()), static_cast<float>(v.p1.y())),
                      s.patch_own, CV_32F);
    cv::getRectSubPix(gray, patch_size, background_end, s.patch_background, CV_32F);
    const double own = cv::norm(s.patch0, s.patch_own, cv::NORM_L1);
    const double bg = cv::norm(s.patch0, s.patch_background, cv::NORM_L1);
    (*outline)[i] = bg < options.ratio * own;
  }
}

}  // namespace foeground
