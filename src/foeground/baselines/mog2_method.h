#pragma once

#include <string>

#include <opencv2/core.hpp>
#include <opencv2/video/background_segm.hpp>

#include "foeground/baselines/mask_method.h"

namespace foeground {

// OpenCV's defaults (cv::createBackgroundSubtractorMOG2), so that the baseline is what a user
// gets by trying MOG2 first.
struct Mog2Options {
  // Number of past frames the background model effectively remembers (the learning rate is
  // 1/history once that many frames were seen). >= 1.
  int history = 500;
  // Squared Mahalanobis distance (in units of the per-pixel variance) beyond which a pixel does
  // not match a Gaussian of the background mixture. > 0.
  double var_threshold = 16.0;
  // MOG2's shadow detector: pixels darker than the background but of the same chroma are marked
  // 127 by OpenCV; Apply() maps them to 0 (not moving), so enabling it removes shadow false
  // positives from the mask.
  bool detect_shadows = true;
  // Learning rate in [0, 1], or negative for OpenCV's automatic 1/min(2 x frames seen, history).
  double learning_rate = -1.0;
  // Number of first frames whose mask is forced to all zero while the model learns. MOG2
  // initialises its mixture from frame 0 and has nothing to compare it with; >= 1 so frame 0
  // is always all zero, as for every MaskMethod.
  int warmup_frames = 1;

  void Check() const;
};

// Per-pixel Gaussian-mixture background subtraction (Zivkovic 2004/2006). It assumes a static
// camera: every pixel is compared with ITS OWN history, so on a moving camera everything with
// texture that moves in the image becomes "foreground". That is the point of including it.
class Mog2Method : public MaskMethod {
 public:
  explicit Mog2Method(const Mog2Options& options = Mog2Options());

  std::string name() const override { return "mog2"; }
  // All zero for the first warmup_frames frames; then 255 where MOG2 says foreground (shadows
  // excluded).
  cv::Mat Apply(const cv::Mat& frame) override;

 private:
  Mog2Options options_;
  cv::Ptr<cv::BackgroundSubtractorMOG2> subtractor_;
  cv::Mat raw_;
  cv::Size size_;
  int frame_index_ = 0;
};

}  // namespace foeground
