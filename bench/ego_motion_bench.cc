// Ego-motion (estimators/ego_motion): pure-rotation test, MAGSAC++ essential matrix, joint
// rotation + FOE refinement, against the number of correspondences.
#include <benchmark/benchmark.h>

#include "bench/synthetic_flow.h"
#include "foeground/estimators/ego_motion.h"

namespace foeground {
namespace {

void BM_EstimateEgoMotion(benchmark::State& state) {
  const bench_data::SyntheticFlow flow = bench_data::MakeSyntheticFlow(state.range(0));
  const EgoMotionOptions options;
  for (auto _ : state) {
    EgoMotion ego = EstimateEgoMotion(flow.camera.K, flow.p0, flow.p1, options);
    if (!ego.success) {
      state.SkipWithError(ego.failure_reason.c_str());
      break;
    }
    benchmark::DoNotOptimize(ego);
  }
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_EstimateEgoMotion)
    ->Apply(bench_data::VectorCounts)
    ->Unit(benchmark::kMillisecond)
    ->Complexity();

}  // namespace
}  // namespace foeground
