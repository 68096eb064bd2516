#pragma once

#include <optional>

#include <opencv2/video/background_segm.hpp>

#include "foeground/core/camera.h"
#include "foeground/detect/pipeline.h"

namespace foeground {

// A drop-in for OpenCV code written against cv::BackgroundSubtractor: a program that does
//   cv::Ptr<cv::BackgroundSubtractor> sub = cv::createBackgroundSubtractorMOG2();
//   sub->apply(frame, fgmask);
// on a camera that moves switches with one line:
//   cv::Ptr<cv::BackgroundSubtractor> sub = foeground::CreateBackgroundSubtractor(camera);
// apply() runs the Pipeline on the frame and returns its moving-object mask (8-bit, 255 =
// moving, frame size); the first frame's mask is all zero. `learningRate` is ignored: there is
// no background model to learn, the ego-motion is estimated per frame. getBackgroundImage()
// returns the last frame with the moving pixels set to 0 (a moving camera has no single
// background image). The image size is taken from the first frame; a frame of another size
// throws cv::Exception (as OpenCV's subtractors do).
cv::Ptr<cv::BackgroundSubtractor> CreateBackgroundSubtractor(
    const Camera& camera, const PipelineOptions& options = PipelineOptions(),
    std::optional<double> camera_height_m = std::nullopt, std::optional<double> fps = std::nullopt);

}  // namespace foeground
