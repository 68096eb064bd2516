#include "foeground/io/chessboard_calibration.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <stdexcept>
#include <utility>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace foeground {
namespace {

std::string SizeText(const cv::Size& size) {
  return std::to_string(size.width) + "x" + std::to_string(size.height);
}

std::string BoardText(const ChessboardCalibrationOptions& options) {
  return std::to_string(options.board_cols) + "x" + std::to_string(options.board_rows);
}

cv::Mat ToGray(const cv::Mat& image) {
  if (image.empty()) throw std::invalid_argument("image: is empty");
  if (image.depth() != CV_8U) throw std::invalid_argument("image: must be 8-bit");
  if (image.channels() == 1) return image;
  cv::Mat gray;
  if (image.channels() == 3) {
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  } else if (image.channels() == 4) {
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  } else {
    throw std::invalid_argument("image: must have 1, 3 or 4 channels");
  }
  return gray;
}

// cornerSubPix converges to the wrong saddle when its window reaches a neighbouring corner, which
// happens with the usual fixed 11-pixel half window on small or distant boards. Cap the window
// at 40% of the smallest spacing between grid neighbours.
int SubpixHalfWindow(const std::vector<cv::Point2f>& corners, const cv::Size& pattern,
                     int max_half_window) {
  double min_spacing = std::numeric_limits<double>::infinity();
  for (int r = 0; r < pattern.height; ++r) {
    for (int c = 0; c < pattern.width; ++c) {
      const cv::Point2f& p = corners[r * pattern.width + c];
      if (c + 1 < pattern.width) {
        min_spacing = std::min(min_spacing, cv::norm(p - corners[r * pattern.width + c + 1]));
      }
      if (r + 1 < pattern.height) {
        min_spacing = std::min(min_spacing, cv::norm(p - corners[(r + 1) * pattern.width + c]));
      }
    }
  }
  return std::clamp(static_cast<int>(0.4 * min_spacing), 2, max_half_window);
}

// Loads image i (grey) and its name.
using ImageSource = std::function<std::pair<cv::Mat, std::string>(size_t)>;

ChessboardCalibrationReport Calibrate(size_t count, const ImageSource& source,
                                      const ChessboardCalibrationOptions& options) {
  options.Check();
  const cv::Size pattern(options.board_cols, options.board_rows);
  ChessboardCalibrationReport report;
  std::vector<std::vector<cv::Point2f>> image_points;
  cv::Size image_size;
  std::string first_name;
  for (size_t i = 0; i < count; ++i) {
    const auto [image, name] = source(i);
    if (i == 0) {
      image_size = image.size();
      first_name = name;
    } else if (image.size() != image_size) {
      throw std::runtime_error(name + ": image is " + SizeText(image.size()) + " but " +
                               first_name + " is " + SizeText(image_size) +
                               "; all images must be the same size");
    }
    ChessboardDetection detection = DetectChessboard(image, options);
    if (!detection.found) {
      report.rejected.push_back(
          {name, "full " + BoardText(options) + " board not found (" +
                     (options.sector_based_fallback ? "classic and sector-based detectors"
                                                    : "classic detector") +
                     ")"});
      continue;
    }
    image_points.push_back(std::move(detection.corners));
    ChessboardViewError view;
    view.name = name;
    view.detector = detection.detector;
    report.views.push_back(view);
  }

  const int usable = static_cast<int>(image_points.size());
  if (usable < options.min_usable_images) {
    report.failure_reason = "only " + std::to_string(usable) + " of " + std::to_string(count) +
                            " images show the full " + BoardText(options) +
                            " board; need at least " + std::to_string(options.min_usable_images);
    report.views.clear();
    return report;
  }

  // Board frame: origin at the first corner, x along a row, y down the columns, z = 0.
  std::vector<cv::Point3f> board;
  for (int r = 0; r < pattern.height; ++r) {
    for (int c = 0; c < pattern.width; ++c) {
      board.emplace_back(static_cast<float>(c * options.square_size_mm),
                         static_cast<float>(r * options.square_size_mm), 0.0f);
    }
  }
  const std::vector<std::vector<cv::Point3f>> object_points(usable, board);

  cv::Mat k, d;
  std::vector<cv::Mat> rvecs, tvecs;
  try {
    // The default model (k1 k2 p1 p2 k3) is the one OpenCV's sample and the Udacity/KITTI
    // calibrations use; more iterations than the default 30 because k3 converges slowly.
    report.rms_px = cv::calibrateCamera(
        object_points, image_points, image_size, k, d, rvecs, tvecs, 0,
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, DBL_EPSILON));
  } catch (const cv::Exception& e) {
    report.failure_reason = "calibrateCamera failed: " + e.err;
    report.views.clear();
    return report;
  }

