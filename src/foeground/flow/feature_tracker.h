#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "foeground/core/types.h"
#include "foeground/flow/min_eigen.h"

namespace foeground {

// OpenCV's default LK window, pixels: FeatureTrackerOptions.lk_window_px = 0 outside a Pipeline.
inline constexpr int kDefaultLkWindowPx = 21;
// The LK window inside a Pipeline (detect/pipeline.cc), both modes:
// FeatureTrackerOptions.lk_window_px = 0 there.
inline constexpr int kPipelineLkWindowPx = 15;
// The forward-backward threshold, pixels, when FeatureTrackerOptions.max_forward_backward_px = 0
// (outside a Pipeline, and inside one in geometric mode).
inline constexpr double kDefaultMaxForwardBackwardPx = 1.0;

struct FeatureTrackerOptions {
  // Target number of live tracks over the whole image. >= 1.
  int max_features = 1500;
  // Detection grid: the image is split into grid_cols x grid_rows cells and each cell is topped
  // up to its share of max_features on its own, with a quality threshold relative to the best
  // corner IN THAT CELL, so that weakly textured road is covered instead of losing every feature
  // to high-contrast buildings. >= 1 each.
  int grid_cols = 16;
  int grid_rows = 9;
  // Cells are re-detected when their live tracks fall below this fraction of their share.
  double redetect_fraction = 0.7;
  // A cell holding more than max_cell_factor x its share of live tracks drops its youngest
  // beyond that, except those inside a priority region (an object's dense features). Where the
  // image flow converges (reversing: the world contracts toward the focus of contraction), the
  // tracks pile up in the cells around that point while the emptied cells are topped up, and
  // the number of tracks, and the cost of tracking them, would grow without bound: on the
  // synthetic `reverse` scene from 1066 to 3005 tracks in 60 frames. 0 = no cap; else >= 1.
  double max_cell_factor = 2.0;
  // A cell whose last search found no new corner is searched again only this many frames
  // later (1 = every frame; >= 1): sky and plain road stay below their share and would be
  // searched every frame for nothing (on the shipped clip 37 of the 85 cells searched a frame
  // found nothing). At 2 detection takes 5.8 instead of 7.4-8.1 ms a frame at 1280x720, mask F
  // and the real clips' objects as at 1; at 3, 5.4 ms, but KITTI's car ahead was lost in two
  // more frames.
  int barren_retry_frames = 2;
  // Feature detector: Shi-Tomasi (minimum eigenvalue) or FAST.
  enum class Detector { kShiTomasi, kFast };
  Detector detector = Detector::kShiTomasi;
  // Shi-Tomasi quality level relative to the cell's best corner, (0, 1).
  double quality_level = 0.01;
  // Minimum distance between features (also to existing tracks), pixels. > 0.
  double min_distance_px = 10.0;
  // Shi-Tomasi block size, pixels (odd, >= 3).
  int block_size = 5;
  // Absolute floor on the minimum eigenvalue (of the gradient matrix normalised as OpenCV's
  // cornerMinEigenVal does) below which a corner is texture-less noise; stops black or uniform
  // frames from yielding "features". >= 0.
  double min_eigenvalue = 1e-4;
  // FAST threshold (intensity levels) when detector = kFast.
  int fast_threshold = 20;
  // Pyramidal Lucas-Kanade: window side (pixels, odd >= 5; 0 = the caller's choice: inside a
  // Pipeline kPipelineLkWindowPx, see detect/pipeline.cc, else kDefaultLkWindowPx) and pyramid
  // levels above the image (OpenCV's maxLevel, >= 0). 2, not OpenCV's 3: the LK starts from the
  // track's last displacement, so the coarsest level is rarely needed; on the nine synthetic
  // scenarios (960x540 and 1280x720) 2 gave smaller speed errors and equal or smaller FOE errors
  // in both modes, mask F within +-0.004 of 3, for ~9 % less tracking CPU (docs/bench.md).
  int lk_window_px = 0;
  int lk_levels = 2;
  int lk_max_iterations = 30;
  double lk_epsilon = 0.01;
  // Forward-backward consistency: track t-1 -> t -> t-1 and drop tracks that do not come back
  // within this many pixels. >= 0; 0 = the caller's choice: kDefaultMaxForwardBackwardPx, except
  // inside a Pipeline in paper mode, 0.5 (see backward_lk_levels).
  double max_forward_backward_px = 0.0;
  // Pyramid levels of that check's backward LK (OpenCV's maxLevel), -1 .. lk_levels; -1 = the
  // caller's choice: lk_levels, except inside a Pipeline in paper mode, where it is 0 (see
  // PipelineTrackerOptions, detect/pipeline.h). The backward pass starts where the track was, so
  // a consistent track needs no search to come back; the coarse levels let an inconsistent one
  // wander farther before it is judged, and cost most of the pass: on the shipped clip the
  // backward LK of 1500 tracks takes 2.5 ms (one thread) through levels 0-2 and 0.76 at level 0
  // alone, where it converges in ~3.5 iterations from the right start (docs/bench.md). Held near
  // its start, a wrong track also comes back nearer it, so at level 0 the threshold above must
  // be tighter to reject the same tracks: 0.5 px in paper mode.
  int backward_lk_levels = -1;
  // Appearance check: mean absolute intensity difference between the LK patches in t-1 and t
  // (OpenCV's LK error, 8-bit levels). Catches consistent-but-wrong matches that the
  // forward-backward test lets through (e.g. repeated texture). > 0.
  double max_patch_error = 20.0;
  // Tracks whose LK window at the new position is edge-like (smaller / larger eigenvalue of the
  // gradient structure tensor below this, 0..1; 0 = off) are dropped: along an edge LK has
  // nothing to measure and the track slides (the aperture problem).
  double min_corner_ratio = 0.0;
  // Priority regions (see FeatureTracker::SetPriorityRegions): inside each, features are topped
  // up every frame to priority_max_features, at least priority_min_distance_px apart (pixels,
  // > 0). 0 = priority regions are ignored. A region larger than priority_max_area_fraction
  // of the image is ignored too (a runaway mask is not an object worth the features).
  int priority_max_features = 40;
  double priority_min_distance_px = 5.0;
  double priority_max_area_fraction = 0.25;
  // Features closer than this to the image border are not detected or kept, pixels. >= 0.
  int border_px = 8;
  // Frames of more pixels (width x height) than this are tracked on a copy downscaled
  // (INTER_AREA) to the largest size of about the same aspect ratio that has at most this many,
  // e.g. 1280x720 and 1920x1080 at 960x540 for 960 x 540; the flow vectors are mapped back to
  // the input's pixels (pixel-centre convention). Every pixel option above (distances, window,
  // border, forward-backward) is then in pixels of the downscaled image, as for an input of
  // that size. Off by default: on the synthetic scenarios at 1280x720 it made the FOE and speed
  // errors larger in both modes (docs/bench.md). 0 = always track at the input size. >= 0.
  int max_tracking_pixels = 0;

