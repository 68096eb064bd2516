// Connected components of a sparse mask (detect/mask_ops): LabelComponentsInBox, which labels the
// runs of the mask's bounding box and gives cv::connectedComponentsWithStats' labels, stats and
// centroids bit for bit, against that OpenCV call on the same box. The masks are what the
// classifiers label, at 1280x720: paper mode's discs of 15 px around its moving vectors (about
// 200 a frame on the shipped clip, spread along the road), and a few large object regions as the
// dense masks give them. OpenCV runs with its default threads, as in the pipeline.
#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "foeground/detect/mask_ops.h"

namespace foeground {
namespace {

cv::Mat DiscMask(int discs) {
  cv::Mat mask = cv::Mat::zeros(720, 1280, CV_8UC1);
  cv::RNG rng(3);
  for (int i = 0; i < discs; ++i) {
    // A band of rows, as the road below the horizon is.
    cv::circle(mask, {rng.uniform(0, 1280), rng.uniform(380, 700)}, 15, 255, cv::FILLED);
  }
  return mask;
}

cv::Mat RegionMask() {
  cv::Mat mask = cv::Mat::zeros(720, 1280, CV_8UC1);
  cv::ellipse(mask, {420, 430}, {120, 70}, 0, 0, 360, 255, cv::FILLED);
  cv::ellipse(mask, {820, 410}, {60, 45}, 10, 0, 360, 255, cv::FILLED);
  cv::rectangle(mask, cv::Rect(1000, 380, 180, 140), 255, cv::FILLED);
  cv::rectangle(mask, cv::Rect(1040, 420, 40, 30), 0, cv::FILLED);  // a window: a hole
  return mask;
}

template <bool kOurs>
void Label(benchmark::State& state, const cv::Mat& mask) {
  BoxedComponents ours;
  cv::Mat labels, stats, centroids;
  const cv::Rect box = cv::boundingRect(mask);
  for (auto _ : state) {
    if (kOurs) {
      LabelComponentsInBox(mask, &ours);
      benchmark::DoNotOptimize(ours.count);
    } else {
      benchmark::DoNotOptimize(
          cv::connectedComponentsWithStats(mask(box), labels, stats, centroids, 8, CV_32S));
    }
  }
}

template <bool kOurs>
void BM_LabelDiscs(benchmark::State& state) {
  Label<kOurs>(state, DiscMask(static_cast<int>(state.range(0))));
}
BENCHMARK_TEMPLATE(BM_LabelDiscs, true)
    ->Name("BM_LabelDiscs/ours")
    ->Arg(50)
    ->Arg(200)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_LabelDiscs, false)
    ->Name("BM_LabelDiscs/opencv")
    ->Arg(50)
    ->Arg(200)
    ->Unit(benchmark::kMicrosecond);

template <bool kOurs>
void BM_LabelRegions(benchmark::State& state) {
  Label<kOurs>(state, RegionMask());
}
BENCHMARK_TEMPLATE(BM_LabelRegions, true)
    ->Name("BM_LabelRegions/ours")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_LabelRegions, false)
    ->Name("BM_LabelRegions/opencv")
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace foeground
