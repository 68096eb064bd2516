#pragma once

#include <string>

#include <opencv2/bgsegm.hpp>
#include <opencv2/core.hpp>

#include "foeground/baselines/mask_method.h"

namespace foeground {

// Defaults are OpenCV's (cv::bgsegm::createBackgroundSubtractorGSOC), so that the baseline is
// what a user gets out of the box; only the motion compensation is switched on.
struct GsocOptions {
  // Colour samples kept per pixel. In [2, 1023].
  int num_samples = 20;
  // Probability (per foreground pixel and frame) of replacing the oldest sample with the current
  // colour: how fast the model absorbs new background. In [0, 1].
  float replace_rate = 0.003f;
  // Probability of copying a well-confirmed sample into the 4 neighbours. In [0, 1].
  float propagation_rate = 0.01f;
  // Matches a sample needs before it may be propagated. >= 0.
  int hits_threshold = 32;
  // Per-pixel threshold = alpha x moving average of the colour distance + beta (colours in
  // [0, 1] per channel). alpha >= 0, beta >= 0.
  float alpha = 0.01f;
  float beta = 0.0022f;
  // Blinking suppression: pixels that flip between foreground and background are pushed into the
  // background; decay in (0, 1), multiplier >= 0.
  float blinking_suppression_decay = 0.1f;
  float blinking_suppression_multiplier = 0.1f;
  // Connected components smaller than this fraction of the image area are removed from the
  // background / foreground. In [0, 0.5) each.
  float noise_removal_threshold_fac_bg = 0.0004f;
  float noise_removal_threshold_fac_fg = 0.0008f;
  // Learning rate in [0, 1], or negative for GSOC's built-in 0.1.
  double learning_rate = -1.0;
  // Number of first frames whose mask is forced to all zero. GSOC initialises every sample from
  // frame 0 (which then matches itself exactly); >= 1 so frame 0 is always all zero, as for every
  // MaskMethod.
  int warmup_frames = 1;

  void Check() const;
};

// OpenCV contrib's GSOC background subtractor (Google Summer of Code 2017, a sample-consensus
// model in the SuBSENSE/ViBe family) with LSBP_CAMERA_MOTION_COMPENSATION_LK: it tracks sparse
// LK corners between consecutive frames, fits ONE homography (LMEDS) and warps the per-pixel
// model with it. The moving-camera subtractor users already have. A single homography is exact
// only for a rotating camera or a planar scene; a translating vehicle sees parallax, which is
// where it falls short.
class GsocMethod : public MaskMethod {
 public:
  explicit GsocMethod(const GsocOptions& options = GsocOptions());

  std::string name() const override { return "gsoc-mc"; }
  // All zero for the first warmup_frames frames; then GSOC's 0/255 foreground mask.
  cv::Mat Apply(const cv::Mat& frame) override;

 private:
  GsocOptions options_;
  cv::Ptr<cv::bgsegm::BackgroundSubtractorGSOC> subtractor_;
  cv::Mat raw_;
  cv::Size size_;
  int frame_index_ = 0;
};

}  // namespace foeground
