#pragma once

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "foeground/core/camera.h"

namespace foeground {

struct ChessboardCalibrationOptions {
  // Inner corners of the board along its rows and columns (squares minus one): a board of
  // 10x7 squares is 9x6. Both >= 2.
  int board_cols = 9;
  int board_rows = 6;
  // Edge length of one square, millimetres. Scales the board poses only; the intrinsics do not
  // depend on it.
  double square_size_mm = 25.0;
  // Fewer usable views than this and the report says !success: three views is the minimum at
  // which focal length and principal point are separable from the board poses.
  int min_usable_images = 3;
  // Upper bound on cornerSubPix's half window, pixels. The window actually used is also capped
  // at just under half the smallest corner spacing found in the image, so it never reaches a
  // neighbouring corner.
  int max_subpix_half_window_px = 11;
  // Try cv::findChessboardCornersSB (sector-based, more robust to blur and uneven light) when the
  // classic detector fails.
  bool sector_based_fallback = true;

  // Throws std::invalid_argument naming the field.
  void Check() const;
};

enum class ChessboardDetector { kClassic, kSectorBased };

const char* ChessboardDetectorName(ChessboardDetector detector);  // "classic", "sector-based"

struct ChessboardDetection {
  bool found = false;
  // board_cols * board_rows corners, row by row, sub-pixel refined; empty when !found.
  std::vector<cv::Point2f> corners;
  ChessboardDetector detector = ChessboardDetector::kClassic;
};

// Finds the full board in an 8-bit grey or BGR image (nothing found when part of it is hidden or
// outside the image). Throws std::invalid_argument for an empty or non-8-bit image.
ChessboardDetection DetectChessboard(const cv::Mat& image,
                                     const ChessboardCalibrationOptions& options);

struct ChessboardViewError {
  std::string name;
  ChessboardDetector detector = ChessboardDetector::kClassic;
  double rms_px = 0.0;  // RMS reprojection error of this view's corners, pixels
  // Distance from the camera centre to the board origin, metres (in units of square_size_mm).
  double board_distance_m = 0.0;
};

struct RejectedImage {
  std::string name;
  std::string reason;
};

struct ChessboardCalibrationReport {
  // True when at least min_usable_images views were found and calibrateCamera succeeded;
  // `camera`, `rms_px` and `views` are meaningful only then.
  bool success = false;
  std::string failure_reason;  // set when !success
  Camera camera;               // image size, K and 5 distortion coefficients (k1 k2 p1 p2 k3)
  double rms_px = 0.0;         // RMS reprojection error over all corners of all views, pixels
  std::vector<ChessboardViewError> views;  // usable images, in input order
  std::vector<RejectedImage> rejected;     // images without the full board, in input order
};

// Calibrates from in-memory images; `names` label them in the report (same length as `images`).
// Throws std::runtime_error "<name>: ..." when the images differ in size: intrinsics only hold
// for one image size, so mixing sizes is a user error, not a view to skip.
ChessboardCalibrationReport CalibrateChessboard(const std::vector<cv::Mat>& images,
                                                const std::vector<std::string>& names,
                                                const ChessboardCalibrationOptions& options);

// Same, reading the images one at a time (so a long list does not sit in memory). Throws
// std::runtime_error "<path>: cannot read image" for a file that is not a readable image.
ChessboardCalibrationReport CalibrateChessboardFiles(const std::vector<std::string>& paths,
                                                     const ChessboardCalibrationOptions& options);

}  // namespace foeground
