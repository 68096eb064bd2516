#include "foeground/detect/mask_refine.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace foeground {

void MaskRefineOptions::Check() const {
  auto fail = [](const std::string& field, const std::string& what) {
    throw std::invalid_argument("MaskRefineOptions." + field + " " + what);
  };
  if (margin_px < 1) fail("margin_px", "must be >= 1");
  if (!(margin_fraction >= 0.0) || !std::isfinite(margin_fraction)) {
    fail("margin_fraction", "must be finite and >= 0");
  }
  if (!(smoothness > 0.0) || !std::isfinite(smoothness)) {
    fail("smoothness", "must be finite and > 0");
  }
  if (histogram_bins < 2 || histogram_bins > 256) fail("histogram_bins", "must be in 2..256");
  if (colour_bins < 2 || colour_bins > 32) fail("colour_bins", "must be in 2..32");
  if (min_region_px < 1) fail("min_region_px", "must be >= 1");
  if (max_box_px < 64) fail("max_box_px", "must be >= 64");
  if (max_frame_px < max_box_px) fail("max_frame_px", "must be >= max_box_px");
  if (seed_radius_px < 0) fail("seed_radius_px", "must be >= 0");
  if (!(region_prior >= 0.0) || !std::isfinite(region_prior)) {
    fail("region_prior", "must be finite and >= 0");
  }
  if (region_prior_min_seeds < 0) fail("region_prior_min_seeds", "must be >= 0");
}

