#include "foeground/flow/feature_tracker.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>

#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "foeground/core/stopwatch.h"
#include "foeground/flow/pyramidal_lk.h"

namespace foeground {

namespace {
// The gradient structure tensor G = sum [gx^2 gx gy; gx gy gy^2] over the (2r+1)^2 window
// around p (clipped to the image), from the pyramid's Scharr derivative image (CV_16SC2, level
// 0 of a pyramid built with derivatives), as the window's aperture (FlowVector::aperture:
// lambda_max G^-1, eigenvalue ratio capped at kMaxApertureRatio) and its corner ratio
// (lambda_min / lambda_max: 1 = isotropic corner, 0 = a straight edge, along which the flow is
// not measured).
constexpr double kMaxApertureRatio = 1e4;

struct WindowShape {
  double corner_ratio = 0.0;
  Eigen::Matrix2d aperture = Eigen::Matrix2d::Identity();
};

WindowShape ShapeOfWindow(const cv::Mat& deriv, const cv::Point2f& p, int r) {
  const int cx = cvRound(p.x), cy = cvRound(p.y);
  const int x0 = std::max(0, cx - r), x1 = std::min(deriv.cols - 1, cx + r);
  const int y0 = std::max(0, cy - r), y1 = std::min(deriv.rows - 1, cy + r);
  // Integer sums: the derivatives are 16-bit (Scharr on 8-bit images, |g| <= 16 x 255), so the
  // products fit 32 bits and the window's sums 64, exactly, as the double sums they replace were
  // (below 2^53), and integer additions may be reordered, so the loop vectorises.
  std::int64_t ia = 0, ib = 0, ic = 0;
  for (int y = y0; y <= y1; ++y) {
    const short* d = deriv.ptr<short>(y);
    for (int x = x0; x <= x1; ++x) {
      const int gx = d[2 * x], gy = d[2 * x + 1];
      ia += gx * gx;
      ib += gx * gy;
      ic += gy * gy;
    }
  }
  const double a = static_cast<double>(ia), b = static_cast<double>(ib),
               c = static_cast<double>(ic);
  WindowShape shape;
  const double tr = a + c;
  if (!(tr > 0.0)) {
    // No gradient at all: nothing is measured in any direction.
    shape.aperture *= kMaxApertureRatio;
    return shape;
  }
  const double disc = std::sqrt(std::max(0.0, 0.25 * (a - c) * (a - c) + b * b));
  const double l1 = 0.5 * tr + disc, l2 = 0.5 * tr - disc;
  shape.corner_ratio = l2 / l1;
  // Unit eigenvector of the smaller eigenvalue (the edge's direction): of the two candidate
  // forms, the one that is not degenerate.
  const Eigen::Vector2d u(b, l2 - a), v(l2 - c, b);
  const Eigen::Vector2d w = u.squaredNorm() >= v.squaredNorm() ? u : v;
  if (w.squaredNorm() > 0.0) {
    const Eigen::Vector2d e = w.normalized();
    const double ratio = l2 > l1 / kMaxApertureRatio ? l1 / l2 : kMaxApertureRatio;
    // Element by element: ((r - 1) e) e' would round its two off-diagonal terms differently.
    const double k = ratio - 1.0;
    const double off = k * e.x() * e.y();
    shape.aperture << 1.0 + k * e.x() * e.x(), off, off, 1.0 + k * e.y() * e.y();
  }
  return shape;
}
}  // namespace

void FeatureTrackerOptions::Check() const {
  auto fail = [](const char* field, const char* why) {
    throw std::invalid_argument(std::string("FeatureTrackerOptions.") + field + " " + why);
  };
  if (max_features < 1) fail("max_features", "must be >= 1");
  if (grid_cols < 1) fail("grid_cols", "must be >= 1");
  if (grid_rows < 1) fail("grid_rows", "must be >= 1");
  if (barren_retry_frames < 1) fail("barren_retry_frames", "must be >= 1");
  if (!(max_cell_factor == 0.0 || max_cell_factor >= 1.0)) {
    fail("max_cell_factor", "must be 0 (off) or >= 1");
  }
  if (!(redetect_fraction > 0.0 && redetect_fraction <= 1.0)) {
    fail("redetect_fraction", "must be in (0, 1]");
  }
  if (!(quality_level > 0.0 && quality_level < 1.0)) fail("quality_level", "must be in (0, 1)");
  if (!(min_distance_px > 0.0)) fail("min_distance_px", "must be > 0");
  if (block_size < 3 || block_size % 2 == 0) fail("block_size", "must be odd and >= 3");
  if (!(min_eigenvalue >= 0.0)) fail("min_eigenvalue", "must be >= 0");
  if (fast_threshold < 1) fail("fast_threshold", "must be >= 1");
  if (lk_window_px != 0 && (lk_window_px < 5 || lk_window_px % 2 == 0)) {
    fail("lk_window_px", "must be 0 or odd and >= 5");
  }
  if (lk_levels < 0) fail("lk_levels", "must be >= 0");
  if (lk_max_iterations < 1) fail("lk_max_iterations", "must be >= 1");
  if (!(lk_epsilon > 0.0)) fail("lk_epsilon", "must be > 0");
  if (!(max_forward_backward_px >= 0.0)) fail("max_forward_backward_px", "must be >= 0");
  if (backward_lk_levels < -1 || backward_lk_levels > lk_levels) {
    fail("backward_lk_levels", "must be -1 (lk_levels) or in [0, lk_levels]");
  }
  if (!(max_patch_error > 0.0)) fail("max_patch_error", "must be > 0");
  if (border_px < 0) fail("border_px", "must be >= 0");
  if (!(min_corner_ratio >= 0.0 && min_corner_ratio <= 1.0)) {
    fail("min_corner_ratio", "must be in [0, 1]");
  }
  if (priority_max_features < 0) fail("priority_max_features", "must be >= 0");
  if (!(priority_min_distance_px > 0.0)) fail("priority_min_distance_px", "must be > 0");
  if (!(priority_max_area_fraction >= 0.0 && priority_max_area_fraction <= 1.0)) {
    fail("priority_max_area_fraction", "must be in [0, 1]");
  }
  if (max_tracking_pixels < 0) fail("max_tracking_pixels", "must be >= 0");
}

namespace {

// The size a frame is tracked at: the input's while it has at most max_pixels pixels (or
// max_pixels is 0), else the largest size of (about) the same aspect ratio that has at most
// max_pixels, e.g. 1280x720 and 1920x1080 at 960x540 for 960 x 540.
cv::Size TrackingSize(cv::Size input, int max_pixels) {
  const double pixels = static_cast<double>(input.width) * input.height;
  if (max_pixels <= 0 || pixels <= max_pixels) return input;
  const double scale = std::sqrt(max_pixels / pixels);
  cv::Size size(std::max(1, static_cast<int>(std::floor(input.width * scale + 1e-9))),
                std::max(1, static_cast<int>(std::floor(input.height * scale + 1e-9))));
  return size;
}

}  // namespace

FeatureTracker::FeatureTracker(const FeatureTrackerOptions& options, cv::Mat ignore_mask)
    : options_(options), ignore_mask_(std::move(ignore_mask)) {
  options_.Check();
  if (options_.lk_window_px == 0) options_.lk_window_px = kDefaultLkWindowPx;
  if (options_.backward_lk_levels < 0) options_.backward_lk_levels = options_.lk_levels;
  if (options_.max_forward_backward_px == 0.0) {
    options_.max_forward_backward_px = kDefaultMaxForwardBackwardPx;
  }
  if (!ignore_mask_.empty() && ignore_mask_.type() != CV_8UC1) {
    throw std::invalid_argument("ignore mask must be an 8-bit single-channel image");
  }
}

void FeatureTracker::Reset() {
  DiscardTrack();
  replenish_image_ = cv::Mat();
  next_pyramid_.clear();
  pyramid_.clear();
  points_.clear();
  ids_.clear();
  velocities_.clear();
  vectors_.clear();
  priority_.clear();
  detections_ = 0;
  cell_retry_at_.clear();
  input_size_ = cv::Size();
  size_ = cv::Size();
}

const std::vector<FlowVector>& FeatureTracker::Track(const cv::Mat& gray) {
  BeginTrack(gray);
  return FinishTrack();
}

void FeatureTracker::BeginTrack(const cv::Mat& gray) {
  if (!replenish_image_.empty()) {
    throw std::logic_error("FeatureTracker::BeginTrack before Replenish of the ended frame");
  }
  if (gray.empty() || gray.type() != CV_8UC1) {
    throw std::invalid_argument("FeatureTracker::Track needs a non-empty 8-bit grayscale frame");
  }
  if (!ignore_mask_.empty() && ignore_mask_.size() != gray.size()) {
    throw std::invalid_argument("ignore mask is " + std::to_string(ignore_mask_.cols) + "x" +
                                std::to_string(ignore_mask_.rows) + " but the frame is " +
                                std::to_string(gray.cols) + "x" + std::to_string(gray.rows));
  }
  DiscardTrack();
  begun_ = true;
  pending_timings_ = FeatureTrackerTimings();
  pending_gray_ = gray;
  // Another size restarts tracking, which forgets the live tracks: left to FinishTrack, so that
  // a begun frame that is discarded leaves the tracker as it was.
  if (gray.size() != input_size_) {
    pending_restart_ = true;
    return;
  }
  Stopwatch watch;
  BuildPendingPyramid();
  pending_timings_.pyramid_ms = watch.LapMs();
  if (!points_.empty() && !pyramid_.empty()) ForwardBackward();
  pending_timings_.lk_ms = watch.LapMs();
}

void FeatureTracker::DiscardTrack() {
  begun_ = false;
  pending_restart_ = false;
  pending_lk_ = false;
  pending_gray_ = cv::Mat();
  pending_image_ = cv::Mat();
}

void FeatureTracker::BuildPendingPyramid() {
  if (size_ != input_size_) {
    cv::resize(pending_gray_, small_, size_, 0, 0, cv::INTER_AREA);
    pending_image_ = small_;
  } else {
    pending_image_ = pending_gray_;
  }
  const cv::Size window(options_.lk_window_px, options_.lk_window_px);
  cv::buildOpticalFlowPyramid(pending_image_, next_pyramid_, window, options_.lk_levels, true);
}

void FeatureTracker::ForwardBackward() {
  const cv::Size window(options_.lk_window_px, options_.lk_window_px);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                  options_.lk_max_iterations, options_.lk_epsilon);
  // Constant-velocity prediction as the starting point: near-road flow on a vehicle reaches
  // tens of pixels, where LK started from zero can lock onto a wrong, repetitive-texture match
  // that the forward-backward check cannot tell from a right one.
  forward_.resize(points_.size());
  for (size_t i = 0; i < points_.size(); ++i) forward_[i] = points_[i] + velocities_[i];
  // cv::calcOpticalFlowPyrLK's results, bit for bit, in about half its time (flow/pyramidal_lk.h).
  TrackPyramidalLK(pyramid_, next_pyramid_, points_, &forward_, &status_fw_, &err_fw_, window,
                   options_.lk_levels, criteria);
  // Every check but forward-backward and the corner ratio depends on the forward pass alone:
  // run the backward pass only on the tracks that pass them. LK treats every point on its own,
  // so the backward result of a track is the same whichever others are tracked with it.
  const float b = static_cast<float>(options_.border_px);
  const float max_err = static_cast<float>(options_.max_patch_error);
  candidates_.clear();
  backward_from_.clear();
  backward_.clear();
  for (size_t i = 0; i < points_.size(); ++i) {
    const cv::Point2f& q = forward_[i];
    if (!status_fw_[i]) continue;
    if (!(err_fw_[i] <= max_err)) continue;
    if (!(q.x >= b && q.y >= b && q.x < size_.width - b && q.y < size_.height - b)) continue;
    if (!track_ignore_.empty() &&
        track_ignore_.at<unsigned char>(cvRound(q.y), cvRound(q.x)) != 0) {
      continue;
    }
    candidates_.push_back(static_cast<int>(i));
    backward_from_.push_back(q);
    // The backward pass starts where the point was: its own estimate of where that is.
    backward_.push_back(points_[i]);
  }
  if (!candidates_.empty()) {
    // No error output: OpenCV then skips the patch-error pass, which only the forward
    // direction needs.
    TrackPyramidalLK(next_pyramid_, pyramid_, backward_from_, &backward_, &status_bw_, nullptr,
                     window, options_.backward_lk_levels, criteria);
  }
  pending_lk_ = true;
}

