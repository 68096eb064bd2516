#include "foeground/baselines/homography_diff_method.h"

#include <cmath>
#include <stdexcept>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

namespace foeground {

void HomographyDiffOptions::Check() const {
  auto fail = [](const char* field, const char* why) {
    throw std::invalid_argument(std::string("HomographyDiffOptions.") + field + " " + why);
  };
  if (max_features < 1) fail("max_features", "must be >= 1");
  if (!(quality_level > 0.0 && quality_level < 1.0)) fail("quality_level", "must be in (0, 1)");
  if (!(min_distance_px > 0.0)) fail("min_distance_px", "must be > 0");
  if (block_size < 3 || block_size % 2 == 0) fail("block_size", "must be odd and >= 3");
  if (lk_window_px < 5 || lk_window_px % 2 == 0) fail("lk_window_px", "must be odd and >= 5");
  if (lk_levels < 0) fail("lk_levels", "must be >= 0");
  if (min_features < 4) fail("min_features", "must be >= 4");
  if (!(reprojection_threshold_px > 0.0)) fail("reprojection_threshold_px", "must be > 0");
  if (!(confidence > 0.0 && confidence < 1.0)) fail("confidence", "must be in (0, 1)");
  if (max_iterations < 1) fail("max_iterations", "must be >= 1");
  if (!(blur_sigma_px >= 0.0)) fail("blur_sigma_px", "must be >= 0");
  if (diff_threshold < 0 || diff_threshold >= 255) fail("diff_threshold", "must be in [0, 255)");
  if (border_margin_px < 0) fail("border_margin_px", "must be >= 0");
  if (open_kernel_px < 0) fail("open_kernel_px", "must be >= 0");
  if (close_kernel_px < 0) fail("close_kernel_px", "must be >= 0");
}

namespace {

cv::Mat Ellipse(int diameter_px) {
  if (diameter_px <= 1) return cv::Mat();
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(diameter_px, diameter_px));
}

// A homography between consecutive frames of a vehicle camera is close to a translation plus
// small rotation/zoom; a flipped or hugely scaled linear part means RANSAC latched onto a
// degenerate point set.
bool Plausible(const cv::Mat& h) {
  if (h.empty() || h.rows != 3 || h.cols != 3) return false;
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(h.at<double>(i))) return false;
  }
  const double det =
      h.at<double>(0, 0) * h.at<double>(1, 1) - h.at<double>(0, 1) * h.at<double>(1, 0);
  return det > 0.25 && det < 4.0;
}

}  // namespace

HomographyDiffMethod::HomographyDiffMethod(const HomographyDiffOptions& options)
    : options_(options) {
  options_.Check();
  open_kernel_ = Ellipse(options_.open_kernel_px);
  close_kernel_ = Ellipse(options_.close_kernel_px);
}

void HomographyDiffMethod::KeepAsPrevious() {
  // Corners of frame t are the "frame t-1" corners of the next pair: detect once per frame.
  cv::goodFeaturesToTrack(gray_, prev_corners_, options_.max_features, options_.quality_level,
                          options_.min_distance_px, cv::noArray(), options_.block_size);
  std::swap(prev_pyramid_, pyramid_);
  std::swap(prev_blurred_, blurred_);
}

cv::Mat HomographyDiffMethod::Apply(const cv::Mat& frame) {
  CheckMaskMethodFrame(frame, name(), frame_index_, &size_);
  cv::Mat mask = cv::Mat::zeros(frame.size(), CV_8UC1);
  last_num_tracked_ = 0;
  last_num_inliers_ = 0;
  last_homography_.release();
  cv::cvtColor(frame, gray_, cv::COLOR_BGR2GRAY);
  if (options_.blur_sigma_px > 0.0) {
    cv::GaussianBlur(gray_, blurred_, cv::Size(0, 0), options_.blur_sigma_px);
  } else {
    gray_.copyTo(blurred_);
  }
  const cv::Size window(options_.lk_window_px, options_.lk_window_px);
  // The pyramid of frame t is reused as the previous pyramid of the next pair.
  cv::buildOpticalFlowPyramid(gray_, pyramid_, window, options_.lk_levels);
  const bool first = frame_index_++ == 0;
  if (first || static_cast<int>(prev_corners_.size()) < options_.min_features) {
    KeepAsPrevious();
    return mask;
  }

  std::vector<cv::Point2f> tracked;
  std::vector<unsigned char> status;
  std::vector<float> error;
  cv::calcOpticalFlowPyrLK(prev_pyramid_, pyramid_, prev_corners_, tracked, status, error, window,
                           options_.lk_levels);
  std::vector<cv::Point2f> from, to;
  for (size_t i = 0; i < status.size(); ++i) {
    if (!status[i]) continue;
    from.push_back(prev_corners_[i]);
    to.push_back(tracked[i]);
  }
  last_num_tracked_ = static_cast<int>(from.size());
  if (last_num_tracked_ < options_.min_features) {
    KeepAsPrevious();
    return mask;
  }
  const int method = options_.estimator == HomographyDiffOptions::Estimator::kMagsac
                         ? cv::USAC_MAGSAC
                         : cv::RANSAC;
  std::vector<unsigned char> inliers;
  cv::Mat h = cv::findHomography(from, to, method, options_.reprojection_threshold_px, inliers,
                                 options_.max_iterations, options_.confidence);
  last_num_inliers_ = h.empty() ? 0 : cv::countNonZero(inliers);
  if (last_num_inliers_ < options_.min_features || !Plausible(h)) {
    KeepAsPrevious();
    return mask;
  }
  last_homography_ = h;

  cv::Mat warped, valid;
  cv::warpPerspective(prev_blurred_, warped, h, size_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  // Where frame t-1 has no pixels the warp fills black; those differences are not motion.
  cv::warpPerspective(cv::Mat(size_, CV_8UC1, cv::Scalar(255)), valid, h, size_, cv::INTER_NEAREST,
                      cv::BORDER_CONSTANT, 0);
  if (options_.border_margin_px > 0) {
    const int d = 2 * options_.border_margin_px + 1;
    cv::erode(valid, valid, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(d, d)));
  }
  cv::Mat diff;
  cv::absdiff(blurred_, warped, diff);
  cv::threshold(diff, mask, options_.diff_threshold, 255, cv::THRESH_BINARY);
  mask.setTo(0, valid == 0);
  if (!open_kernel_.empty()) cv::morphologyEx(mask, mask, cv::MORPH_OPEN, open_kernel_);
  if (!close_kernel_.empty()) cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, close_kernel_);
  // Closing may grow the mask back over the invalid border.
  mask.setTo(0, valid == 0);
  KeepAsPrevious();
  return mask;
}

}  // namespace foeground
