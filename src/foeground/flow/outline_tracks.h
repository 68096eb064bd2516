#pragma once

#include <cstddef>
#include <vector>

#include <opencv2/core.hpp>

#include "foeground/core/types.h"

namespace foeground {

// Outline tracks: a track on the background just outside a moving object, whose LK window
// straddles the object's outline. LK follows the outline (the window's strongest gradients), so
// the track reports the object's flow and is rightly not static, but the point it sits on is
// background. Taken as a point of the object (a seed of its mask), it pins background into the
// mask and pulls the mask's outline outward by up to half an LK window. In the synthetic
// scenes more than half of the moving-labelled tracks end outside their object's true mask,
// about half of those within 4 px of it (README, "How the default mode works", step 8).
//
// The test compares two explanations of a small patch (smaller than the LK window, so that
// beside the outline it holds background only): the patch of frame t-1 around the track's
// point p0, moved by the track's own flow (to p1 in frame t) and moved by the local
// background's flow (the median flow of the nearest background tracks). A track whose patch
// the background's flow explains at least as well (sum of absolute differences, times `ratio`)
// is an outline track. On texture the object's own tracks are explained by their flow only;
// on a flat patch both explanations fit equally and the track is not called an outline track.
struct OutlineTrackOptions {
  // Radius of the compared patch, pixels: (2r + 1)^2 pixels. Smaller than the LK window's half
  // width so that next to an outline it holds one side only. 0 = the test is off. >= 0.
  int patch_radius_px = 3;
  // The local background's flow is the component-wise median flow of this many background
  // tracks nearest the track (at frame t-1). >= 1.
  int num_neighbors = 6;
  // Outline track when SAD(background's flow) < ratio x SAD(own flow). > 0.
  double ratio = 1.0;

  void Check() const;
};

// Buffers reused from call to call.
struct OutlineTrackScratch {
  cv::Mat patch0, patch_own, patch_background;
  std::vector<Eigen::Vector2d> background_points;
  std::vector<size_t> nearest;
  std::vector<double> flow_x, flow_y;
};

// For each index in `candidates` (into `vectors`; the tracks to test, e.g. the moving ones),
// whether it is an outline track, into (*outline)[index]; `outline` is resized to
// vectors.size() and entries not in `candidates` set to false. `background` indexes the
// tracks whose flow is the background's (e.g. the static ones). With fewer background tracks
// than num_neighbors, or patch_radius_px 0, no track is an outline track. prev_gray and gray
// are the frames of the vectors' p0 and p1 (CV_8UC1, one size); points near the border are
// sampled with replicated border pixels (cv::getRectSubPix). Throws std::invalid_argument on
// bad options or images.
void FindOutlineTracks(const cv::Mat& prev_gray, const cv::Mat& gray,
                       const std::vector<FlowVector>& vectors,
                       const std::vector<size_t>& candidates, const std::vector<size_t>& background,
                       const OutlineTrackOptions& options, OutlineTrackScratch* scratch,
                       std::vector<bool>* outline);

}  // namespace foeground
