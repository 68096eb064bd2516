#include "foeground/detect/background_subtractor.h"

#include <memory>

namespace foeground {
namespace {

class FoegroundSubtractor : public cv::BackgroundSubtractor {
 public:
  FoegroundSubtractor(const Camera& camera, const PipelineOptions& options,
                      std::optional<double> height, std::optional<double> fps)
      : camera_(camera),
        options_(options),
        height_(height ? height : camera.camera_height_m),
        fps_(fps ? fps : camera.fps) {
    options_.Check();
    camera_.Check();
  }

  void apply(cv::InputArray image, cv::OutputArray fgmask, double /*learningRate*/) override {
    const cv::Mat frame = image.getMat();
    CV_Assert(!frame.empty() && frame.depth() == CV_8U);
    if (!pipeline_) {
      pipeline_ = std::make_unique<Pipeline>(camera_, height_, fps_, frame.size(), options_);
      size_ = frame.size();
    }
    CV_Assert(frame.size() == size_);
    try {
      last_ = pipeline_->Process(frame);
    } catch (const std::invalid_argument& e) {
      CV_Error(cv::Error::StsBadArg, e.what());
    }
    last_frame_ = frame.clone();
    last_.mask.copyTo(fgmask);
  }

  void getBackgroundImage(cv::OutputArray background) const override {
    if (last_frame_.empty()) {
      background.release();
      return;
    }
    cv::Mat out = last_frame_.clone();
    out.setTo(0, last_.mask);
    out.copyTo(background);
  }

 private:
  Camera camera_;
  PipelineOptions options_;
  std::optional<double> height_, fps_;
  std::unique_ptr<Pipeline> pipeline_;
  cv::Size size_;
  FrameResult last_;
  cv::Mat last_frame_;
};

}  // namespace

cv::Ptr<cv::BackgroundSubtractor> CreateBackgroundSubtractor(const Camera& camera,
                                                             const PipelineOptions& options,
                                                             std::optional<double> camera_height_m,
                                                             std::optional<double> fps) {
  return cv::makePtr<FoegroundSubtractor>(camera, options, camera_height_m, fps);
}

}  // namespace foeground
