#pragma once

#include <exception>
#include <opencv2/core.hpp>
#include <vector>

#include "foeground/core/grid_max_flow.h"
#include "foeground/detect/mask_ops.h"

namespace foeground {

// Appearance refinement of a motion mask (GrabCut-style: Rother, Kolmogorov and Blake,
// "GrabCut", SIGGRAPH 2004, with histograms for its colour models, one iteration). Motion tells
// which object moves but draws its outline badly: the convex hull of sparse tracks spans the
// background between them (the sky above a car ahead, the building behind), and discs around tracks
// stick out of a car's sides. Each connected region of the mask is re-cut inside a box around it by
// a minimum cut that weighs, per pixel, how much its colour (or gray level) looks like the region's
// against the surroundings' (histograms of the region and of the rest of the box), and, per pair of
// neighbours, a cost for a boundary that falls away from a colour edge. Moving tracks are
// fixed foreground and static tracks fixed background. Unlike GrabCut, the region itself is
// evidence too: a prior (region_prior) holds its pixels where colour barely decides.
struct MaskRefineOptions {
  // The box around a region: its bounding box grown by margin_px + margin_fraction x its larger
  // side on every side (pixels; >= 1 and >= 0). The box's outermost pixels are fixed background;
  // the rest may change label, and supplies the background histogram.
  // 0.15, not 0.25: the background histogram holds less of what lies farther from the object;
  // DAVIS mask F rises steadily as the margin shrinks (0.35 / 0.25 / 0.2 / 0.15 / 0.1 / 0.05:
  // 0.631 / 0.637 / 0.637 / 0.646 / 0.659 / 0.665) while the 27 synthetic scenes' mean scatters
  // without a trend down to 0.1 and then falls (0.8512 / 0.8596 / 0.8560 / 0.8638 / 0.8599 /
  // 0.8526; 0.13 and 0.17: 0.8534, 0.8639). The scatter, +-0.005 for small changes of any
  // mask setting, is the masks' feedback (carried regions, the tracker's attention): at 0.13
  // the near oncoming car's cabin, which only the cut reaches (no track on it), was lost at
  // frame 19 and not regained. With 0.15 the Udacity clip's two cars ahead are two objects in
  // frame 1 (one before) and KITTI's oncoming car is an object in frame 19 too. Session 22 had
  // tried 0.15 on the synthetic scenes alone (+0.003, within the scatter) and kept 0.25; the
  // real clips decide it (docs/compare.md, "Session 36").
  int margin_px = 2;
  double margin_fraction = 0.15;
  // Weight of the boundary cost between 4-neighbours of equal colour, relative to the data
  // term's log-likelihoods (nats). GrabCut's gamma. > 0.
  double smoothness = 50.0;
  // Histogram bins: of gray levels for a gray image (2..256), per channel for a colour one
  // (2..32; colour_bins^3 in all). Fewer are smoother, more separate close colours.
  int histogram_bins = 32;
  int colour_bins = 8;
  // Regions of fewer pixels are kept as they are: too few pixels for a histogram. >= 1.
  int min_region_px = 30;
  // Boxes of more pixels are cut at a reduced resolution (by the smallest integer factor that
  // brings them to at most this many), to bound the cost of a large near object. >= 64.
  // When the boxes of a frame (each counted up to max_box_px) add up to more than max_frame_px,
  // every box's bound shrinks in proportion (>= max_box_px): the minimum cut costs about 0.2 us
  // a pixel on one core of this project's 2.1 GHz machine (0.34 until session 39,
  // core/grid_max_flow.h), so the two bound it to a few milliseconds.
  int max_box_px = 4000;
  int max_frame_px = 12000;
  // Seeds (tracks) fix the labels in a disc of this radius around them, pixels (>= 0).
  int seed_radius_px = 1;
  // Prior log-odds, nats, that a pixel of the region (the mask before the cut) is foreground,
  // added to the cost of cutting it out (>= 0; 0 = GrabCut's energy, in which the region only
  // seeds the colour models). The motion mask is evidence of its own: a region pixel whose
  // colour the two histograms barely tell apart (a shirt the colour of the building behind it,
  // a grey cabin against grey walls) stays, and one clearly of the surroundings' colour still
  // goes (at 0.7, when its colour is more than e^0.7 = 2 times likelier there).
  // Only for regions with at least region_prior_min_seeds foreground seeds in them (>= 0): a
  // region that few tracks vouch for is as often a handful of mislabelled tracks (on a sign
  // against foliage) as an object, and its colour alone decides.
  // Measured with `compare` over the 27 synthetic scenes of seeds 1-3 (mean mask F, 0.8271
  // without the prior): 0.5 / 0.7 / 1.0 nats with 5 seeds 0.8435 / 0.8464 / 0.8401; at 0.7,
  // 0 / 4 / 5 / 7 / 10 seeds 0.8442 / 0.8459 / 0.8464 / 0.8465 / 0.8457 (0 seeds: a sign on the
  // KITTI clip became an object in frames 21-23).
  double region_prior = 0.7;
  int region_prior_min_seeds = 5;

  void Check() const;
};

// Buffers reused from call to call.
// One region's cut: its graph and buffers (regions are cut in parallel, each with its own).
struct MaskRegionCut {
  GridMaxFlow graph;
  cv::Mat box_image, box_padded, box_region, box_fixed;
  std::vector<int> box_bins;
  std::vector<double> fg_hist, bg_hist, smooth;
  std::vector<float> cost_fg, cost_bg, d2_right, d2_down;
  std::vector<unsigned char> box_cut;  // the result: 1 = foreground, at the cut's resolution
};

struct MaskRefineScratch {
  BoxedComponents components;
  std::vector<cv::Rect> boxes;
  struct Region {
    int label;     // in components
    cv::Rect box;  // the box it is cut in
    int factor;    // the reduction
  };
  std::vector<Region> regions;      // the regions to cut, in label order
  std::vector<MaskRegionCut> cuts;  // per region (grows to the most regions seen)
  std::vector<int> order;           // the regions, largest cut first
  std::vector<std::exception_ptr> errors;
  std::vector<unsigned char> written;  // per region: whether it has a cut to OR in
};

// What one call did, per region it re-cut (in label order; regions under min_region_px are
// kept as they are and not listed).
struct MaskRefineReport {
  std::vector<cv::Rect> boxes;  // the box the region was cut in, pixels
  std::vector<int> factors;     // the reduction: the cut's pixel is a factor x factor block
};

// Refines `mask` (CV_8UC1, 0 / 255, the size of `image`: CV_8UC1 gray or CV_8UC3 colour) in
// place as above.
// `foreground_seeds` (moving tracks) inside a region are fixed foreground of that region;
// `background_seeds` (static tracks) are fixed background. Pixels no region's box reaches stay
// background. `report`, if given, is filled as above. Throws std::invalid_argument on
// mismatched sizes or types. The regions are cut in parallel (cv::parallel_for_, OpenCV's
// worker threads), each with buffers of its own in `scratch`: the same mask as one after the
// other (tested).
void RefineMaskByAppearance(const cv::Mat& image, const std::vector<cv::Point>& foreground_seeds,
                            const std::vector<cv::Point>& background_seeds,
                            const MaskRefineOptions& options, MaskRefineScratch* scratch,
                            cv::Mat* mask, MaskRefineReport* report = nullptr);

}  // namespace foeground