  for (int v = 0; v < usable; ++v) {
    std::vector<cv::Point2f> projected;
    cv::projectPoints(board, rvecs[v], tvecs[v], k, d, projected);
    double sum_sq = 0.0;
    for (size_t j = 0; j < projected.size(); ++j) {
      const cv::Point2f e = projected[j] - image_points[v][j];
      sum_sq += e.dot(e);
    }
    report.views[v].rms_px = std::sqrt(sum_sq / static_cast<double>(projected.size()));
    report.views[v].board_distance_m = cv::norm(tvecs[v]) / 1000.0;
  }

  Camera& camera = report.camera;
  camera.width = image_size.width;
  camera.height = image_size.height;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) camera.K(r, c) = k.at<double>(r, c);
  }
  camera.distortion.assign(d.begin<double>(), d.end<double>());
  try {
    camera.Check();
  } catch (const std::invalid_argument& e) {
    // Degenerate view sets (all boards fronto-parallel, say) can drive the solver to nonsense.
    report.failure_reason = std::string("calibration result is implausible: ") + e.what();
    return report;
  }
  if (!std::isfinite(report.rms_px)) {
    report.failure_reason = "calibration did not converge (non-finite RMS error)";
    return report;
  }
  report.success = true;
  return report;
}

}  // namespace

void ChessboardCalibrationOptions::Check() const {
  auto fail = [](const std::string& field, const std::string& why) {
    throw std::invalid_argument(field + ": " + why);
  };
  if (board_cols < 2) fail("board_cols", "must be >= 2 inner corners");
  if (board_rows < 2) fail("board_rows", "must be >= 2 inner corners");
  if (!(std::isfinite(square_size_mm) && square_size_mm > 0.0)) {
    fail("square_size_mm", "must be a finite value > 0 millimetres");
  }
  if (min_usable_images < 3) fail("min_usable_images", "must be >= 3");
  if (max_subpix_half_window_px < 2 || max_subpix_half_window_px > 50) {
    fail("max_subpix_half_window_px", "must be in [2, 50] pixels");
  }
}

const char* ChessboardDetectorName(ChessboardDetector detector) {
  return detector == ChessboardDetector::kSectorBased ? "sector-based" : "classic";
}

ChessboardDetection DetectChessboard(const cv::Mat& image,
                                     const ChessboardCalibrationOptions& options) {
  options.Check();
  const cv::Mat gray = ToGray(image);
  const cv::Size pattern(options.board_cols, options.board_rows);
  ChessboardDetection result;
  if (cv::findChessboardCorners(gray, pattern, result.corners,
                                cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
    const int half = SubpixHalfWindow(result.corners, pattern, options.max_subpix_half_window_px);
    cv::cornerSubPix(gray, result.corners, cv::Size(half, half), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 1e-3));
    result.found = true;
    result.detector = ChessboardDetector::kClassic;
    return result;
  }
  result.corners.clear();
  // The sector-based detector localises corners to sub-pixel accuracy itself; cornerSubPix
  // would not improve them.
  if (options.sector_based_fallback &&
      cv::findChessboardCornersSB(
          gray, pattern, result.corners,
          cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY)) {
    result.found = true;
    result.detector = ChessboardDetector::kSectorBased;
    return result;
  }
  result.corners.clear();
  return result;
}

ChessboardCalibrationReport CalibrateChessboard(const std::vector<cv::Mat>& images,
                                                const std::vector<std::string>& names,
                                                const ChessboardCalibrationOptions& options) {
  if (images.size() != names.size()) {
    throw std::invalid_argument("names: must have one entry per image");
  }
  return Calibrate(
      images.size(), [&](size_t i) { return std::make_pair(ToGray(images[i]), names[i]); },
      options);
}

ChessboardCalibrationReport CalibrateChessboardFiles(const std::vector<std::string>& paths,
                                                     const ChessboardCalibrationOptions& options) {
  return Calibrate(
      paths.size(),
      [&](size_t i) {
        // Checked first because imread logs its own warning for a missing file.
        std::error_code ec;
        if (!std::filesystem::is_regular_file(paths[i], ec)) {
          throw std::runtime_error(paths[i] + ": no such file");
        }
        cv::Mat image;
        try {
          image = cv::imread(paths[i], cv::IMREAD_GRAYSCALE);
        } catch (const cv::Exception&) {
          // Falls through to the empty-image error below.
        }
        if (image.empty()) throw std::runtime_error(paths[i] + ": cannot read image");
        return std::make_pair(image, paths[i]);
      },
      options);
}

}  // namespace foeground