const std::vector<FlowVector>& FeatureTracker::FinishTrack() {
  EndTrack();
  Replenish();
  return vectors_;
}

const std::vector<FlowVector>& FeatureTracker::EndTrack() {
  if (!begun_) throw std::logic_error("FeatureTracker::FinishTrack (EndTrack) without BeginTrack");
  timings_ = pending_timings_;
  Stopwatch watch;
  if (pending_restart_) {
    const cv::Mat gray = pending_gray_;
    Reset();
    pending_gray_ = gray;
    input_size_ = gray.size();
    size_ = TrackingSize(input_size_, options_.max_tracking_pixels);
    scale_x_ = static_cast<double>(input_size_.width) / size_.width;
    scale_y_ = static_cast<double>(input_size_.height) / size_.height;
    track_ignore_ = ignore_mask_;
    if (size_ != input_size_ && !ignore_mask_.empty()) {
      cv::resize(ignore_mask_ != 0, track_ignore_, size_, 0, 0, cv::INTER_AREA);
      track_ignore_ = track_ignore_ != 0;
    }
    BuildPendingPyramid();
    timings_.pyramid_ms = watch.LapMs();
  }
  vectors_.clear();
  // The new frame's pyramid becomes the "previous" one of the next pair; the old buffers are
  // rebuilt in place by the next BeginTrack.
  std::swap(pyramid_, next_pyramid_);
  if (pending_lk_) {
    const cv::Size window(options_.lk_window_px, options_.lk_window_px);
    const float max_fb2 =
        static_cast<float>(options_.max_forward_backward_px * options_.max_forward_backward_px);
    size_t kept = 0;
    for (size_t k = 0; k < candidates_.size(); ++k) {
      const size_t i = static_cast<size_t>(candidates_[k]);
      if (!status_bw_[k]) continue;
      const cv::Point2f fb = backward_[k] - points_[i];
      if (!(fb.dot(fb) <= max_fb2)) continue;  // also rejects NaN
      const cv::Point2f& q = forward_[i];
      // An edge-like window measures only the flow across the edge; along it LK slides, and
      // the slid track reads as off-radial or slower than the road.
      const WindowShape shape = ShapeOfWindow(pyramid_[1], q, window.width / 2);
      if (options_.min_corner_ratio > 0.0 && shape.corner_ratio < options_.min_corner_ratio) {
        continue;
      }
      FlowVector v;
      v.track_id = ids_[i];
      v.p0 = ToInputPixels(points_[i]);
      v.p1 = ToInputPixels(q);
      // A direction, not a length: the same in the input's pixels when tracking on a copy
      // downscaled by the same factor in x and y (to within the rounding of the size).
      v.aperture = shape.aperture;
      vectors_.push_back(v);
      // kept <= i: compacting in place never overwrites a track still to be read.
      velocities_[kept] = q - points_[i];
      points_[kept] = q;
      ids_[kept] = ids_[i];
      ++kept;
    }
    points_.resize(kept);
    ids_.resize(kept);
    velocities_.resize(kept);
  }
  timings_.lk_ms += watch.LapMs();
  replenish_image_ = pending_image_;
  DiscardTrack();
  return vectors_;
}

