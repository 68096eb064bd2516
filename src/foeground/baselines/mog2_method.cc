#include "foeground/baselines/mog2_method.h"

#include <stdexcept>

namespace foeground {

void Mog2Options::Check() const {
  auto fail = [](const char* field, const char* why) {
    throw std::invalid_argument(std::string("Mog2Options.") + field + " " + why);
  };
  if (history < 1) fail("history", "must be >= 1");
  if (!(var_threshold > 0.0)) fail("var_threshold", "must be > 0");
  if (!(learning_rate <= 1.0)) fail("learning_rate", "must be <= 1 (negative = automatic)");
  if (warmup_frames < 1) fail("warmup_frames", "must be >= 1");
}

Mog2Method::Mog2Method(const Mog2Options& options) : options_(options) {
  options_.Check();
  subtractor_ = cv::createBackgroundSubtractorMOG2(options_.history, options_.var_threshold,
                                                   options_.detect_shadows);
}

cv::Mat Mog2Method::Apply(const cv::Mat& frame) {
  CheckMaskMethodFrame(frame, name(), frame_index_, &size_);
  // The model must learn from warm-up frames too; only their output is discarded.
  subtractor_->apply(frame, raw_, options_.learning_rate);
  const bool warming_up = frame_index_ < options_.warmup_frames;
  ++frame_index_;
  if (warming_up) return cv::Mat::zeros(frame.size(), CV_8UC1);
  // Foreground is 255, shadows 127 (when detected), background 0: keep 255 only.
  cv::Mat mask;
  cv::compare(raw_, 255, mask, cv::CMP_EQ);
  return mask;
}

}  // namespace foeground