namespace {

// Costs become integer capacities at this many units per nat.
constexpr double kUnitsPerNat = 100.0;

// Fixed labels of the box's pixels.
constexpr unsigned char kFree = 0, kFixedForeground = 1, kFixedBackground = 2;

// -log of a smoothed, never-zero histogram density per bin. The histogram is a grid of `side`
// bins along each of `dims` axes (1: gray levels, 3: colour channels).
void NegLogDensity(int side, int dims, std::vector<double>* hist, std::vector<double>* smooth,
                   std::vector<float>* cost) {
  const int bins = static_cast<int>(hist->size());
  // [1 2 1] / 4 along every axis (clamped at the ends), twice for gray levels: neighbouring
  // levels are alike, and a region's few hundred pixels leave gaps between its levels that are
  // not evidence against them.
  const int passes = dims == 1 ? 2 : 1;
  for (int pass = 0; pass < passes; ++pass) {
    int stride = 1;
    for (int axis = 0; axis < dims; ++axis, stride *= side) {
      smooth->resize(bins);
      for (int b = 0; b < bins; ++b) {
        const int coordinate = (b / stride) % side;
        const double l = (*hist)[coordinate > 0 ? b - stride : b];
        const double r = (*hist)[coordinate + 1 < side ? b + stride : b];
        (*smooth)[b] = 0.25 * l + 0.5 * (*hist)[b] + 0.25 * r;
      }
      hist->swap(*smooth);
    }
  }
  double total = 0.0;
  for (double h : *hist) total += h;
  // Half a count per bin: a level never seen is unlikely, not impossible.
  const double alpha = 0.5;
  cost->resize(bins);
  for (int b = 0; b < bins; ++b) {
    (*cost)[b] = static_cast<float>(-std::log(((*hist)[b] + alpha) / (total + alpha * bins)));
  }
}

void FixDisc(const cv::Point& centre, int radius, unsigned char label, cv::Mat* fixed) {
  cv::circle(*fixed, centre, radius, label, cv::FILLED);
}

// What every region's cut reads: the frame, its labelled regions, the seeds, the options.
struct CutContext {
  const cv::Mat& image;
  const BoxedComponents& components;
  const std::vector<cv::Point>& foreground_seeds;
  const std::vector<cv::Point>& background_seeds;
  const MaskRefineOptions& options;
  cv::Rect frame;
  bool colour;
  int side, dims, bins;  // histogram bins per channel, channels, bins in all
  double gamma;
  GridMaxFlow::Capacity hard;  // a fixed pixel's terminal link
};

// Cuts region c (a label of ctx.components) inside `box`, reduced by `factor`, into
// k->box_cut (1 = foreground, box reduced: (box.width + factor - 1) / factor wide). Reads ctx
// only and writes *k only, so regions are cut in parallel. Returns false when the region
// vanished in the reduction (nothing to write).
bool CutRegion(const CutContext& ctx, int c, const cv::Rect& box, int factor, MaskRegionCut* cut) {
  const cv::Mat& image = ctx.image;
  const BoxedComponents& components = ctx.components;
  const MaskRefineOptions& options = ctx.options;
  const cv::Rect& frame = ctx.frame;
  const bool colour = ctx.colour;
  const int side = ctx.side, dims = ctx.dims, bins = ctx.bins;
  const double gamma = ctx.gamma;
  const GridMaxFlow::Capacity hard = ctx.hard;
  MaskRegionCut& k = *cut;
  const cv::Size small((box.width + factor - 1) / factor, (box.height + factor - 1) / factor);
  // The cut's pixel (xs, ys) is the block of full-resolution pixels [xs f, xs f + f) x
  // [ys f, ys f + f) of the box (the last ones clipped to it): the region's where its top-left
  // pixel is (as INTER_NEAREST reduces), the image's block average, and written back to all of
  // its pixels. Mean mask F over the 9 synthetic scenes 0.786; the block's centre pixel or the
  // majority of its pixels instead: 0.783 (DAVIS 0.579, 0.583, 0.583).
  k.box_region.create(small, CV_8UC1);
  for (int ys = 0; ys < small.height; ++ys) {
    unsigned char* r = k.box_region.ptr<unsigned char>(ys);
    const int y = box.y + ys * factor;
    if (y < components.box.y || y >= components.box.br().y) {
      std::fill(r, r + small.width, 0);
      continue;
    }
    const int* l = components.labels.ptr<int>(y - components.box.y);
    for (int xs = 0; xs < small.width; ++xs) {
      const int x = box.x + xs * factor - components.box.x;
      r[xs] = x >= 0 && x < components.box.width && l[x] == c ? 255 : 0;
    }
  }
  const cv::Mat& region = k.box_region;
  cv::Mat pixels = image(box);
  if (factor > 1) {
    // INTER_AREA averages exact factor x factor blocks only when the size is a multiple of
    // the factor: the box is padded to one by repeating its last row and column.
    const int pad_x = small.width * factor - box.width;
    const int pad_y = small.height * factor - box.height;
    if (pad_x > 0 || pad_y > 0) {
      cv::copyMakeBorder(image(box), k.box_padded, 0, pad_y, 0, pad_x, cv::BORDER_REPLICATE);
      cv::resize(k.box_padded, k.box_image, small, 0, 0, cv::INTER_AREA);
    } else {
      cv::resize(image(box), k.box_image, small, 0, 0, cv::INTER_AREA);
    }
    pixels = k.box_image;
  }
  const int w = small.width, h = small.height;
  // Histogram bin of every pixel.
  k.box_bins.resize(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    const unsigned char* g = pixels.ptr<unsigned char>(y);
    int* b = k.box_bins.data() + static_cast<size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      if (colour) {
        const unsigned char* v = g + 3 * x;
        b[x] = ((v[0] * side / 256) * side + v[1] * side / 256) * side + v[2] * side / 256;
      } else {
        b[x] = g[x] * side / 256;
      }
    }
  }
  // Fixed labels: the box's border is background (the cut closes inside the box), static
  // tracks are background, the region's moving tracks foreground.
  k.box_fixed.create(small, CV_8UC1);
  k.box_fixed.setTo(kFree);
  // Not along the frame's own edges: a near car that leaves the image goes on to its edge.
  if (box.x > 0) k.box_fixed.col(0).setTo(kFixedBackground);
  if (box.br().x < frame.width) k.box_fixed.col(w - 1).setTo(kFixedBackground);
  if (box.y > 0) k.box_fixed.row(0).setTo(kFixedBackground);
  if (box.br().y < frame.height) k.box_fixed.row(h - 1).setTo(kFixedBackground);
  const int radius = options.seed_radius_px / factor;
  int region_seeds = 0;
  for (const cv::Point& p : ctx.foreground_seeds) {
    if (!box.contains(p) || components.LabelAt(p) != c) continue;
    FixDisc((p - box.tl()) / factor, radius, kFixedForeground, &k.box_fixed);
    ++region_seeds;
  }
  const double region_prior =
      region_seeds >= options.region_prior_min_seeds ? options.region_prior : 0.0;
  // Static tracks win over moving ones where they overlap: the moving label is the rarer
  // claim.
  for (const cv::Point& p : ctx.background_seeds) {
    if (!box.contains(p)) continue;
    FixDisc((p - box.tl()) / factor, radius, kFixedBackground, &k.box_fixed);
  }
  // Histograms: the region against the rest of the box.
  k.fg_hist.assign(bins, 0.0);
  k.bg_hist.assign(bins, 0.0);
  double fg_count = 0.0;
  for (int y = 0; y < h; ++y) {
    const int* b = k.box_bins.data() + static_cast<size_t>(y) * w;
    const unsigned char* r = region.ptr<unsigned char>(y);
    for (int x = 0; x < w; ++x) {
      if (r[x]) {
        k.fg_hist[b[x]] += 1.0;
        fg_count += 1.0;
      } else {
        k.bg_hist[b[x]] += 1.0;
      }
    }
  }
  if (fg_count < 1.0) return false;  // the region vanished in the reduction
  NegLogDensity(side, dims, &k.fg_hist, &k.smooth, &k.cost_fg);
  NegLogDensity(side, dims, &k.bg_hist, &k.smooth, &k.cost_bg);
  // Squared intensity (gray) or colour (sum over channels) difference of two pixels.
  auto diff2 = [&](int x0, int y0, int x1, int y1) {
    const unsigned char* a = pixels.ptr<unsigned char>(y0) + dims * x0;
    const unsigned char* b = pixels.ptr<unsigned char>(y1) + dims * x1;
    double d2 = 0.0;
    for (int ch = 0; ch < dims; ++ch) {
      const double d = static_cast<double>(a[ch]) - b[ch];
      d2 += d * d;
    }
    return d2;
  };
  // Contrast: beta = 1 / (2 <d^2>) over the box's 4-neighbour pairs (GrabCut's), so that the
  // boundary cost exp(-beta d^2) adapts to the box's own contrast. The differences are kept
  // for the links: d2_right[i] to the right-hand neighbour of pixel i, d2_down[i] below.
  k.d2_right.resize(static_cast<size_t>(w) * h);
  k.d2_down.resize(static_cast<size_t>(w) * h);
  double sum2 = 0.0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      if (x + 1 < w) {
        k.d2_right[i] = static_cast<float>(diff2(x, y, x + 1, y));
        sum2 += k.d2_right[i];
      }
      if (y + 1 < h) {
        k.d2_down[i] = static_cast<float>(diff2(x, y, x, y + 1));
        sum2 += k.d2_down[i];
      }
    }
  }
  const long pairs = static_cast<long>(w - 1) * h + static_cast<long>(h - 1) * w;
  const double beta = sum2 > 0.0 ? pairs / (2.0 * sum2) : 0.0;
  const float units_gamma = static_cast<float>(kUnitsPerNat * gamma);
  const float neg_beta = static_cast<float>(-beta);
  auto link = [&](float d2) {
    return static_cast<GridMaxFlow::Capacity>(units_gamma * std::exp(neg_beta * d2) + 0.5f);
  };
  // A reduced pixel stands for factor^2 pixels and a reduced boundary pair for factor pairs:
  // weighing the data by factor keeps the balance of the full-resolution cut.
  const double data_units = kUnitsPerNat * factor;
  GridMaxFlow& graph = k.graph;
  graph.Reset(w, h);
  for (int y = 0; y < h; ++y) {
    const unsigned char* f = k.box_fixed.ptr<unsigned char>(y);
    const int* b = k.box_bins.data() + static_cast<size_t>(y) * w;
    const unsigned char* r = region.ptr<unsigned char>(y);
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      if (f[x] == kFixedForeground) {
        graph.AddTerminalWeights(x, y, hard, 0);
      } else if (f[x] == kFixedBackground) {
        graph.AddTerminalWeights(x, y, 0, hard);
      } else {
        // Cut from the source (labelled background) costs -log p_bg, plus the region's prior
        // for a pixel of the region; cut from the sink (labelled foreground) costs -log p_fg.
        const double prior = r[x] ? region_prior : 0.0;
        graph.AddTerminalWeights(x, y, std::lround(data_units * (k.cost_bg[b[x]] + prior)),
                                 std::lround(data_units * k.cost_fg[b[x]]));
      }
      if (x + 1 < w) {
        const GridMaxFlow::Capacity l = link(k.d2_right[i]);
        graph.SetRightLink(x, y, l, l);
      }
      if (y + 1 < h) {
        const GridMaxFlow::Capacity l = link(k.d2_down[i]);
        graph.SetDownLink(x, y, l, l);
      }
    }
  }
  graph.Solve();
  k.box_cut.resize(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    unsigned char* cut = k.box_cut.data() + static_cast<size_t>(y) * w;
    for (int x = 0; x < w; ++x) cut[x] = graph.IsSourceSide(x, y);
  }
  return true;
}

}  // namespace

