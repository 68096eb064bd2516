#include "foeground/core/camera.h"

#include <cmath>
#include <stdexcept>

#include <opencv2/calib3d.hpp>

namespace foeground {

void Camera::Check() const {
  auto fail = [](const std::string& field, const std::string& why) {
    throw std::invalid_argument(field + ": " + why);
  };
  if (width < 0) fail("image_width", "must be >= 0");
  if (height < 0) fail("image_height", "must be >= 0");
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(K.data()[i])) fail("camera_matrix", "contains a non-finite value");
  }
  if (!(fx() > 0.0)) fail("camera_matrix", "fx must be > 0");
  if (!(fy() > 0.0)) fail("camera_matrix", "fy must be > 0");
  if (K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0) {
    fail("camera_matrix", "last row must be [0 0 1] and K(1,0) must be 0");
  }
  if (width > 0 && height > 0) {
    // A principal point more than one image size outside the image means a wrong unit or a
    // matrix from another camera.
    if (std::abs(cx() - 0.5 * width) > 1.5 * width) fail("camera_matrix", "cx far outside image");
    if (std::abs(cy() - 0.5 * height) > 1.5 * height) {
      fail("camera_matrix", "cy far outside image");
    }
  }
  const size_t n = distortion.size();
  if (!(n == 0 || n == 4 || n == 5 || n == 8 || n == 12 || n == 14)) {
    fail("distortion_coefficients",
         "length must be 0, 4, 5, 8, 12 or 14, got " + std::to_string(n));
  }
  for (double d : distortion) {
    if (!std::isfinite(d)) fail("distortion_coefficients", "contains a non-finite value");
  }
  if (camera_height_m) {
    if (!std::isfinite(*camera_height_m) || *camera_height_m <= 0.0) {
      fail("camera_height", "must be a finite value > 0 metres");
    }
    if (*camera_height_m > 50.0) fail("camera_height", "absurd (> 50 m)");
  }
  if (fps) {
    if (!std::isfinite(*fps) || *fps <= 0.0) fail("fps", "must be a finite value > 0");
    if (*fps > 10000.0) fail("fps", "absurd (> 10000)");
  }
}

bool Camera::HasDistortion() const {
  for (double d : distortion) {
    if (d != 0.0) return true;
  }
  return false;
}

cv::Mat Camera::CvCameraMatrix() const {
  cv::Mat k(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) k.at<double>(r, c) = K(r, c);
  }
  return k;
}

cv::Mat Camera::CvDistortion() const {
  if (distortion.empty()) return cv::Mat();
  return cv::Mat(distortion, true).reshape(1, 1);
}

std::vector<Eigen::Vector2d> Camera::UndistortPixels(
    const std::vector<Eigen::Vector2d>& pixels) const {
  if (!HasDistortion() || pixels.empty()) return pixels;
  std::vector<cv::Point2d> in(pixels.size()), out;
  for (size_t i = 0; i < pixels.size(); ++i) in[i] = {pixels[i].x(), pixels[i].y()};
  const cv::Mat k = CvCameraMatrix();
  // Iterative undistortion; more iterations than OpenCV's default 5 because strong barrel
  // distortion (k1 ~ -0.37 on KITTI raw) converges slowly at the image corners.
  cv::undistortPoints(in, out, k, CvDistortion(), cv::noArray(), k,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 1e-6));
  std::vector<Eigen::Vector2d> result(out.size());
  for (size_t i = 0; i < out.size(); ++i) result[i] = {out[i].x, out[i].y};
  return result;
}

Eigen::Vector2d Camera::UndistortPixel(const Eigen::Vector2d& pixel) const {
  return UndistortPixels({pixel}).front();
}

Eigen::Vector2d Camera::DistortPixel(const Eigen::Vector2d& ideal) const {
  if (!HasDistortion()) return ideal;
  const Eigen::Vector3d ray = Backproject(ideal);
  std::vector<cv::Point3d> obj{{ray.x(), ray.y(), 1.0}};
  std::vector<cv::Point2d> img;
  cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CvCameraMatrix(), CvDistortion(),
                    img);
  return {img[0].x, img[0].y};
}

Eigen::Vector3d Camera::Backproject(const Eigen::Vector2d& ideal) const {
  const double y = (ideal.y() - cy()) / fy();
  const double x = (ideal.x() - cx() - K(0, 1) * y) / fx();
  return {x, y, 1.0};
}

Eigen::Vector2d Camera::Project(const Eigen::Vector3d& p) const {
  const double x = p.x() / p.z();
  const double y = p.y() / p.z();
  return {fx() * x + K(0, 1) * y + cx(), fy() * y + cy()};
}

Camera Camera::Approximate(int width, int height) {
  Camera c;
  c.width = width;
  c.height = height;
  c.K << width, 0, 0.5 * (width - 1), 0, width, 0.5 * (height - 1), 0, 0, 1;
  return c;
}

}  // namespace foeground
