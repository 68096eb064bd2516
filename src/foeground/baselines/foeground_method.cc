#include "foeground/baselines/foeground_method.h"

#include <utility>

namespace foeground {

FoegroundMethod::FoegroundMethod(const Camera& camera, std::optional<double> camera_height_m,
                                 std::optional<double> fps, cv::Size image_size,
                                 const PipelineOptions& options, cv::Mat ignore_mask)
    : mode_(options.mode),
      pipeline_(camera, camera_height_m, fps, image_size, options, std::move(ignore_mask)),
      size_(image_size) {}

std::string FoegroundMethod::name() const {
  return std::string("foeground-") + DetectionModeName(mode_);
}

cv::Mat FoegroundMethod::Apply(const cv::Mat& frame) {
  // Pre-set size: a frame of another size than the pipeline's is rejected here, with the same
  // message format as the baselines.
  cv::Size expected = size_;
  CheckMaskMethodFrame(frame, name(), pipeline_.next_frame_index(), &expected);
  last_result_ = pipeline_.Process(frame);
  return last_result_.mask;
}

}  // namespace foeground