void FeatureTracker::Replenish() {
  if (replenish_image_.empty()) return;
  Stopwatch watch;
  // Cleared first: a detection that throws leaves no frame pending, and Reset() recovers.
  const cv::Mat image = std::move(replenish_image_);
  replenish_image_ = cv::Mat();
  Detect(image);
  timings_.detect_ms = watch.ElapsedMs();
}

Eigen::Vector2d FeatureTracker::ToInputPixels(const cv::Point2f& p) const {
  if (size_ == input_size_) return {p.x, p.y};
  return {(p.x + 0.5) * scale_x_ - 0.5, (p.y + 0.5) * scale_y_ - 0.5};
}

void FeatureTracker::Detect(const cv::Mat& gray) {
  const int cols = options_.grid_cols, rows = options_.grid_rows;
  const int share = std::max(1, options_.max_features / (cols * rows));
  const int min_live = std::max(1, static_cast<int>(std::ceil(options_.redetect_fraction * share)));
  const int cell_w = (size_.width + cols - 1) / cols;
  const int cell_h = (size_.height + rows - 1) / rows;

  CountAndCapCells(share, cell_w, cell_h);
  const size_t num_old = points_.size();
  seeded_.clear();
  // Priority regions first, so that the grid's wider spacing is kept around what they add.
  // Their features do not count toward the cells' shares: the background around an object
  // keeps its usual coverage (the road scale and the ego-motion rest on it).
  DetectPriority(gray);
  priority_.clear();
  // The cells to top up, in raster order.
  cell_jobs_.clear();
  const std::int64_t detection = detections_++;
  if (cell_retry_at_.size() != cell_count_.size()) cell_retry_at_.assign(cell_count_.size(), 0);
  for (int cy = 0; cy < rows; ++cy) {
    for (int cx = 0; cx < cols; ++cx) {
      const int have = cell_count_[cy * cols + cx];
      if (have >= min_live || detection < cell_retry_at_[cy * cols + cx]) continue;
      const cv::Rect cell = cv::Rect(cx * cell_w, cy * cell_h, cell_w, cell_h) &
                            cv::Rect(0, 0, size_.width, size_.height);
      if (cell.width < 3 || cell.height < 3) continue;
      cell_jobs_.push_back({cell, share - have, cy * cols + cx});
    }
  }
  if (cell_jobs_.empty()) {
    SeedVelocities(num_old, num_old, cell_w, cell_h);
    return;
  }

  // Occupancy: where a new feature may go (not near a live track, not ignored, not at the border).
  ResetOccupancy(static_cast<int>(std::ceil(options_.min_distance_px)));

  // A cell's corners depend only on the image and the occupancy inside the cell (FAST's picks
  // mark the occupancy only there), so the cells are searched in parallel, each worker with its
  // own scratch, and their corners appended in raster order afterwards: the same features with
  // the same ids as one cell after the other.
  const int num_jobs = static_cast<int>(cell_jobs_.size());
  const int stripes = std::clamp(cv::getNumThreads(), 1, num_jobs);
  if (static_cast<int>(detect_scratch_.size()) < stripes) detect_scratch_.resize(stripes);
  if (static_cast<int>(cell_corners_.size()) < num_jobs) cell_corners_.resize(num_jobs);
  // With as many stripes as range elements, OpenCV hands each stripe index to exactly one call.
  cv::parallel_for_(
      cv::Range(0, stripes),
      [&](const cv::Range& range) {
        for (int s = range.start; s < range.end; ++s) {
          for (int k = s; k < num_jobs; k += stripes) {
            DetectCell(gray, cell_jobs_[k].rect, cell_jobs_[k].want, options_.min_distance_px,
                       &detect_scratch_[s], &cell_corners_[k]);
          }
        }
      },
      stripes);
  for (int k = 0; k < num_jobs; ++k) {
    const cv::Rect& cell = cell_jobs_[k].rect;
    for (const cv::Point2f& c : cell_corners_[k]) AddFeature(c + cv::Point2f(cell.tl()));
    if (cell_corners_[k].empty()) {
      cell_retry_at_[cell_jobs_[k].cell] = detection + options_.barren_retry_frames;
    }
  }
  SeedVelocities(num_old, num_old, cell_w, cell_h);
}