void RefineMaskByAppearance(const cv::Mat& image, const std::vector<cv::Point>& foreground_seeds,
                            const std::vector<cv::Point>& background_seeds,
                            const MaskRefineOptions& options, MaskRefineScratch* scratch,
                            cv::Mat* mask, MaskRefineReport* report) {
  if (report) {
    report->boxes.clear();
    report->factors.clear();
  }
  if (image.empty() || (image.type() != CV_8UC1 && image.type() != CV_8UC3)) {
    throw std::invalid_argument(
        "RefineMaskByAppearance: image must be a non-empty CV_8UC1 or CV_8UC3 image");
  }
  if (mask->size() != image.size() || mask->type() != CV_8UC1) {
    throw std::invalid_argument("RefineMaskByAppearance: mask must be CV_8UC1 of image's size");
  }
  MaskRefineScratch& s = *scratch;
  BoxedComponents& components = s.components;
  LabelComponentsInBox(*mask, &components);
  if (components.count <= 1) return;
  const cv::Rect frame(0, 0, image.cols, image.rows);
  const bool colour = image.channels() == 3;
  const int side = colour ? options.colour_bins : options.histogram_bins;
  const int dims = colour ? 3 : 1;
  const int bins = colour ? side * side * side : side;
  const double gamma = options.smoothness;
  // A fixed pixel's terminal link outweighs the four boundaries it could be cut along.
  const GridMaxFlow::Capacity hard =
      1 + static_cast<GridMaxFlow::Capacity>(std::ceil(kUnitsPerNat * 4 * gamma));
  // The boxes, and the frame's budget: when their pixels (each capped at max_box_px) add up to
  // more than max_frame_px, every cap shrinks by the same ratio.
  s.boxes.clear();
  double total_px = 0.0;
  for (int c = 1; c < components.count; ++c) {
    const cv::Rect bounds = components.Bounds(c);
    const int margin = options.margin_px + static_cast<int>(options.margin_fraction *
                                                            std::max(bounds.width, bounds.height));
    const cv::Rect box = cv::Rect(bounds.x - margin, bounds.y - margin, bounds.width + 2 * margin,
                                  bounds.height + 2 * margin) &
                         frame;
    s.boxes.push_back(box);
    if (components.Area(c) >= options.min_region_px) {
      total_px += std::min<double>(box.area(), options.max_box_px);
    }
  }
  const double cap =
      options.max_box_px * std::min(1.0, static_cast<double>(options.max_frame_px) / total_px);
  // The labels hold the regions now: the mask is rewritten in place (every set pixel lies in
  // the labelled box), each region's cut OR-ed in.
  (*mask)(components.box).setTo(0);
  s.regions.clear();
  for (int c = 1; c < components.count; ++c) {
    const cv::Rect bounds = components.Bounds(c);
    if (components.Area(c) < options.min_region_px) {
      // Too small for a histogram: kept as it is.
      for (int y = bounds.y; y < bounds.br().y; ++y) {
        const int* l = components.labels.ptr<int>(y - components.box.y) - components.box.x;
        unsigned char* out = mask->ptr<unsigned char>(y);
        for (int x = bounds.x; x < bounds.br().x; ++x) {
          if (l[x] == c) out[x] = 255;
        }
      }
      continue;
    }
    const cv::Rect box = s.boxes[c - 1];
    const int factor =
        std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(box.area()) / cap))));
    if (report) {
      report->boxes.push_back(box);
      report->factors.push_back(factor);
    }
    s.regions.push_back({c, box, factor});
  }
  const int num = static_cast<int>(s.regions.size());
  if (num == 0) return;
  // One region's cut reads only the labels, the image and the seeds, and writes only its own
  // buffers: the regions are cut in parallel (3-5 a frame on the shipped clip and on DAVIS, the
  // largest about half of the work), the largest first, each into buffers of its own; the cuts
  // are then OR-ed into the mask one after the other. The mask is the same as one region after
  // the other's (OR does not depend on the order).
  if (s.cuts.size() < static_cast<size_t>(num)) s.cuts.resize(num);
  s.order.resize(num);
  for (int k = 0; k < num; ++k) s.order[k] = k;
  std::stable_sort(s.order.begin(), s.order.end(), [&](int a, int b) {
    return s.regions[a].box.area() / (s.regions[a].factor * s.regions[a].factor) >
           s.regions[b].box.area() / (s.regions[b].factor * s.regions[b].factor);
  });
  const CutContext ctx{image,
                       components,
                       foreground_seeds,
                       background_seeds,
                       options,
                       frame,
                       colour,
                       side,
                       dims,
                       bins,
                       gamma,
                       hard};
  // No exception may leave a parallel body: each region keeps its own, rethrown below.
  s.errors.assign(num, nullptr);
  s.written.assign(num, 0);
  // Each worker takes the next region in that order when it is done with its last (greedy
  // list scheduling, largest first): the cut's time is then at most the largest region's plus
  // the work that remained when it began.
  std::atomic<int> next{0};
  const int workers = std::clamp(cv::getNumThreads(), 1, num);
  cv::parallel_for_(
      cv::Range(0, workers),
      [&](const cv::Range& range) {
        for (int w = range.start; w < range.end; ++w) {
          for (int k = next++; k < num; k = next++) {
            const int r = s.order[k];
            try {
              s.written[r] = CutRegion(ctx, s.regions[r].label, s.regions[r].box,
                                       s.regions[r].factor, &s.cuts[r]);
            } catch (...) {
              s.errors[r] = std::current_exception();
            }
          }
        }
      },
      workers);
  for (const std::exception_ptr& e : s.errors) {
    if (e) std::rethrow_exception(e);
  }
  for (int r = 0; r < num; ++r) {
    if (!s.written[r]) continue;
    const cv::Rect& box = s.regions[r].box;
    const int factor = s.regions[r].factor;
    const int w = (box.width + factor - 1) / factor;
    const std::vector<unsigned char>& box_cut = s.cuts[r].box_cut;
    // Each block's label to its full-resolution pixels, OR-ed into the mask (at factor 1 the
    // cut is the box itself: no division per pixel).
    for (int y = 0; y < box.height; ++y) {
      unsigned char* out = mask->ptr<unsigned char>(box.y + y) + box.x;
      const unsigned char* cut = box_cut.data() + static_cast<size_t>(y / factor) * w;
      if (factor == 1) {
        for (int x = 0; x < box.width; ++x) out[x] |= cut[x] ? 255 : 0;
      } else {
        // Block by block: the last one clipped to the box.
        for (int xs = 0, x = 0; xs < w; ++xs, x += factor) {
          if (cut[xs]) std::fill(out + x, out + std::min(x + factor, box.width), 255);
        }
      }
    }
  }
}

}  // namespace foeground