  void Check() const;
};

// A local maximum of a corner-response image: its value and its raster index (y * cols + x).
struct CornerCandidate {
  float value;
  int index;
};

// Buffers SelectGoodFeatures reuses from call to call.
struct GoodFeaturesScratch {
  std::vector<CornerCandidate> candidates;
  std::vector<unsigned char> flags, ones;
};

// The largest value of a finite CV_32FC1 image where `mask` (CV_8UC1, same size) is non-zero,
// or over all of it when the mask is empty; 0 when no pixel counts. cv::minMaxLoc's maximum,
// bit for bit but for the sign of a zero maximum, in a loop that vectorises (SelectGoodFeatures'
// quality threshold; OpenCV's masked float path is scalar).
double MaskedMaximum(const cv::Mat& eig, const cv::Mat& mask);

// cv::goodFeaturesToTrack's corner selection (OpenCV 4.6, imgproc/src/featureselect.cpp) on a
// minimum-eigenvalue image computed beforehand (cv::cornerMinEigenVal), so that one image can
// serve many cells. Step for step as OpenCV, so that the same eigenvalues give the same corners
// in the same order: threshold at quality_level x the largest masked value, 3x3 non-maximum
// suppression, the outermost rows and columns skipped, sort by value with ties broken
// later-position-first, min_distance enforced within the 3x3 cells of cvRound(min_distance)
// around a candidate (only when min_distance >= 1), at most max_corners (0 = all). Appends
// the corners (pixel coordinates of `eig`) to *corners.
void SelectGoodFeatures(const cv::Mat& eig, const cv::Mat& mask, int max_corners,
                        double quality_level, double min_distance, GoodFeaturesScratch* scratch,
                        std::vector<cv::Point2f>* corners);

// Where to detect features densely (FeatureTracker::SetPriorityRegions).
struct PriorityRegion {
  cv::Rect box;  // pixels
  // The region's own image motion per frame, if known (e.g. the median flow of an object's
  // moving tracks): the first LK guess of its new features. Without it they are seeded like
  // any new feature, from the live tracks around them, which on a moving object are mostly
  // the background's.
  bool has_velocity = false;
  cv::Point2f velocity{0.0f, 0.0f};
};

// Where the last Track() call spent its time, milliseconds (steady clock).
struct FeatureTrackerTimings {
  // Image pyramid of the new frame (cv::buildOpticalFlowPyramid).
  double pyramid_ms = 0.0;
  // Forward and backward pyramidal LK and the track checks (0 without live tracks).
  double lk_ms = 0.0;
  // Topping up the grid cells with new features (0 when every cell had enough).
  double detect_ms = 0.0;
};

// Grid-spread Shi-Tomasi / FAST features tracked frame to frame with pyramidal LK and a
// forward-backward check. Track ids are stable while a feature is tracked. Pyramids are built
// once per frame and reused as the "previous" pyramid of the next pair.
class FeatureTracker {
 public:
  // ignore_mask: optional 8-bit image of the frame size, non-zero = never track there (e.g. the
  // ego vehicle's hood). Empty = track everywhere.
  explicit FeatureTracker(const FeatureTrackerOptions& options, cv::Mat ignore_mask = cv::Mat());

