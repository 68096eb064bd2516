#pragma once

#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "foeground/core/camera.h"

namespace foeground {

struct CalibrationLoadOptions {
  // Which KITTI camera's P_rect_XX / S_rect_XX to use: two digits, "00".."03" in KITTI raw
  // ("02" is the left colour camera the paper's KITTI experiments use).
  std::string kitti_camera = "02";

  // Throws std::invalid_argument naming the field.
  void Check() const;
};

enum class CalibrationFormat {
  kOpenCv,         // cv::FileStorage YAML or XML as written by OpenCV's calibration sample
  kKitti,          // KITTI raw calib_cam_to_cam.txt (rectified projection matrices)
  kRosCameraInfo,  // ROS camera_info YAML (camera_calibration / camera_info_manager)
};

// "OpenCV", "KITTI" or "ROS camera_info", for messages.
const char* CalibrationFormatName(CalibrationFormat format);

struct LoadedCalibration {
  Camera camera;
  CalibrationFormat format = CalibrationFormat::kOpenCv;
};

// Reads a calibration file, detecting its format from the content (never from the extension).
// The returned camera has passed Camera::Check() and has a known image size.
//
// Throws std::invalid_argument when `options` is invalid, and std::runtime_error with a one-line
// what() that starts with "<path>: " for everything wrong with the file (missing, unreadable,
// unrecognised, missing or mistyped key, impossible value), or with "<path>:<line>: " for a
// syntax error at that line. YAML (OpenCV's and ROS's) is read by yaml::Parse
// (io/yaml_reader.h), XML by cv::FileStorage after a well-formedness check.
LoadedCalibration LoadCalibration(const std::string& path,
                                  const CalibrationLoadOptions& options = {});

// LoadCalibration on bytes already in memory: the same detection, parsers and checks, with
// `name` in place of the path in messages ("<name>: ..."). It exists so that callers holding
// the text (a fuzzer, a message from another process) need no temporary file.
LoadedCalibration ParseCalibration(const std::string& text, const std::string& name,
                                   const CalibrationLoadOptions& options = {});

// Throws std::runtime_error "<calib_name>: calibration is for WxH images but <input_name> is
// WxH" when `camera` has a known image size other than `frame_size`: the intrinsics of another
// resolution would put every ray (and so FOE, road and speed) in the wrong place.
void CheckCalibrationSize(const Camera& camera, const std::string& calib_name, cv::Size frame_size,
                          const std::string& input_name);

// Writes `camera` as the OpenCV FileStorage file LoadCalibration reads: image_width,
// image_height, camera_matrix, distortion_coefficients (five zeros when the camera has none, as
// OpenCV's sample does), camera_height and fps when set, avg_reprojection_error when `rms_px`
// is given. XML when `path` ends in ".xml", YAML otherwise. Each line of `comment` is written
// as a comment at the top of the file (FileStorage keeps comments out of the data).
//
// The file is written under a temporary name in the same folder and renamed into place, so a
// reader never sees a half-written file and a failed write leaves an existing file untouched.
// Throws std::invalid_argument when the camera fails Camera::Check() or rms_px is not a finite
// value >= 0, std::runtime_error "<path>: ..." when the file cannot be written.
void SaveOpenCvCalibration(const std::string& path, const Camera& camera,
                           std::optional<double> rms_px = std::nullopt,
                           const std::string& comment = "");

}  // namespace foeground
