// The colour cut of the dense masks (detect/mask_refine): RefineMaskByAppearance on one frame,
// and the minimum cut it solves (core/grid_max_flow) alone. The frame is DAVIS-sized (854x480),
// textured colour background, with three objects of their own colour and texture whose motion
// regions overreach them as the tracks' hulls do: a near car (its box is cut at a reduced
// resolution, as max_box_px asks), a farther one and a pedestrian. Default options, so the
// frame's budget (max_frame_px) holds the work as in the pipeline; OpenCV's default threads
// (the regions are cut in parallel).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "foeground/core/grid_max_flow.h"
#include "foeground/core/test_textures.h"
#include "foeground/detect/mask_refine.h"

namespace foeground {
namespace {

cv::Mat ColourTexture(cv::Size size, unsigned seed, cv::Scalar tint) {
  std::vector<cv::Mat> channels;
  for (int c = 0; c < 3; ++c) {
    channels.push_back(test_textures::SmoothTexture(size, 2.0, seed + c, 30));
  }
  cv::Mat image;
  cv::merge(channels, image);
  cv::add(image, tint, image);
  return image;
}

struct Frame {
  cv::Mat image;                  // CV_8UC3
  cv::Mat motion;                 // CV_8UC1 0/255: the regions before the cut
  std::vector<cv::Point> moving;  // moving tracks on the objects
  std::vector<cv::Point> still;   // static tracks around them
};

Frame MakeFrame() {
  const cv::Size size(854, 480);
  Frame f;
  f.image = ColourTexture(size, 1, cv::Scalar(-40, -20, 0));
  f.motion = cv::Mat::zeros(size, CV_8UC1);
  const cv::Rect objects[] = {{300, 220, 230, 150}, {620, 230, 90, 60}, {150, 200, 30, 80}};
  const cv::Scalar tints[] = {{60, 10, -60}, {-50, 40, 40}, {30, -60, 20}};
  cv::RNG rng(5);
  for (int k = 0; k < 3; ++k) {
    const cv::Rect& o = objects[k];
    ColourTexture(o.size(), 10 + 3 * k, tints[k]).copyTo(f.image(o));
    // The hull of the object's tracks and of a few background tracks above it.
    const std::vector<cv::Point> hull = {o.tl() + cv::Point(0, o.height / 3),
                                         {o.x + o.width / 4, o.y - o.height / 4},
                                         {o.x + 3 * o.width / 4, o.y - o.height / 4},
                                         {o.br().x, o.y + o.height / 3},
                                         o.br() + cv::Point(4, 4),
                                         {o.x - 4, o.br().y + 4}};
    cv::fillConvexPoly(f.motion, hull, 255);
    for (int i = 0; i < o.area() / 400 + 3; ++i) {
      f.moving.emplace_back(rng.uniform(o.x, o.br().x), rng.uniform(o.y, o.br().y));
    }
  }
  for (int i = 0; i < 400; ++i) {
    const cv::Point p(rng.uniform(0, size.width), rng.uniform(0, size.height));
    bool on_object = false;
    for (const cv::Rect& o : objects) on_object |= o.contains(p);
    if (!on_object) f.still.push_back(p);
  }
  return f;
}

void BM_RefineMaskByAppearance(benchmark::State& state) {
  const Frame f = MakeFrame();
  const MaskRefineOptions options;
  MaskRefineScratch scratch;
  cv::Mat mask;
  for (auto _ : state) {
    f.motion.copyTo(mask);
    RefineMaskByAppearance(f.image, f.moving, f.still, options, &scratch, &mask);
    benchmark::DoNotOptimize(mask.data);
  }
}
BENCHMARK(BM_RefineMaskByAppearance)->Unit(benchmark::kMillisecond);

// One region's cut alone: a side x side grid (4000 pixels, the default max_box_px, at side 63)
// whose data terms prefer the foreground inside a disc and the background outside, with noise,
// and whose links are strong (50 nats at equal colour, 100 units a nat) but for a ring of weak
// ones along a circle a little off the disc: paths must travel to the edge.
void BM_MaxFlowSegmentationGrid(benchmark::State& state) {
  const int side = static_cast<int>(state.range(0));
  const int n = side * side;
  cv::RNG rng(7);
  std::vector<GridMaxFlow::Capacity> terminal(n), right(n), down(n);
  const double c = side / 2.0, r = side / 3.0;
  for (int i = 0; i < n; ++i) {
    const double x = i % side - c, y = i / side - c;
    const double d = std::hypot(x, y);
    terminal[i] = (d < r ? 120 : -120) + rng.uniform(-200, 200);
    const bool edge = std::abs(d - 1.1 * r) < 1.0;
    right[i] = edge ? 200 : 5000;
    down[i] = edge ? 200 : 5000;
  }
  GridMaxFlow graph;
  for (auto _ : state) {
    graph.Reset(side, side);
    for (int i = 0; i < n; ++i) {
      const int x = i % side, y = i / side;
      graph.AddTerminalWeights(x, y, std::max<GridMaxFlow::Capacity>(terminal[i], 0),
                               std::max<GridMaxFlow::Capacity>(-terminal[i], 0));
      if (x + 1 < side) graph.SetRightLink(x, y, right[i], right[i]);
      if (y + 1 < side) graph.SetDownLink(x, y, down[i], down[i]);
    }
    benchmark::DoNotOptimize(graph.Solve());
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_MaxFlowSegmentationGrid)->Arg(32)->Arg(63)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace foeground
