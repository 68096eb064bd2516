#include "foeground/io/chessboard_calibration.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace foeground {
namespace {

// The synthetic rig: a 640x480 camera with unequal focal lengths and an off-centre principal
// point, so a solver that assumed square pixels or a centred principal point would fail.
constexpr int kWidth = 640;
constexpr int kHeight = 480;
constexpr double kFx = 610.0;
constexpr double kFy = 603.0;
constexpr double kCx = 331.5;
constexpr double kCy = 236.25;

// Board texture: 10x7 squares (9x6 inner corners) of kSquarePx pixels with a white margin of
// one square, which the classic detector needs around the outer squares.
constexpr int kSquarePx = 40;
constexpr int kSquares[2] = {10, 7};
constexpr double kSquareMm = 30.0;

cv::Mat BoardTexture() {
  cv::Mat t(kSquarePx * (kSquares[1] + 2), kSquarePx * (kSquares[0] + 2), CV_8U, cv::Scalar(255));
  for (int r = 0; r < kSquares[1]; ++r) {
    for (int c = 0; c < kSquares[0]; ++c) {
      if ((r + c) % 2 == 0) {
        t(cv::Rect((c + 1) * kSquarePx, (r + 1) * kSquarePx, kSquarePx, kSquarePx)).setTo(0);
      }
    }
  }
  return t;
}

cv::Matx33d TrueK() { return {kFx, 0, kCx, 0, kFy, kCy, 0, 0, 1}; }

// Texture pixel -> board plane (mm), origin at the first inner corner. Pixel centres are at
// integer coordinates, so the square edges lie half a pixel before each multiple of kSquarePx.
cv::Matx33d TextureToBoard() {
  const double mm_per_px = kSquareMm / kSquarePx;
  const double origin = 2 * kSquarePx - 0.5;
  return {mm_per_px, 0, -origin * mm_per_px, 0, mm_per_px, -origin * mm_per_px, 0, 0, 1};
}

struct Pose {
  cv::Matx33d r;
  cv::Vec3d t;  // mm
};

// A board tilted by (ax, ay, az) radians whose inner-corner centre sits at `centre_camera` (mm).
Pose MakePose(double ax, double ay, double az, const cv::Vec3d& centre_camera) {
  cv::Matx33d r;
  cv::Rodrigues(cv::Vec3d(ax, ay, az), r);
  const cv::Vec3d board_centre(4 * kSquareMm, 2.5 * kSquareMm, 0);
  return {r, centre_camera - r * board_centre};
}

// Homography from the texture to the image for a pose: K [r1 r2 t] A.
cv::Matx33d TextureToImage(const Pose& pose) {
  cv::Matx33d rt;
  for (int i = 0; i < 3; ++i) {
    rt(i, 0) = pose.r(i, 0);
    rt(i, 1) = pose.r(i, 1);
    rt(i, 2) = pose.t[i];
  }
  return TrueK() * rt * TextureToBoard();
}

cv::Mat Render(const Pose& pose, int seed) {
  static const cv::Mat texture = BoardTexture();
  cv::Mat image;
  cv::warpPerspective(texture, image, cv::Mat(TextureToImage(pose)), cv::Size(kWidth, kHeight),
                      cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(110));
  // Lens blur and sensor noise keep the corners from being perfect step edges.
  cv::GaussianBlur(image, image, cv::Size(0, 0), 0.8);
  cv::Mat noise(image.size(), CV_16S);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, 2.0);
  cv::Mat noisy;
  image.convertTo(noisy, CV_16S);
  noisy += noise;
  noisy.convertTo(image, CV_8U);
  return image;
}

std::vector<Pose> Poses() {
  return {
      MakePose(0.35, 0.0, 0.0, {0, 0, 520}),      MakePose(-0.35, 0.0, 0.1, {10, 0, 540}),
      MakePose(0.0, 0.40, 0.0, {0, 10, 560}),     MakePose(0.0, -0.40, -0.1, {-10, 0, 530}),
      MakePose(0.25, 0.30, 0.3, {40, 30, 600}),   MakePose(-0.25, -0.30, -0.3, {-40, -30, 600}),
      MakePose(0.30, -0.25, 0.5, {-30, 20, 580}), MakePose(-0.30, 0.25, -0.5, {30, -20, 580}),
  };
}