int FeatureTracker::CellIndex(const cv::Point2f& p, int cell_w, int cell_h) const {
  const int cols = options_.grid_cols, rows = options_.grid_rows;
  return std::clamp(static_cast<int>(p.y) / cell_h, 0, rows - 1) * cols +
         std::clamp(static_cast<int>(p.x) / cell_w, 0, cols - 1);
}

void FeatureTracker::CountAndCapCells(int share, int cell_w, int cell_h) {
  const size_t cells = static_cast<size_t>(options_.grid_cols) * options_.grid_rows;
  cell_count_.assign(cells, 0);
  const bool capping = options_.max_cell_factor > 0.0;
  if (capping) {
    // The priority regions in tracked pixels: the tracks inside are an object's, kept whatever
    // their cell holds.
    cap_regions_.clear();
    for (const PriorityRegion& region : priority_) {
      cap_regions_.push_back(ToTrackedPixels(region.box));
    }
    cell_members_.resize(cells);
    for (std::vector<int>& members : cell_members_) members.clear();  // keeps their buffers
  }
  // Per cell, its live tracks, and those that may be dropped.
  for (size_t i = 0; i < points_.size(); ++i) {
    const cv::Point2f& p = points_[i];
    const int c = CellIndex(p, cell_w, cell_h);
    ++cell_count_[c];
    if (capping && std::none_of(cap_regions_.begin(), cap_regions_.end(),
                                [&](const cv::Rect& r) { return r.contains(p); })) {
      cell_members_[c].push_back(static_cast<int>(i));
    }
  }
  if (!capping) return;
  // The youngest go first: ids grow with a track's birth, and the oldest tracks carry the most
  // frames of evidence.
  const int cap = static_cast<int>(std::floor(options_.max_cell_factor * share));
  drop_.assign(points_.size(), 0);
  bool any = false;
  for (size_t c = 0; c < cells; ++c) {
    if (cell_count_[c] <= cap) continue;
    std::vector<int>& members = cell_members_[c];
    std::sort(members.begin(), members.end(), [&](int a, int b) { return ids_[a] > ids_[b]; });
    for (size_t k = 0; k < members.size() && cell_count_[c] > cap; ++k) {
      drop_[members[k]] = 1;
      --cell_count_[c];
      any = true;
    }
  }
  if (!any) return;
  size_t kept = 0;
  for (size_t i = 0; i < points_.size(); ++i) {
    if (drop_[i]) continue;
    points_[kept] = points_[i];
    ids_[kept] = ids_[i];
    velocities_[kept] = velocities_[i];
    ++kept;
  }
  points_.resize(kept);
  ids_.resize(kept);
  velocities_.resize(kept);
}

