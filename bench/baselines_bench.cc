// Time per frame of every MaskMethod (baselines/) at 1280x720.
//
// Synthetic: the moving-square scene of the tests (baselines/test_scene.h) at 1280x720.
// Real footage: set FOEGROUND_BENCH_VIDEO=/path/to/clip.mp4 to add one benchmark per method on
// that clip's frames (decoded once, outside the timing).
//
// Frames are fed ping-pong (0, 1, ..., n-1, n-2, ..., 1, 0, 1, ...) so that every pair the
// stateful methods see is a pair of consecutive frames, also when the benchmark needs more
// iterations than there are frames. Frame 0 (cheaper: no previous frame) is applied before the
// timing starts.
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/videoio.hpp>

#include "foeground/baselines/foeground_method.h"
#include "foeground/baselines/mask_method_factory.h"
#include "foeground/baselines/test_scene.h"

namespace foeground {
namespace {

using MethodFactory = std::function<std::unique_ptr<MaskMethod>(cv::Size)>;

std::vector<std::pair<std::string, MethodFactory>> Methods() {
  std::vector<std::pair<std::string, MethodFactory>> methods;
  for (const std::string& name : MaskMethodNames()) {
    methods.emplace_back(name, [name](cv::Size) { return CreateMaskMethod(name); });
  }
  // The uncalibrated stand-in camera: the cost does not depend on the intrinsics.
  methods.emplace_back("foeground-paper", [](cv::Size size) {
    return std::make_unique<FoegroundMethod>(Camera::Approximate(size.width, size.height),
                                             std::nullopt, std::nullopt, size);
  });
  return methods;
}

const std::vector<cv::Mat>& SyntheticFrames() {
  static const std::vector<cv::Mat> frames = [] {
    test_scene::MovingSquareSceneOptions o;
    o.size = cv::Size(1280, 720);
    o.square_side_px = 120;
    o.square_start_px = {300.0, 240.0};
    const test_scene::MovingSquareScene scene(o);
    std::vector<cv::Mat> out;
    for (int t = 0; t < 30; ++t) out.push_back(scene.Frame(t));
    return out;
  }();
  return frames;
}

const std::vector<cv::Mat>& VideoFrames() {
  static const std::vector<cv::Mat> frames = [] {
    std::vector<cv::Mat> out;
    const char* path = std::getenv("FOEGROUND_BENCH_VIDEO");
    if (path == nullptr) return out;
    cv::VideoCapture capture(path);
    cv::Mat frame;
    while (capture.read(frame)) out.push_back(frame.clone());
    return out;
  }();
  return frames;
}

void RunMethod(benchmark::State& state, const MethodFactory& factory,
               const std::vector<cv::Mat>& frames) {
  if (frames.size() < 2) {
    state.SkipWithError("fewer than 2 frames");
    return;
  }
  const std::unique_ptr<MaskMethod> method = factory(frames[0].size());
  method->Apply(frames[0]);
  const int n = static_cast<int>(frames.size());
  int i = 1, step = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(method->Apply(frames[i]));
    if (i + step < 0 || i + step >= n) step = -step;
    i += step;
  }
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// Registered at static-initialisation time so that the clip's benchmarks exist only when the
// environment variable names one.
const bool kRegistered = [] {
  for (const auto& [name, factory] : Methods()) {
    benchmark::RegisterBenchmark(("BM_MaskMethod/synthetic_1280x720/" + name).c_str(),
                                 [factory = factory](benchmark::State& state) {
                                   RunMethod(state, factory, SyntheticFrames());
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    if (std::getenv("FOEGROUND_BENCH_VIDEO") != nullptr) {
      benchmark::RegisterBenchmark(("BM_MaskMethod/video/" + name).c_str(),
                                   [factory = factory](benchmark::State& state) {
                                     RunMethod(state, factory, VideoFrames());
                                   })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
  }
  return true;
}();

}  // namespace
}  // namespace foeground