ChessboardCalibrationOptions Options() {
  ChessboardCalibrationOptions o;
  o.board_cols = 9;
  o.board_rows = 6;
  o.square_size_mm = kSquareMm;
  return o;
}

TEST(DetectChessboard, FindsTrueCornersToSubPixelAccuracy) {
  const Pose pose = Poses()[4];
  const ChessboardDetection d = DetectChessboard(Render(pose, 1), Options());
  ASSERT_TRUE(d.found);
  ASSERT_EQ(d.corners.size(), 54u);
  EXPECT_EQ(d.detector, ChessboardDetector::kClassic);
  // Every true corner has a detected corner within 0.15 px: an order of magnitude below the
  // 0.85 px RMS of a real calibration, and far below the 30 px square size, so a mis-ordered or
  // shifted grid cannot pass.
  const cv::Matx33d h =
      TrueK() * cv::Matx33d(pose.r(0, 0), pose.r(0, 1), pose.t[0], pose.r(1, 0), pose.r(1, 1),
                            pose.t[1], pose.r(2, 0), pose.r(2, 1), pose.t[2]);
  double worst = 0.0;
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 9; ++c) {
      const cv::Vec3d p = h * cv::Vec3d(c * kSquareMm, r * kSquareMm, 1.0);
      const cv::Point2f truth(static_cast<float>(p[0] / p[2]), static_cast<float>(p[1] / p[2]));
      double best = 1e9;
      for (const cv::Point2f& q : d.corners) best = std::min(best, cv::norm(q - truth));
      worst = std::max(worst, best);
    }
  }
  EXPECT_LT(worst, 0.15);
}

TEST(DetectChessboard, ImageWithoutBoardIsNotFound) {
  cv::Mat image(kHeight, kWidth, CV_8U);
  cv::RNG rng(7);
  rng.fill(image, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 3.0);
  EXPECT_FALSE(DetectChessboard(image, Options()).found);
}

TEST(DetectChessboard, RejectsUnsupportedImages) {
  EXPECT_THROW(DetectChessboard(cv::Mat(), Options()), std::invalid_argument);
  EXPECT_THROW(DetectChessboard(cv::Mat(10, 10, CV_32F, cv::Scalar(0)), Options()),
               std::invalid_argument);
}

TEST(CalibrateChessboard, RecoversKnownIntrinsicsAndRejectsBoardlessImage) {
  std::vector<cv::Mat> images;
  std::vector<std::string> names;
  const std::vector<Pose> poses = Poses();
  for (size_t i = 0; i < poses.size(); ++i) {
    images.push_back(Render(poses[i], static_cast<int>(i) + 10));
    names.push_back("view" + std::to_string(i) + ".png");
    if (i == 3) {
      // A board that leaves the image (shifted 250 mm sideways): part of it is cut off.
      images.push_back(Render(MakePose(0.1, 0.1, 0.0, {250, 0, 520}), 99));
      names.push_back("cut_off.png");
    }
  }
  images.push_back(cv::Mat(kHeight, kWidth, CV_8U, cv::Scalar(128)));
  names.push_back("blank.png");

  const ChessboardCalibrationReport report = CalibrateChessboard(images, names, Options());
  ASSERT_TRUE(report.success) << report.failure_reason;
  ASSERT_EQ(report.rejected.size(), 2u);
  EXPECT_EQ(report.rejected[0].name, "cut_off.png");
  EXPECT_EQ(report.rejected[1].name, "blank.png");
  EXPECT_NE(report.rejected[1].reason.find("9x6 board not found"), std::string::npos);
  ASSERT_EQ(report.views.size(), poses.size());
  EXPECT_EQ(report.views[4].name, "view4.png");

  // Corners are good to ~0.1 px and eight views tilted by up to 0.4 rad constrain the
  // intrinsics to a few tenths of a percent; 1% (6 px in focal length, 3-6 px in the principal
  // point) leaves margin for noise while catching a solver that fixed the aspect ratio (1.2%
  // off here) or the principal point at the centre (11 px off in cx).
  const Camera& c = report.camera;
  EXPECT_NEAR(c.fx(), kFx, 0.01 * kFx);
  EXPECT_NEAR(c.fy(), kFy, 0.01 * kFy);
  EXPECT_NEAR(c.cx(), kCx, 0.01 * kWidth);
  EXPECT_NEAR(c.cy(), kCy, 0.01 * kHeight);
  EXPECT_EQ(c.width, kWidth);
  EXPECT_EQ(c.height, kHeight);
  ASSERT_EQ(c.distortion.size(), 5u);
  // The renderer is a pure pinhole: k1 must come out small.
  EXPECT_LT(std::abs(c.distortion[0]), 0.05);
  EXPECT_LT(report.rms_px, 0.2);
  for (const ChessboardViewError& v : report.views) {
    EXPECT_LT(v.rms_px, 0.3) << v.name;
    // Board centres were placed 520-620 mm away; the origin corner is within ~200 mm of that.
    EXPECT_GT(v.board_distance_m, 0.35) << v.name;
    EXPECT_LT(v.board_distance_m, 0.8) << v.name;
  }
}