void FeatureTracker::ResetOccupancy(int radius) {
  occupancy_.create(size_, CV_8UC1);
  occupancy_.setTo(0);
  const int b = options_.border_px;
  if (size_.width > 2 * b && size_.height > 2 * b) {
    occupancy_(cv::Rect(b, b, size_.width - 2 * b, size_.height - 2 * b)).setTo(255);
  }
  if (!track_ignore_.empty()) occupancy_.setTo(0, track_ignore_);
  for (const cv::Point2f& p : points_) cv::circle(occupancy_, p, radius, 0, -1);
}

void FeatureTracker::AddFeature(const cv::Point2f& p) {
  points_.push_back(p);
  ids_.push_back(next_id_++);
  velocities_.emplace_back(0.0f, 0.0f);
  seeded_.push_back(0);
}

cv::Rect FeatureTracker::ToTrackedPixels(const cv::Rect& box) const {
  return cv::Rect(cvFloor(box.x / scale_x_), cvFloor(box.y / scale_y_),
                  cvCeil(box.width / scale_x_), cvCeil(box.height / scale_y_));
}

size_t FeatureTracker::DetectPriority(const cv::Mat& gray) {
  if (priority_.empty() || options_.priority_max_features <= 0) return 0;
  const size_t before = points_.size();
  const cv::Rect frame(0, 0, size_.width, size_.height);
  const double max_area = options_.priority_max_area_fraction * size_.area();
  const int r = static_cast<int>(std::ceil(options_.priority_min_distance_px));
  ResetOccupancy(r);
  if (detect_scratch_.empty()) detect_scratch_.resize(1);
  for (const PriorityRegion& region : priority_) {
    // Regions come in input pixels; tracking may run on a smaller image.
    const cv::Rect roi = ToTrackedPixels(region.box) & frame;
    if (roi.width < 3 || roi.height < 3 || roi.area() > max_area) continue;
    int have = 0;
    for (size_t i = 0; i < points_.size(); ++i) have += roi.contains(points_[i]);
    const int want = options_.priority_max_features - have;
    if (want <= 0) continue;
    DetectCell(gray, roi, want, options_.priority_min_distance_px, &detect_scratch_[0],
               &priority_corners_);
    for (const cv::Point2f& c : priority_corners_) {
      const cv::Point2f p = c + cv::Point2f(roi.tl());
      AddFeature(p);
      if (region.has_velocity) {
        velocities_.back() = cv::Point2f(static_cast<float>(region.velocity.x / scale_x_),
                                         static_cast<float>(region.velocity.y / scale_y_));
        seeded_.back() = 1;
      }
      // Overlapping regions: keep the spacing across them too.
      cv::circle(occupancy_, p, r, 0, -1);
    }
  }
  return points_.size() - before;
}

