#include "foeground/detect/pipeline.h"

#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace foeground {

DetectionMode ParseDetectionMode(const std::string& name) {
  if (name == "paper") return DetectionMode::kPaper;
  throw std::invalid_argument("--mode: unknown mode '" + name + "' (accepted: paper)");
}

const char* DetectionModeName(DetectionMode mode) {
  switch (mode) {
    case DetectionMode::kPaper:
      return "paper";
  }
  return "paper";
}

void PipelineOptions::Check() const {
  tracker.Check();
  paper.Check();
}

Pipeline::Pipeline(const Camera& camera, std::optional<double> camera_height_m,
                   std::optional<double> fps, cv::Size image_size, const PipelineOptions& options,
                   cv::Mat ignore_mask)
    : options_(options),
      size_(image_size),
      tracker_(options.tracker, std::move(ignore_mask)),
      paper_(camera, camera_height_m, fps, image_size, options.paper) {
  options_.Check();
}

void Pipeline::Reset() {
  tracker_.Reset();
  have_previous_ = false;
}

FrameResult Pipeline::Process(const cv::Mat& frame) {
  if (frame.empty() || frame.depth() != CV_8U) {
    throw std::invalid_argument("Pipeline::Process needs a non-empty 8-bit image");
  }
  if (frame.size() != size_) {
    throw std::invalid_argument("frame " + std::to_string(frame_index_) + " is " +
                                std::to_string(frame.cols) + "x" + std::to_string(frame.rows) +
                                ", expected " + std::to_string(size_.width) + "x" +
                                std::to_string(size_.height));
  }
  if (frame.channels() == 3) {
    cv::cvtColor(frame, gray_, cv::COLOR_BGR2GRAY);
  } else if (frame.channels() == 4) {
    cv::cvtColor(frame, gray_, cv::COLOR_BGRA2GRAY);
  } else {
    gray_ = frame;
  }
  const std::vector<FlowVector>& vectors = tracker_.Track(gray_);
  FrameResult result;
  if (!have_previous_) {
    result.mask = cv::Mat::zeros(size_, CV_8UC1);
    result.note = "first frame: no flow";
  } else {
    result = paper_.Classify(vectors);
  }
  result.frame_index = frame_index_++;
  have_previous_ = true;
  return result;
}

}  // namespace foeground
