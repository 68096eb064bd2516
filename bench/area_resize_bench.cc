// Area reduction of a gray frame to a quarter (geometric mode's dense input): AreaResizer, which
// the classifier uses, against cv::resize(INTER_AREA), whose pixels it reproduces bit for bit.
// 854x480 (the DAVIS clip: 4.009x along x, OpenCV's generic loop), 1242x375 (KITTI) and
// 1280x720 (an integer factor both ways: both are OpenCV's fast path). OpenCV with its
// default threads, as the classifier calls it; ours is single-threaded.
#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>

#include "foeground/core/area_resize.h"

namespace foeground {
namespace {

template <bool kOurs>
void BM_AreaResizeQuarter(benchmark::State& state) {
  const cv::Size size(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  cv::Mat gray(size, CV_8UC1);
  cv::randu(gray, 0, 256);
  const cv::Size small(size.width / 4, size.height / 4);
  AreaResizer resizer;
  cv::Mat out;
  for (auto _ : state) {
    if (kOurs) {
      resizer.Resize(gray, small, &out);
    } else {
      cv::resize(gray, out, small, 0, 0, cv::INTER_AREA);
    }
    benchmark::DoNotOptimize(out.data);
  }
}
BENCHMARK_TEMPLATE(BM_AreaResizeQuarter, true)
    ->Args({854, 480})
    ->Args({1242, 375})
    ->Args({1280, 720})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_AreaResizeQuarter, false)
    ->Args({854, 480})
    ->Args({1242, 375})
    ->Args({1280, 720})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace foeground