void FeatureTracker::DetectCell(const cv::Mat& gray, const cv::Rect& cell, int want,
                                double min_distance, DetectScratch* scratch,
                                std::vector<cv::Point2f>* corners) {
  // A header on occupancy_: FAST marks its picks there, inside this cell only.
  cv::Mat mask = occupancy_(cell);
  corners->clear();
  if (options_.detector == FeatureTrackerOptions::Detector::kShiTomasi) {
    // The cell's own minimum-eigenvalue image, computed once and used both for the selection
    // (what goodFeaturesToTrack computed inside) and for the absolute floor (a second
    // cornerMinEigenVal before). Per cell, not once per frame: at a cell edge the box filter
    // reflects the gradient products at the cell, so a whole-frame image differs within
    // block_size / 2 of the edges and would pick other corners there. OpenCV's values, bit for
    // bit, without cv::cornerMinEigenVal's temporaries (3.6k allocations a frame).
    const cv::Mat eig = CornerMinEigenVal(gray, cell, options_.block_size, &scratch->min_eigen);
    SelectGoodFeatures(eig, mask, want, options_.quality_level, min_distance, &scratch->select,
                       corners);
    if (options_.min_eigenvalue > 0.0) {
      // The quality threshold is relative to the best corner of the cell: in a uniform cell
      // the "best" corner is noise. Enforce an absolute floor (after the selection, as
      // goodFeaturesToTrack + a floor did: a weak pick still blocks its neighbours).
      corners->erase(std::remove_if(corners->begin(), corners->end(),
                                    [&](const cv::Point2f& p) {
                                      return eig.at<float>(static_cast<int>(p.y),
                                                           static_cast<int>(p.x)) <
                                             options_.min_eigenvalue;
                                    }),
                     corners->end());
    }
    return;
  }
  std::vector<cv::KeyPoint>& keypoints = scratch->keypoints;
  keypoints.clear();
  cv::FAST(gray(cell), keypoints, options_.fast_threshold, true);
  std::sort(keypoints.begin(), keypoints.end(),
            [](const cv::KeyPoint& a, const cv::KeyPoint& c) { return a.response > c.response; });
  const int radius = static_cast<int>(std::ceil(min_distance));
  for (const cv::KeyPoint& k : keypoints) {
    if (static_cast<int>(corners->size()) >= want) break;
    const cv::Point ip(cvRound(k.pt.x), cvRound(k.pt.y));
    if (ip.x < 0 || ip.y < 0 || ip.x >= mask.cols || ip.y >= mask.rows) continue;
    if (!mask.at<unsigned char>(ip)) continue;
    corners->push_back(k.pt);
    cv::circle(mask, ip, radius, 0, -1);  // keep min_distance among FAST picks
  }
}

// A new feature has no velocity of its own; starting its first LK from zero fails where the flow
// is tens of pixels (the near road), and converges to a wrong, repetitive-texture match that
// passes the forward-backward check (measured on the synthetic scenarios: such tracks point
// backwards and read as movers). Its neighbours moved last frame: the component-wise median of
// the live tracks' velocities in its grid cell (or the 3x3 cells around it when the cell has
// fewer than three) is a far better start. Zero remains where no live track is near.
void FeatureTracker::SeedVelocities(size_t num_old, size_t first, int cell_w, int cell_h) {
  if (num_old == 0 || first >= points_.size()) return;
  const int cols = options_.grid_cols, rows = options_.grid_rows;
  cell_members_.resize(static_cast<size_t>(cols) * rows);
  for (std::vector<int>& members : cell_members_) members.clear();  // keeps their buffers
  auto cell_of = [&](const cv::Point2f& p) {
    const int c = CellIndex(p, cell_w, cell_h);
    return std::make_pair(c % cols, c / cols);
  };
  for (size_t i = 0; i < num_old; ++i) {
    cell_members_[CellIndex(points_[i], cell_w, cell_h)].push_back(static_cast<int>(i));
  }
  std::vector<float>& vx = seed_vx_;  // kept across frames
  std::vector<float>& vy = seed_vy_;
  auto median = [](std::vector<float>* v) {
    auto mid = v->begin() + v->size() / 2;
    std::nth_element(v->begin(), mid, v->end());
    return *mid;
  };
  for (size_t j = first; j < points_.size(); ++j) {
    if (seeded_[j - num_old]) continue;
    const auto [cx, cy] = cell_of(points_[j]);
    vx.clear();
    vy.clear();
    for (int ring = 0; ring <= 1 && vx.size() < 3; ++ring) {
      vx.clear();
      vy.clear();
      for (int y = std::max(0, cy - ring); y <= std::min(rows - 1, cy + ring); ++y) {
        for (int x = std::max(0, cx - ring); x <= std::min(cols - 1, cx + ring); ++x) {
          for (int i : cell_members_[y * cols + x]) {
            vx.push_back(velocities_[i].x);
            vy.push_back(velocities_[i].y);
          }
        }
      }
    }
    if (vx.size() >= 3) velocities_[j] = cv::Point2f(median(&vx), median(&vy));
  }
}

