// Pure-rotation RANSAC (estimators/rotation_estimator: Kabsch on two bearings, refit on the
// inliers), the geometric mode's stationary-camera test, against the number of
// correspondences. The synthetic flow translates, so this is the common case where the test
// fails and the essential matrix follows.
#include <vector>

#include <benchmark/benchmark.h>

#include "bench/synthetic_flow.h"
#include "foeground/estimators/rotation_estimator.h"

namespace foeground {
namespace {

void BM_EstimateRotation(benchmark::State& state) {
  const bench_data::SyntheticFlow flow = bench_data::MakeSyntheticFlow(state.range(0));
  const Eigen::Matrix3d K_inv = flow.camera.K.inverse();
  std::vector<Eigen::Vector3d> b0, b1;
  for (size_t i = 0; i < flow.p0.size(); ++i) {
    b0.push_back(K_inv * flow.p0[i].homogeneous());
    b1.push_back(K_inv * flow.p1[i].homogeneous());
  }
  const RotationEstimatorOptions options;
  for (auto _ : state) {
    RotationEstimate r = EstimateRotation(b0, b1, options);
    benchmark::DoNotOptimize(r);
  }
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_EstimateRotation)
    ->Apply(bench_data::VectorCounts)
    ->Unit(benchmark::kMicrosecond)
    ->Complexity();

}  // namespace
}  // namespace foeground
