#include "foeground/baselines/gsoc_method.h"

#include <stdexcept>

namespace foeground {

void GsocOptions::Check() const {
  auto fail = [](const char* field, const char* why) {
    throw std::invalid_argument(std::string("GsocOptions.") + field + " " + why);
  };
  // Mirrors the CV_Asserts of OpenCV's constructor, so that a bad value is reported by field
  // name instead of as a cv::Exception from inside bgsegm.
  if (num_samples < 2 || num_samples > 1023) fail("num_samples", "must be in [2, 1023]");
  if (!(replace_rate >= 0.0f && replace_rate <= 1.0f)) fail("replace_rate", "must be in [0, 1]");
  if (!(propagation_rate >= 0.0f && propagation_rate <= 1.0f)) {
    fail("propagation_rate", "must be in [0, 1]");
  }
  if (hits_threshold < 0) fail("hits_threshold", "must be >= 0");
  if (!(alpha >= 0.0f)) fail("alpha", "must be >= 0");
  if (!(beta >= 0.0f)) fail("beta", "must be >= 0");
  if (!(blinking_suppression_decay > 0.0f && blinking_suppression_decay < 1.0f)) {
    fail("blinking_suppression_decay", "must be in (0, 1)");
  }
  if (!(blinking_suppression_multiplier >= 0.0f)) {
    fail("blinking_suppression_multiplier", "must be >= 0");
  }
  if (!(noise_removal_threshold_fac_bg >= 0.0f && noise_removal_threshold_fac_bg < 0.5f)) {
    fail("noise_removal_threshold_fac_bg", "must be in [0, 0.5)");
  }
  if (!(noise_removal_threshold_fac_fg >= 0.0f && noise_removal_threshold_fac_fg < 0.5f)) {
    fail("noise_removal_threshold_fac_fg", "must be in [0, 0.5)");
  }
  if (!(learning_rate <= 1.0)) fail("learning_rate", "must be <= 1 (negative = built-in 0.1)");
  if (warmup_frames < 1) fail("warmup_frames", "must be >= 1");
}

GsocMethod::GsocMethod(const GsocOptions& options) : options_(options) {
  options_.Check();
  subtractor_ = cv::bgsegm::createBackgroundSubtractorGSOC(
      cv::bgsegm::LSBP_CAMERA_MOTION_COMPENSATION_LK, options_.num_samples, options_.replace_rate,
      options_.propagation_rate, options_.hits_threshold, options_.alpha, options_.beta,
      options_.blinking_suppression_decay, options_.blinking_suppression_multiplier,
      options_.noise_removal_threshold_fac_bg, options_.noise_removal_threshold_fac_fg);
}

cv::Mat GsocMethod::Apply(const cv::Mat& frame) {
  CheckMaskMethodFrame(frame, name(), frame_index_, &size_);
  // Warm-up frames still feed the model and the motion compensation's previous frame.
  subtractor_->apply(frame, raw_, options_.learning_rate);
  const bool warming_up = frame_index_ < options_.warmup_frames;
  ++frame_index_;
  if (warming_up) return cv::Mat::zeros(frame.size(), CV_8UC1);
  // GSOC already returns 0/255; normalising costs nothing and keeps the contract independent
  // of the OpenCV version.
  cv::Mat mask;
  cv::compare(raw_, 127, mask, cv::CMP_GT);
  return mask;
}

}  // namespace foeground