namespace {

// Clones for x86-64-v3 (AVX2, 2013 on) beside the baseline, for the two loops below that only
// compare (no arithmetic whose rounding could differ between clones): twice the lanes.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define FOEGROUND_AVX2_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define FOEGROUND_AVX2_CLONES
#endif

// MaskedMaximum: cv::minMaxLoc's masked float path is a scalar loop (2.3 % of paper mode's CPU).
// Here floats are compared as integers: with the magnitude bits of the negative ones flipped,
// the signed-integer order is the float order of finite values, and an integer max vectorises
// without -ffast-math. The one difference: -0 orders below +0 (for OpenCV they are equal and the
// first seen stays), which can only change the sign of a zero maximum; the quality threshold is
// then a zero of either sign, and compares alike.
inline std::int32_t OrderedKey(float v) {
  std::int32_t bits;
  std::memcpy(&bits, &v, sizeof(bits));
  return bits ^ ((bits >> 31) & 0x7fffffff);
}

// flag[x] = 1 where row[x] is above the threshold, masked in (m[x] != 0) and no smaller than
// any of its 8 neighbours, for x in [1, cols - 1). Branch-free, so that it vectorises.
FOEGROUND_AVX2_CLONES void FlagLocalMaxima(const float* __restrict__ above,
                                           const float* __restrict__ row,
                                           const float* __restrict__ below,
                                           const unsigned char* __restrict__ m, float threshold,
                                           int cols, unsigned char* __restrict__ flag) {
  for (int x = 1; x < cols - 1; ++x) {
    const float v = row[x];
    flag[x] = static_cast<unsigned char>((v > threshold) & (m[x] != 0) & (above[x - 1] <= v) &
                                         (above[x] <= v) & (above[x + 1] <= v) & (row[x - 1] <= v) &
                                         (row[x + 1] <= v) & (below[x - 1] <= v) & (below[x] <= v) &
                                         (below[x + 1] <= v));
  }
}

// The largest key of a row: all of it (m == nullptr) or where m is set, kNone if none.
FOEGROUND_AVX2_CLONES std::int32_t RowMaximumKey(const float* __restrict__ row,
                                                 const unsigned char* __restrict__ m, int cols,
                                                 std::int32_t none) {
  std::int32_t best = none;
  if (m == nullptr) {
    for (int x = 0; x < cols; ++x) best = std::max(best, OrderedKey(row[x]));
  } else {
    for (int x = 0; x < cols; ++x) {
      // Branch-free (the value is read whether it counts or not), so that it vectorises.
      const std::int32_t key = OrderedKey(row[x]);
      const std::int32_t counted = -static_cast<std::int32_t>(m[x] != 0);  // all ones or 0
      best = std::max(best, (key & counted) | (none & ~counted));
    }
  }
  return best;
}

}  // namespace

double MaskedMaximum(const cv::Mat& eig, const cv::Mat& mask) {
  CV_Assert(eig.type() == CV_32FC1 &&
            (mask.empty() || (mask.type() == CV_8UC1 && mask.size() == eig.size())));
  // No finite float has the smallest key (it is a NaN's): still the smallest at the end means no
  // pixel counted.
  constexpr std::int32_t kNone = std::numeric_limits<std::int32_t>::min();
  const int rows = eig.rows, cols = eig.cols;
  std::int32_t best = kNone;
  for (int y = 0; y < rows; ++y) {
    const unsigned char* m = mask.empty() ? nullptr : mask.ptr<unsigned char>(y);
    best = std::max(best, RowMaximumKey(eig.ptr<float>(y), m, cols, kNone));
  }
  if (best == kNone) return 0.0;
  const std::int32_t bits = best ^ ((best >> 31) & 0x7fffffff);  // OrderedKey is its own inverse
  float v;
  std::memcpy(&v, &bits, sizeof(v));
  return v;
}

