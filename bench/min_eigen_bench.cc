// Shi-Tomasi's corner response per detection cell (flow/min_eigen): CornerMinEigenVal, which
// the tracker uses, against cv::cornerMinEigenVal, whose values it reproduces bit for bit, on
// one frame of the shipped clip cut into the tracker's default 16 x 9 grid (80 x 80 px cells
// at 1280x720). The iteration is all 144 cells (its time: a frame's worth of cells); OpenCV
// single-threaded, as in the tracker's per-cell calls (each worker computes its cells on its own).
#include <memory>
#include <string>

#include <benchmark/benchmark.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "foeground/flow/min_eigen.h"
#include "foeground/io/frame_source.h"

namespace foeground {
namespace {

const cv::Mat& ClipFrame() {
  static const cv::Mat gray = [] {
    cv::Mat frame, out;
    std::unique_ptr<FrameSource> source = FrameSource::Open(std::string(FOEGROUND_SOURCE_DIR) +
                                                            "/data/udacity-highway/test_video.mp4");
    if (source->Read(&frame)) cv::cvtColor(frame, out, cv::COLOR_BGR2GRAY);
    return out;
  }();
  return gray;
}

template <bool kOurs>
void BM_CornerMinEigenValCells(benchmark::State& state) {
  const cv::Mat& gray = ClipFrame();
  if (gray.empty()) {
    state.SkipWithError("cannot read the sample clip");
    return;
  }
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const int cols = 16, rows = 9, cw = gray.cols / cols, ch = gray.rows / rows;
  MinEigenScratch scratch;
  cv::Mat eig;
  for (auto _ : state) {
    for (int c = 0; c < cols * rows; ++c) {
      const cv::Rect cell((c % cols) * cw, (c / cols) * ch, cw, ch);
      if (kOurs) {
        eig = CornerMinEigenVal(gray, cell, 5, &scratch);
      } else {
        cv::cornerMinEigenVal(gray(cell), eig, 5, 3);
      }
      benchmark::DoNotOptimize(eig.data);
    }
  }
  cv::setNumThreads(threads);
}
BENCHMARK_TEMPLATE(BM_CornerMinEigenValCells, true)
    ->Name("BM_CornerMinEigenValCells/ours")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_CornerMinEigenValCells, false)
    ->Name("BM_CornerMinEigenValCells/opencv")
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace foeground
