#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace foeground {

// A calibrated pinhole camera with optional OpenCV lens distortion, plus the two facts about
// the rig that the paper's ground-plane model needs (camera height, frame rate).
//
// Pixel conventions: (0, 0) is the centre of the top-left pixel, x right, y down (OpenCV).
// Camera frame: x right, y down, z forward (optical axis).
struct Camera {
  // Image size the intrinsics belong to, pixels. 0 = unknown (accepted, not checked).
  int width = 0;
  int height = 0;
  // Intrinsic matrix [fx s cx; 0 fy cy; 0 0 1], pixels.
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  // OpenCV distortion coefficients (k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4 [tx ty]]]]); empty or
  // all zero = no distortion. Length must be 0, 4, 5, 8, 12 or 14.
  std::vector<double> distortion;
  // Height of the optical centre above the road, metres (optional in a calibration file).
  std::optional<double> camera_height_m;
  // Frame rate of the footage, frames per second (optional in a calibration file).
  std::optional<double> fps;

  double fx() const { return K(0, 0); }
  double fy() const { return K(1, 1); }
  double cx() const { return K(0, 2); }
  double cy() const { return K(1, 2); }

  // Throws std::invalid_argument naming the offending field when a value is impossible:
  // non-finite entries, non-positive focal lengths, wrong distortion length, non-positive
  // height or fps, principal point far outside the image.
  void Check() const;

  bool HasDistortion() const;

  // Maps observed (distorted) pixels to ideal pinhole pixels with the same K.
  std::vector<Eigen::Vector2d> UndistortPixels(const std::vector<Eigen::Vector2d>& pixels) const;
  Eigen::Vector2d UndistortPixel(const Eigen::Vector2d& pixel) const;
  // Maps ideal pinhole pixels back to observed (distorted) pixels.
  Eigen::Vector2d DistortPixel(const Eigen::Vector2d& ideal) const;

  // Unit-free ray direction K^-1 [u v 1]^T of an ideal (undistorted) pixel.
  Eigen::Vector3d Backproject(const Eigen::Vector2d& ideal) const;
  // Projection of a point in the camera frame (z > 0) to an ideal pixel.
  Eigen::Vector2d Project(const Eigen::Vector3d& point_camera) const;

  cv::Mat CvCameraMatrix() const;
  cv::Mat CvDistortion() const;

  // The documented stand-in used when no calibration is given: focal length = image width
  // (a horizontal field of view of about 53 degrees, typical of dash cameras), principal point
  // at the image centre, no distortion, no height, no fps.
  static Camera Approximate(int width, int height);
};

}  // namespace foeground
