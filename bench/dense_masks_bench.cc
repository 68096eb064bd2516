// Dense masks of the geometric mode (DIS optical flow at 1/dense_downscale resolution,
// per-pixel evidence, morphology), at the default downscale, on two consecutive frames of the
// shipped Udacity clip resized to each size (intrinsics scaled). The iteration time is the
// classifier's own dense-stage time (GeometricReport::timings.dense_ms), so the sparse
// classification around it is not counted; `classify_total_ms` is the whole Classify call.
#include <chrono>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

#include "foeground/bench/bench.h"
#include "foeground/detect/geometric_classifier.h"
#include "foeground/flow/feature_tracker.h"
#include "foeground/io/calibration.h"
#include "foeground/io/frame_source.h"

namespace foeground {
namespace {

const std::string kSample = std::string(FOEGROUND_SOURCE_DIR) + "/data/udacity-highway";

void BM_DenseMasks(benchmark::State& state) {
  const cv::Size size(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  Camera camera = LoadCalibration(kSample + "/calib.yaml").camera;
  camera = bench::ScaleCamera(camera, size);
  std::unique_ptr<FrameSource> source = FrameSource::Open(kSample + "/test_video.mp4");
  cv::Mat frame, prev_gray, gray;
  FeatureTracker tracker{FeatureTrackerOptions()};
  std::vector<FlowVector> vectors;
  // Frames 0..10: tracks over several frames, as in a run; the last pair is timed.
  for (int i = 0; i <= 10; ++i) {
    if (!source->Read(&frame)) {
      state.SkipWithError("cannot read the sample clip");
      return;
    }
    cv::resize(frame, frame, size, 0, 0, cv::INTER_AREA);
    std::swap(prev_gray, gray);
    cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
    vectors = tracker.Track(gray);
  }
  GeometricClassifier classifier(camera, camera.camera_height_m, camera.fps, size,
                                 GeometricClassifierOptions());
  GeometricReport report;
  double total_ms = 0.0;
  int index = 1;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    FrameResult r = classifier.Classify(index++, vectors, prev_gray, gray, &report);
    total_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    benchmark::DoNotOptimize(r);
    if (!(report.timings.dense_ms > 0.0)) {
      state.SkipWithError("dense stage did not run (no FOE)");
      break;
    }
    state.SetIterationTime(report.timings.dense_ms / 1000.0);
  }
  state.counters["classify_total_ms"] = total_ms / static_cast<double>(state.iterations());
}
BENCHMARK(BM_DenseMasks)
    ->Args({640, 360})
    ->Args({1280, 720})
    ->Args({1920, 1080})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace foeground
