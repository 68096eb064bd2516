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

namespace {

// K and the distortion coefficients as OpenCV arguments without a heap block: the matrix in a
// Matx on the stack, the coefficients as a header over the camera's own vector (they are only
// read). CvCameraMatrix / CvDistortion allocate and copy, which the undistortion, called a few
// dozen times a frame, did ~90 times a frame (heaptrack, session 40).
cv::Matx33d CameraMatx(const Eigen::Matrix3d& K) {
  return cv::Matx33d(K(0, 0), K(0, 1), K(0, 2), K(1, 0), K(1, 1), K(1, 2), K(2, 0), K(2, 1),
                     K(2, 2));
}

cv::Mat DistortionHeader(const std::vector<double>& d) {
  return cv::Mat(1, static_cast<int>(d.size()), CV_64F, const_cast<double*>(d.data()));
}

// Iterative undistortion; more iterations than OpenCV's default 5 because strong barrel
// distortion (k1 ~ -0.37 on KITTI raw) converges slowly at the image corners.
const cv::TermCriteria kUndistortCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20,
                                          1e-6);

}  // namespace

std::vector<Eigen::Vector2d> Camera::UndistortPixels(
    const std::vector<Eigen::Vector2d>& pixels) const {
  if (!HasDistortion() || pixels.empty()) return pixels;
  std::vector<cv::Point2d> in(pixels.size()), out;
  for (size_t i = 0; i < pixels.size(); ++i) in[i] = {pixels[i].x(), pixels[i].y()};
  const cv::Matx33d k = CameraMatx(K);
  cv::undistortPoints(in, out, k, DistortionHeader(distortion), cv::noArray(), k,
                      kUndistortCriteria);
  std::vector<Eigen::Vector2d> result(out.size());
  for (size_t i = 0; i < out.size(); ++i) result[i] = {out[i].x, out[i].y};
  return result;
}

Eigen::Vector2d Camera::UndistortPixel(const Eigen::Vector2d& pixel) const {
  if (!HasDistortion()) return pixel;
  // One point in and out through headers over the stack: the same computation as
  // UndistortPixels({pixel}), without its vectors.
  cv::Point2d in(pixel.x(), pixel.y()), out;
  cv::Mat in_mat(1, 1, CV_64FC2, &in), out_mat(1, 1, CV_64FC2, &out);
  const cv::Matx33d k = CameraMatx(K);
  cv::undistortPoints(in_mat, out_mat, k, DistortionHeader(distortion), cv::noArray(), k,
                      kUndistortCriteria);
  return {out.x, out.y};
}

Eigen::Vector2d Camera::DistortPixel(const Eigen::Vector2d& ideal) const {
  if (!HasDistortion()) return ideal;
  const Eigen::Vector3d ray = Backproject(ideal);
  cv::Point3d obj(ray.x(), ray.y(), 1.0);
  cv::Point2d img;
  cv::Mat obj_mat(1, 1, CV_64FC3, &obj), img_mat(1, 1, CV_64FC2, &img);
  cv::projectPoints(obj_mat, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), CameraMatx(K),
                    DistortionHeader(distortion), img_mat);
  return {img.x, img.y};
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
