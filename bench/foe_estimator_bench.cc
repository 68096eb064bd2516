// The leave-one-out FOE estimator (estimators/foe_estimator) against the number of vectors:
// every leave-one-out system is a rank-1 downdate, so the time should grow as O(n) (plus the
// O(n) average nth_element of the percentile). Google Benchmark fits the complexity.
#include <benchmark/benchmark.h>

#include "bench/synthetic_flow.h"
#include "foeground/estimators/foe_estimator.h"

namespace foeground {
namespace {

void BM_EstimateFoe(benchmark::State& state) {
  const bench_data::SyntheticFlow flow = bench_data::MakeSyntheticFlow(state.range(0));
  const FoeEstimatorOptions options;
  for (auto _ : state) {
    FoeEstimate foe = EstimateFoe(flow.p0, flow.p1, options);
    benchmark::DoNotOptimize(foe);
  }
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_EstimateFoe)
    ->Apply(bench_data::VectorCounts)
    ->Unit(benchmark::kMicrosecond)
    ->Complexity(benchmark::oN);

}  // namespace
}  // namespace foeground
