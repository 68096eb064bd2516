#pragma once

#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "foeground/baselines/mask_method.h"
#include "foeground/core/camera.h"
#include "foeground/detect/pipeline.h"

namespace foeground {

// Our detector behind the MaskMethod face, so that `compare` treats it like any baseline.
class FoegroundMethod : public MaskMethod {
 public:
  // Arguments as for Pipeline (detect/pipeline.h).
  FoegroundMethod(const Camera& camera, std::optional<double> camera_height_m,
                  std::optional<double> fps, cv::Size image_size,
                  const PipelineOptions& options = PipelineOptions(),
                  cv::Mat ignore_mask = cv::Mat());

  // "foeground-<mode>", e.g. "foeground-paper".
  std::string name() const override;
  // FrameResult::mask of Pipeline::Process: all zero on frame 0 (no flow yet).
  cv::Mat Apply(const cv::Mat& frame) override;

  // The full result of the last Apply() (FOE, speed, vectors, objects), for callers that want
  // more than the mask.
  const FrameResult& last_result() const { return last_result_; }

 private:
  DetectionMode mode_;
  Pipeline pipeline_;
  cv::Size size_;
  FrameResult last_result_;
};

}  // namespace foeground
