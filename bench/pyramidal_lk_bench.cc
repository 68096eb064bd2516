// Pyramidal LK (flow/pyramidal_lk): TrackPyramidalLK, which the tracker uses, against
// cv::calcOpticalFlowPyrLK, whose results it reproduces bit for bit, on two consecutive frames
// of the shipped clip (1280x720) with the pipeline's settings: 15 x 15 window, levels 0-2, at most
// 30 iterations, epsilon 0.01, errors computed. The points are the frame's 1500 strongest
// corners (Shi-Tomasi, 10 px apart), each started where it was (the tracker starts from a
// constant-velocity guess). One thread, both: the per-point work, not the threading.
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "foeground/flow/pyramidal_lk.h"
#include "foeground/io/frame_source.h"

namespace foeground {
namespace {

struct LkInput {
  std::vector<cv::Mat> prev, next;
  std::vector<cv::Point2f> points;
};

const LkInput& ClipPair() {
  static const LkInput input = [] {
    LkInput in;
    std::unique_ptr<FrameSource> source = FrameSource::Open(std::string(FOEGROUND_SOURCE_DIR) +
                                                            "/data/udacity-highway/test_video.mp4");
    cv::Mat frame, g0, g1;
    if (!source->Read(&frame)) return in;
    cv::cvtColor(frame, g0, cv::COLOR_BGR2GRAY);
    if (!source->Read(&frame)) return in;
    cv::cvtColor(frame, g1, cv::COLOR_BGR2GRAY);
    const cv::Size window(15, 15);
    cv::buildOpticalFlowPyramid(g0, in.prev, window, 2, true);
    cv::buildOpticalFlowPyramid(g1, in.next, window, 2, true);
    cv::goodFeaturesToTrack(g0, in.points, 1500, 0.001, 10);
    return in;
  }();
  return input;
}

template <bool kOurs>
void BM_PyramidalLK(benchmark::State& state) {
  const LkInput& in = ClipPair();
  if (in.points.empty()) {
    state.SkipWithError("cannot read the sample clip");
    return;
  }
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const cv::Size window(15, 15);
  const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  std::vector<cv::Point2f> next;
  std::vector<unsigned char> status;
  std::vector<float> error;
  for (auto _ : state) {
    next = in.points;
    if (kOurs) {
      TrackPyramidalLK(in.prev, in.next, in.points, &next, &status, &error, window, 2, criteria);
    } else {
      cv::calcOpticalFlowPyrLK(in.prev, in.next, in.points, next, status, error, window, 2,
                               criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
    }
    benchmark::DoNotOptimize(next.data());
  }
  state.counters["points"] = static_cast<double>(in.points.size());
  cv::setNumThreads(threads);
}
BENCHMARK_TEMPLATE(BM_PyramidalLK, true)
    ->Name("BM_PyramidalLK/ours")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_PyramidalLK, false)
    ->Name("BM_PyramidalLK/opencv")
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace foeground