  // Feeds the next 8-bit grayscale frame. Returns the flow vectors from the previous frame to
  // this one (empty for the first frame or after Reset()). A frame of another size than the
  // previous one restarts tracking.
  const std::vector<FlowVector>& Track(const cv::Mat& gray);

  // Track(gray) in two halves, BeginTrack(gray) then FinishTrack(), with the same result, so
  // that a caller can overlap the first half with other work (Pipeline's lookahead runs it on a
  // helper thread while the last frame is classified). BeginTrack builds the frame's pyramid
  // and runs the forward and backward LK of the live tracks (most of the cost); it reads what
  // the last FinishTrack left and writes only buffers of its own, so the tracker is as before
  // until FinishTrack. FinishTrack applies the checks that read options which may change in
  // between (min_corner_ratio, set_min_corner_ratio), detects new features (SetPriorityRegions)
  // and returns the vectors. `gray` must stay unchanged until FinishTrack returns. No other
  // member may be called while BeginTrack runs. BeginTrack again, or DiscardTrack(), forgets
  // a begun frame; FinishTrack without BeginTrack throws std::logic_error.
  void BeginTrack(const cv::Mat& gray);
  const std::vector<FlowVector>& FinishTrack();
  void DiscardTrack();

  // FinishTrack() in two halves, EndTrack() then Replenish(), with the same result, so that a
  // caller can detect the new features while it classifies the vectors (Pipeline runs
  // Replenish on its helper thread). EndTrack applies the checks and returns the vectors;
  // Replenish tops up the grid and the priority regions in the ended frame (the new features
  // have no vector before the next frame, so nothing EndTrack returned depends on them).
  // While Replenish runs, the vectors EndTrack returned may be read and nothing else of the
  // tracker used. Replenish must follow EndTrack before the next BeginTrack/Track (they throw
  // std::logic_error otherwise); without a pending EndTrack it does nothing.
  const std::vector<FlowVector>& EndTrack();
  void Replenish();

  // Regions (pixels of the frames) where the next Track() call detects features densely, e.g.
  // the boxes of the objects found in the last frame: a car's textureless body gets a handful
  // of grid features, too few to outline it or to out-vote a slipping track. Cleared by each
  // Track() call and by Reset().
  void SetPriorityRegions(std::vector<PriorityRegion> regions) { priority_ = std::move(regions); }

  // Changes FeatureTrackerOptions.min_corner_ratio from the next Track() call on (0..1; the
  // value is clamped).
  void set_min_corner_ratio(double ratio) {
    options_.min_corner_ratio = std::clamp(ratio, 0.0, 1.0);
  }

  void Reset();
  int num_live_tracks() const { return static_cast<int>(points_.size()); }
  // Stage times of the last Track() / FinishTrack() call (or EndTrack() and Replenish()),
  // BeginTrack's included (always measured: a few clock reads per frame).
  const FeatureTrackerTimings& last_timings() const { return timings_; }

 private:
  // Scratch of one detection worker.
  struct DetectScratch {
    MinEigenScratch min_eigen;  // the cell's minimum-eigenvalue image and its buffers
    GoodFeaturesScratch select;
    std::vector<cv::KeyPoint> keypoints;
  };
  // A grid cell to top up: its rectangle and how many features it lacks.
  struct CellJob {
    cv::Rect rect;
    int want;
    int cell;  // index in the grid, row-major
  };

