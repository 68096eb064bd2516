// Sparse tracking (flow/feature_tracker): pyramid + forward-backward pyramidal LK + grid
// detection per frame, on the first frames of the shipped Udacity clip at 1280x720, decoded
// once before timing. The iteration is one Track() call; the tracker is reset at the start of
// the clip excerpt, so the figures mix steady frames with a few re-detections, as a run does.
// Arguments: max_features, LK window, LK levels (the knobs that decide the cost); OpenCV runs
// single-threaded here so that the figures are CPU cost, not how many cores were free.
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "foeground/flow/feature_tracker.h"
#include "foeground/io/frame_source.h"

namespace foeground {
namespace {

const std::string kClip =
    std::string(FOEGROUND_SOURCE_DIR) + "/data/udacity-highway/test_video.mp4";

const std::vector<cv::Mat>& ClipGray() {
  static const std::vector<cv::Mat> frames = [] {
    std::vector<cv::Mat> out;
    std::unique_ptr<FrameSource> source = FrameSource::Open(kClip);
    cv::Mat frame;
    while (out.size() < 20 && source->Read(&frame)) {
      cv::Mat gray;
      cv::cvtColor(frame, gray, cv::COLOR_BGR2GRAY);
      out.push_back(gray);
    }
    return out;
  }();
  return frames;
}

void BM_TrackFrame(benchmark::State& state) {
  const std::vector<cv::Mat>& frames = ClipGray();
  if (frames.size() < 2) {
    state.SkipWithError("cannot read the sample clip");
    return;
  }
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  FeatureTrackerOptions options;
  options.max_features = static_cast<int>(state.range(0));
  options.lk_window_px = static_cast<int>(state.range(1));
  options.lk_levels = static_cast<int>(state.range(2));
  FeatureTracker tracker(options);
  double pyramid = 0.0, lk = 0.0, detect = 0.0, vectors = 0.0;
  size_t i = 0;
  for (auto _ : state) {
    if (i % frames.size() == 0) tracker.Reset();
    const std::vector<FlowVector>& v = tracker.Track(frames[i++ % frames.size()]);
    benchmark::DoNotOptimize(v.data());
    const FeatureTrackerTimings& t = tracker.last_timings();
    pyramid += t.pyramid_ms;
    lk += t.lk_ms;
    detect += t.detect_ms;
    vectors += static_cast<double>(v.size());
  }
  cv::setNumThreads(threads);
  const double n = static_cast<double>(state.iterations());
  state.counters["pyramid_ms"] = pyramid / n;
  state.counters["lk_ms"] = lk / n;
  state.counters["detect_ms"] = detect / n;
  state.counters["vectors"] = vectors / n;
}
BENCHMARK(BM_TrackFrame)
    ->ArgNames({"features", "window", "levels"})
    ->Args({1500, 15, 2})  // geometric mode's defaults
    ->Args({1500, 21, 2})  // paper mode's
    ->Args({500, 21, 2})
    ->Args({4000, 21, 2})
    ->Args({1500, 21, 3})  // the levels before (OpenCV's default maxLevel)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace foeground
