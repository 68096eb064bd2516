// One frame of classification on synthetic vectors (no images, no dense masks), both modes,
// against the number of vectors. The geometric figure includes its ego-motion; the split is
// in the counters (from GeometricReport::timings).
#include <benchmark/benchmark.h>

#include "bench/synthetic_flow.h"
#include "foeground/detect/geometric_classifier.h"
#include "foeground/detect/paper_classifier.h"

namespace foeground {
namespace {

void BM_GeometricClassify(benchmark::State& state) {
  const bench_data::SyntheticFlow flow = bench_data::MakeSyntheticFlow(state.range(0));
  GeometricClassifierOptions options;
  options.dense = false;
  const cv::Size size(flow.camera.width, flow.camera.height);
  GeometricClassifier classifier(flow.camera, flow.camera.camera_height_m, flow.camera.fps, size,
                                 options);
  GeometricReport report;
  double ego_ms = 0.0, classify_ms = 0.0, masks_ms = 0.0;
  int frame = 1;
  for (auto _ : state) {
    // The same vectors every frame: the tracks' evidence and the scale filter settle.
    FrameResult r = classifier.Classify(frame++, flow.vectors, cv::Mat(), cv::Mat(), &report);
    benchmark::DoNotOptimize(r);
    ego_ms += report.timings.ego_motion_ms;
    classify_ms += report.timings.classification_ms;
    masks_ms += report.timings.masks_ms;
  }
  if (!report.ego.success) state.SkipWithError(report.ego.failure_reason.c_str());
  const double n = static_cast<double>(state.iterations());
  state.counters["ego_ms"] = ego_ms / n;
  state.counters["classify_ms"] = classify_ms / n;
  state.counters["masks_ms"] = masks_ms / n;
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_GeometricClassify)
    ->Apply(bench_data::VectorCounts)
    ->Unit(benchmark::kMillisecond)
    ->Complexity();

void BM_PaperClassify(benchmark::State& state) {
  const bench_data::SyntheticFlow flow = bench_data::MakeSyntheticFlow(state.range(0));
  const cv::Size size(flow.camera.width, flow.camera.height);
  const PaperClassifier classifier(flow.camera, flow.camera.camera_height_m, flow.camera.fps, size,
                                   PaperClassifierOptions());
  PaperClassifierReport report;
  double foe_ms = 0.0, classify_ms = 0.0, masks_ms = 0.0;
  for (auto _ : state) {
    FrameResult r = classifier.Classify(flow.vectors, &report);
    benchmark::DoNotOptimize(r);
    foe_ms += report.timings.ego_motion_ms;
    classify_ms += report.timings.classification_ms;
    masks_ms += report.timings.masks_ms;
  }
  if (!report.foe.success) state.SkipWithError(report.foe.failure_reason.c_str());
  const double n = static_cast<double>(state.iterations());
  state.counters["foe_ms"] = foe_ms / n;
  state.counters["classify_ms"] = classify_ms / n;
  state.counters["masks_ms"] = masks_ms / n;
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_PaperClassify)
    ->Apply(bench_data::VectorCounts)
    ->Unit(benchmark::kMillisecond)
    ->Complexity();

}  // namespace
}  // namespace foeground