TEST(CalibrateChessboard, TooFewUsableImagesIsAFailedReport) {
  const std::vector<Pose> poses = Poses();
  const std::vector<cv::Mat> images = {Render(poses[0], 1), Render(poses[1], 2),
                                       cv::Mat(kHeight, kWidth, CV_8U, cv::Scalar(0))};
  const ChessboardCalibrationReport report =
      CalibrateChessboard(images, {"a", "b", "dark"}, Options());
  EXPECT_FALSE(report.success);
  EXPECT_NE(report.failure_reason.find("only 2 of 3 images"), std::string::npos)
      << report.failure_reason;
  ASSERT_EQ(report.rejected.size(), 1u);
  EXPECT_EQ(report.rejected[0].name, "dark");
}

TEST(CalibrateChessboard, MixedImageSizesAreAnError) {
  const std::vector<Pose> poses = Poses();
  cv::Mat larger;
  cv::copyMakeBorder(Render(poses[1], 2), larger, 0, 1, 0, 1, cv::BORDER_REPLICATE);
  try {
    CalibrateChessboard({Render(poses[0], 1), larger, Render(poses[2], 3)}, {"a", "b", "c"},
                        Options());
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "b: image is 641x481 but a is 640x480; all images must be the same size");
  }
}

TEST(CalibrateChessboard, MissingOrUnreadableFileIsAnError) {
  try {
    CalibrateChessboardFiles({"/nonexistent/board.png"}, Options());
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/board.png: no such file");
  }
  const std::string not_image = std::string(FOEGROUND_BINARY_DIR) + "/CMakeCache.txt";
  try {
    CalibrateChessboardFiles({not_image}, Options());
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), not_image + ": cannot read image");
  }
}

TEST(ChessboardCalibrationOptions, CheckNamesTheField) {
  auto message = [](const ChessboardCalibrationOptions& o) {
    try {
      o.Check();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  ChessboardCalibrationOptions o;
  EXPECT_EQ(message(o), "accepted");
  o.board_cols = 1;
  EXPECT_EQ(message(o).rfind("board_cols:", 0), 0u);
  o = {};
  o.board_rows = 0;
  EXPECT_EQ(message(o).rfind("board_rows:", 0), 0u);
  o = {};
  o.square_size_mm = std::nan("");
  EXPECT_EQ(message(o).rfind("square_size_mm:", 0), 0u);
  o = {};
  o.min_usable_images = 2;
  EXPECT_EQ(message(o).rfind("min_usable_images:", 0), 0u);
  o = {};
  o.max_subpix_half_window_px = 1;
  EXPECT_EQ(message(o).rfind("max_subpix_half_window_px:", 0), 0u);
}

}  // namespace
}  // namespace foeground