  // BeginTrack's work: the pending frame's pyramid (next_pyramid_, from pending_gray_ or its
  // downscaled copy) and the forward-backward LK from pyramid_ to it.
  void BuildPendingPyramid();
  void ForwardBackward();
  void Detect(const cv::Mat& gray);
  // The grid cell (row-major index) of a tracked position.
  int CellIndex(const cv::Point2f& p, int cell_w, int cell_h) const;
  // Counts the live tracks per cell into cell_count_, after dropping the youngest of cells
  // above max_cell_factor x share (see the option).
  void CountAndCapCells(int share, int cell_w, int cell_h);
  // Occupancy image: 255 where a new feature may go (inside the border, outside the ignore
  // mask, farther than `radius` from every live track).
  void ResetOccupancy(int radius);
  // Appends a new feature (no velocity yet, not seeded).
  void AddFeature(const cv::Point2f& p);
  // Tops up the priority regions; returns how many features it added.
  size_t DetectPriority(const cv::Mat& gray);
  // A box in input pixels (a priority region's) in tracked pixels: its corner rounded down,
  // its size up.
  cv::Rect ToTrackedPixels(const cv::Rect& box) const;
  // A tracked image position in the input frame's pixels.
  Eigen::Vector2d ToInputPixels(const cv::Point2f& p) const;
  // New corners of one cell or region (its coordinates), at least min_distance apart, into
  // *corners; reads gray and occupancy_ inside the rectangle only (FAST also marks its picks
  // there), so cells can be searched concurrently.
  void DetectCell(const cv::Mat& gray, const cv::Rect& cell, int want, double min_distance,
                  DetectScratch* scratch, std::vector<cv::Point2f>* corners);
  // Initial LK guesses for new features (see the .cc): seeds the features in [first,
  // points_.size()) whose seeded_ flag is 0; num_old = number of live tracks (the neighbours to
  // take velocities from).
  void SeedVelocities(size_t num_old, size_t first, int cell_w, int cell_h);

  FeatureTrackerOptions options_;
  cv::Mat ignore_mask_;
  // The last finished frame's pyramid and the begun frame's (swapped by FinishTrack).
  std::vector<cv::Mat> pyramid_, next_pyramid_;
  // The begun frame (BeginTrack): its input and tracked images, whether it restarts tracking
  // (another size), whether the forward-backward LK ran, and its timings so far.
  bool begun_ = false;
  bool pending_restart_ = false;
  bool pending_lk_ = false;
  cv::Mat pending_gray_, pending_image_;
  FeatureTrackerTimings pending_timings_;
  // The ended frame's tracked image, until Replenish detects in it (empty: nothing pending).
  cv::Mat replenish_image_;
  cv::Size input_size_;  // the frames' size (empty after Reset())
  cv::Size size_;        // the tracked image's size: input_size_ / the downscale factor
  double scale_x_ = 1.0, scale_y_ = 1.0;  // input pixels per tracked pixel
  cv::Mat small_;                         // the downscaled frame (unused at factor 1)
  cv::Mat track_ignore_;  // ignore_mask_ at size_: a tracked pixel is ignored if any of its
                          // input pixels is
  std::vector<cv::Point2f> points_;      // live tracks' positions in the last frame
  std::vector<std::int64_t> ids_;        // their ids
  std::vector<cv::Point2f> velocities_;  // their last displacement (LK initial guess)
  std::vector<unsigned char> seeded_;    // new features: 1 = velocity already set
  std::int64_t next_id_ = 0;
  std::vector<FlowVector> vectors_;
  // Scratch buffers reused across frames.
  std::vector<cv::Point2f> forward_, backward_from_, backward_;
  std::vector<unsigned char> status_fw_, status_bw_;
  std::vector<float> err_fw_;
  std::vector<int> candidates_;           // tracks passing the forward checks
  std::vector<float> seed_vx_, seed_vy_;  // SeedVelocities: the neighbours' velocities
  cv::Mat occupancy_;
  std::vector<std::vector<int>> cell_members_;  // live track indices per grid cell
  std::vector<cv::Rect> cap_regions_;  // CountAndCapCells: priority regions, tracked pixels
  std::vector<char> drop_;             // CountAndCapCells: per live track, 1 = dropped
  // Detection scratch: per-cell track counts, the cells to top up, one scratch per worker and
  // each cell's new corners.
  std::vector<int> cell_count_;
  std::vector<CellJob> cell_jobs_;
  // Detections since the last Reset, and per cell the first one at which it is searched again
  // (barren_retry_frames).
  std::int64_t detections_ = 0;
  std::vector<std::int64_t> cell_retry_at_;
  std::vector<DetectScratch> detect_scratch_;
  std::vector<std::vector<cv::Point2f>> cell_corners_;
  std::vector<cv::Point2f> priority_corners_;
  FeatureTrackerTimings timings_;
  std::vector<PriorityRegion> priority_;
};

}  // namespace foeground