void SelectGoodFeatures(const cv::Mat& eig, const cv::Mat& mask, int max_corners,
                        double quality_level, double min_distance, GoodFeaturesScratch* scratch,
                        std::vector<cv::Point2f>* corners) {
  CV_Assert(eig.type() == CV_32FC1 &&
            (mask.empty() || (mask.type() == CV_8UC1 && mask.size() == eig.size())));
  const double max_value = MaskedMaximum(eig, mask);
  // cv::threshold(THRESH_TOZERO) compares in float: values not above it count as 0.
  const float threshold = static_cast<float>(max_value * quality_level);
  std::vector<CornerCandidate>* candidates = &scratch->candidates;
  std::vector<unsigned char>* flags_row = &scratch->flags;
  std::vector<unsigned char>* ones_row = &scratch->ones;
  candidates->clear();
  if (threshold >= 0.0f) {
    // v == dilate(thresholded)(x, y) means no thresholded neighbour is larger; for v above a
    // non-negative threshold that is "no raw neighbour is larger" (a neighbour at or below the
    // threshold counts as 0 <= v). Flagged row by row (FlagLocalMaxima, vectorised), then the
    // (few) flagged pixels are collected. The sizes in locals: the flags are bytes, which may
    // alias anything, eig.cols included.
    const int rows = eig.rows, cols = eig.cols;
    flags_row->resize(cols);
    unsigned char* flag = flags_row->data();
    ones_row->assign(cols, 1);
    for (int y = 1; y < rows - 1; ++y) {
      const float* above = eig.ptr<float>(y - 1);
      const float* row = eig.ptr<float>(y);
      const float* below = eig.ptr<float>(y + 1);
      const unsigned char* m = mask.empty() ? ones_row->data() : mask.ptr<unsigned char>(y);
      FlagLocalMaxima(above, row, below, m, threshold, cols, flag);
      // Flagged pixels are few: skip eight clear flags at a time.
      for (int x = 1; x < cols - 1;) {
        if (x + 8 <= cols - 1) {
          std::uint64_t eight;
          std::memcpy(&eight, flag + x, sizeof(eight));
          if (eight == 0) {
            x += 8;
            continue;
          }
        }
        if (flag[x]) candidates->push_back({row[x], y * cols + x});
        ++x;
      }
    }
  } else {
    // A negative threshold (every masked value <= 0: rounding in a flat cell): OpenCV's
    // definition literally.
    auto thresholded = [threshold](float v) { return v > threshold ? v : 0.0f; };
    for (int y = 1; y < eig.rows - 1; ++y) {
      const unsigned char* m = mask.empty() ? nullptr : mask.ptr<unsigned char>(y);
      for (int x = 1; x < eig.cols - 1; ++x) {
        const float v = thresholded(eig.at<float>(y, x));
        if (v == 0.0f || (m && !m[x])) continue;
        bool is_max = true;
        for (int dy = -1; dy <= 1 && is_max; ++dy) {
          for (int dx = -1; dx <= 1 && is_max; ++dx) {
            is_max = thresholded(eig.at<float>(y + dy, x + dx)) <= v;
          }
        }
        if (is_max) candidates->push_back({v, y * eig.cols + x});
      }
    }
  }
  std::sort(candidates->begin(), candidates->end(),
            [](const CornerCandidate& a, const CornerCandidate& c) {
              return a.value > c.value || (a.value == c.value && a.index > c.index);
            });
  const size_t first = corners->size();
  // OpenCV looks for a too-close pick only in the 3x3 cells of cvRound(min_distance) around a
  // candidate; the same test against every pick so far, restricted to those cells, needs no
  // grid (a cell holds a handful of picks).
  const bool spaced = min_distance >= 1.0;
  const int grid_cell = spaced ? cvRound(min_distance) : 1;
  const float min_d2 = static_cast<float>(min_distance * min_distance);
  for (const CornerCandidate& c : *candidates) {
    const int x = c.index % eig.cols, y = c.index / eig.cols;
    bool good = true;
    if (spaced) {
      const int gx = x / grid_cell, gy = y / grid_cell;
      for (size_t k = first; k < corners->size() && good; ++k) {
        const cv::Point2f& q = (*corners)[k];
        const int qx = static_cast<int>(q.x), qy = static_cast<int>(q.y);
        if (std::abs(qx / grid_cell - gx) > 1 || std::abs(qy / grid_cell - gy) > 1) continue;
        const float dx = static_cast<float>(x) - q.x;
        const float dy = static_cast<float>(y) - q.y;
        good = !(dx * dx + dy * dy < min_d2);
      }
    }
    if (!good) continue;
    corners->emplace_back(static_cast<float>(x), static_cast<float>(y));
    if (max_corners > 0 && static_cast<int>(corners->size() - first) == max_corners) break;
  }
}

}  // namespace foeground
