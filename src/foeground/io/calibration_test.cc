#include "foeground/io/calibration.h"

#include <unistd.h>

#include <cctype>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "foeground/io/file_size_limit.h"

namespace foeground {
namespace {

namespace fs = std::filesystem;

// A fresh folder per test; fixtures are written here rather than shipped so each test shows the
// exact bytes it parses.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = fs::temp_directory_path() /
            ("foeground_calibration_test_" + std::to_string(getpid()) + "_" + std::to_string(rd()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  std::string Write(const std::string& name, const std::string& content) const {
    const fs::path p = path_ / name;
    std::ofstream(p, std::ios::binary) << content;
    return p.string();
  }
  std::string Path(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << path;
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// ---- The KITTI 2011_09_30 camera 02 (rectified), in all three formats. -----------------------

// Lines copied from KITTI raw 2011_09_30/calib_cam_to_cam.txt (camera 02). Camera 00 uses the
// 2011_09_26 drive's rectified numbers instead of this drive's: in a real file all rectified
// cameras share one K, so the camera selection would not be observable.
constexpr char kKittiCamToCam[] =
    "calib_time: 09-Jan-2012 13:59:33\n"
    "corner_dist: 9.950000e-02\n"
    "S_00: 1.392000e+03 5.120000e+02\n"
    "K_00: 9.786977e+02 0.000000e+00 6.900000e+02 0.000000e+00 9.717435e+02 2.497222e+02 "
    "0.000000e+00 0.000000e+00 1.000000e+00\n"
    "D_00: -3.792567e-01 2.121203e-01 9.182571e-04 1.911304e-03 -7.605535e-02\n"
    "S_rect_00: 1.242000e+03 3.750000e+02\n"
    "P_rect_00: 7.215377e+02 0.000000e+00 6.095593e+02 0.000000e+00 0.000000e+00 7.215377e+02 "
    "1.728540e+02 0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n"
    "S_02: 1.392000e+03 5.120000e+02\n"
    "K_02: 9.591977e+02 0.000000e+00 6.944383e+02 0.000000e+00 9.529324e+02 2.416793e+02 "
    "0.000000e+00 0.000000e+00 1.000000e+00\n"
    "D_02: -3.725637e-01 1.979803e-01 1.799970e-04 1.250593e-03 -6.608481e-02\n"
    "R_02: 9.999805e-01 -4.971067e-03 -3.793081e-03 4.954076e-03 9.999777e-01 -4.475856e-03 "
    "3.815246e-03 4.456977e-03 9.999828e-01\n"
    "T_02: 6.030222e-02 -1.293125e-03 5.900421e-03\n"
    "S_rect_02: 1.226000e+03 3.700000e+02\n"
    "R_rect_02: 9.999019e-01 1.307921e-02 -5.015634e-03 -1.307809e-02 9.999144e-01 2.561203e-04 "
    "5.018555e-03 -1.905003e-04 9.999874e-01\n"
    "P_rect_02: 7.070912e+02 0.000000e+00 6.018873e+02 4.688783e+01 0.000000e+00 7.070912e+02 "
    "1.831104e+02 1.178601e-01 0.000000e+00 0.000000e+00 1.000000e+00 6.203223e-03\n";

constexpr char kKittiOpenCvYaml[] = R"(%YAML:1.0
---
image_width: 1226
image_height: 370
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 7.0709120000000000e+02, 0., 6.0188730000000000e+02, 0.,
       7.0709120000000000e+02, 1.8311040000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
)";

constexpr char kKittiRos[] = R"(image_width: 1226
image_height: 370
camera_name: kitti_image_02
camera_matrix:
  rows: 3
  cols: 3
  data: [707.0912, 0, 601.8873, 0, 707.0912, 183.1104, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0, 0, 0, 0, 0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [707.0912, 0, 601.8873, 46.88783, 0, 707.0912, 183.1104, 0.1178601, 0, 0, 1, 0.006203223]
)";

// ---- A distorted camera (Udacity-like) in OpenCV YAML, OpenCV XML and ROS. -------------------

// As OpenCV's samples/cpp/calibration.cpp writes it (5x1 distortion column).
constexpr char kDistortedYaml[] = R"(%YAML:1.0
---
calibration_time: "Sat 01 Jan 2022 10:00:00 AM UTC"
nr_of_frames: 17
image_width: 1280
image_height: 720
board_width: 9
board_height: 6
square_size: 1.
flags: 0
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.1572500000000000e+03, 0., 6.6612500000000000e+02, 0.,
       1.1525000000000000e+03, 3.8975000000000000e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 5
   cols: 1
   dt: d
   data: [ -2.3800000000000000e-01, -8.5000000000000006e-02,
       -8.0000000000000004e-04, -1.0000000000000000e-04,
       1.0600000000000000e-01 ]
avg_reprojection_error: 8.5e-01
camera_height: 1.4
fps: 25.
)";

// Same camera, 1x5 distortion row, as the XML variant of the sample writes it.
constexpr char kDistortedXml[] = R"(<?xml version="1.0"?>
<opencv_storage>
<calibration_time>"Sat 01 Jan 2022 10:00:00 AM UTC"</calibration_time>
<image_width>1280</image_width>
<image_height>720</image_height>
<camera_matrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    1.15725e+03 0. 6.66125e+02 0. 1.1525e+03 3.8975e+02 0. 0. 1.</data></camera_matrix>
<distortion_coefficients type_id="opencv-matrix">
  <rows>1</rows>
  <cols>5</cols>
  <dt>d</dt>
  <data>
    -2.38e-01 -8.5e-02 -8.0e-04 -1.0e-04 1.06e-01</data></distortion_coefficients>
<camera_height>1.4</camera_height>
<fps>25.</fps>
</opencv_storage>
)";

// As ROS camera_calibration writes ost.yaml: no %YAML directive, data wrapped over lines.
constexpr char kDistortedRos[] = R"(image_width: 1280
image_height: 720
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [1157.25, 0.00000, 666.125,
         0.00000, 1152.5, 389.75,
         0.00000, 0.00000, 1.00000]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.238, -0.085, -0.0008, -0.0001, 0.106]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.00000, 0.00000, 0.00000,
         0.00000, 1.00000, 0.00000,
         0.00000, 0.00000, 1.00000]
projection_matrix:
  rows: 3
  cols: 4
  data: [1100.0, 0.00000, 660.0, 0.00000,
         0.00000, 1100.0, 390.0, 0.00000,
         0.00000, 0.00000, 1.00000, 0.00000]
)";

void ExpectSameK(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-9) << "\n" << a << "\nvs\n" << b;
}

Eigen::Matrix3d KittiK() {
  Eigen::Matrix3d k;
  k << 707.0912, 0, 601.8873, 0, 707.0912, 183.1104, 0, 0, 1;
  return k;
}

TEST(LoadCalibration, KittiCameraInAllFormatsGivesSameCamera) {
  TempDir dir;
  const LoadedCalibration kitti =
      LoadCalibration(dir.Write("calib_cam_to_cam.txt", kKittiCamToCam));
  const LoadedCalibration yaml = LoadCalibration(dir.Write("a.yaml", kKittiOpenCvYaml));
  const LoadedCalibration ros = LoadCalibration(dir.Write("b.yaml", kKittiRos));
  EXPECT_EQ(kitti.format, CalibrationFormat::kKitti);
  EXPECT_EQ(yaml.format, CalibrationFormat::kOpenCv);
  EXPECT_EQ(ros.format, CalibrationFormat::kRosCameraInfo);
  for (const LoadedCalibration* c : {&kitti, &yaml, &ros}) {
    SCOPED_TRACE(CalibrationFormatName(c->format));
    ExpectSameK(c->camera.K, KittiK());
    EXPECT_EQ(c->camera.width, 1226);
    EXPECT_EQ(c->camera.height, 370);
    // KITTI images are rectified: no coefficients at all; the others spell out zeros.
    EXPECT_FALSE(c->camera.HasDistortion());
    EXPECT_FALSE(c->camera.camera_height_m.has_value());
  }
  EXPECT_TRUE(kitti.camera.distortion.empty());
}

TEST(LoadCalibration, DistortedCameraInOpenCvYamlXmlAndRosGivesSameCamera) {
  TempDir dir;
  const LoadedCalibration yaml = LoadCalibration(dir.Write("c.yaml", kDistortedYaml));
  const LoadedCalibration xml = LoadCalibration(dir.Write("c.xml", kDistortedXml));
  const LoadedCalibration ros = LoadCalibration(dir.Write("ost.yaml", kDistortedRos));
  EXPECT_EQ(yaml.format, CalibrationFormat::kOpenCv);
  EXPECT_EQ(xml.format, CalibrationFormat::kOpenCv);
  EXPECT_EQ(ros.format, CalibrationFormat::kRosCameraInfo);
  Eigen::Matrix3d k;
  k << 1157.25, 0, 666.125, 0, 1152.5, 389.75, 0, 0, 1;
  const std::vector<double> d = {-0.238, -0.085, -0.0008, -0.0001, 0.106};
  for (const LoadedCalibration* c : {&yaml, &xml, &ros}) {
    SCOPED_TRACE(CalibrationFormatName(c->format));
    ExpectSameK(c->camera.K, k);
    ASSERT_EQ(c->camera.distortion.size(), d.size());
    for (size_t i = 0; i < d.size(); ++i) EXPECT_NEAR(c->camera.distortion[i], d[i], 1e-12);
    EXPECT_EQ(c->camera.width, 1280);
    EXPECT_EQ(c->camera.height, 720);
  }
  ASSERT_TRUE(yaml.camera.camera_height_m && xml.camera.camera_height_m);
  EXPECT_DOUBLE_EQ(*yaml.camera.camera_height_m, 1.4);
  EXPECT_DOUBLE_EQ(*xml.camera.fps, 25.0);
  EXPECT_FALSE(ros.camera.fps.has_value());
}

TEST(LoadCalibration, DetectsFormatByContentNotExtension) {
  TempDir dir;
  EXPECT_EQ(LoadCalibration(dir.Write("kitti.yaml", kKittiCamToCam)).format,
            CalibrationFormat::kKitti);
  EXPECT_EQ(LoadCalibration(dir.Write("opencv.txt", kDistortedYaml)).format,
            CalibrationFormat::kOpenCv);
  EXPECT_EQ(LoadCalibration(dir.Write("opencv.yaml", kDistortedXml)).format,
            CalibrationFormat::kOpenCv);
  EXPECT_EQ(LoadCalibration(dir.Write("ros.xml", kDistortedRos)).format,
            CalibrationFormat::kRosCameraInfo);
  // An OpenCV YAML whose %YAML line was lost still carries its opencv-matrix tags.
  std::string headerless = kDistortedYaml;
  headerless.erase(0, headerless.find("calibration_time"));
  EXPECT_EQ(LoadCalibration(dir.Write("headerless", headerless)).format,
            CalibrationFormat::kOpenCv);
}

TEST(LoadCalibration, RosBlockSequencesAndCrLfAreRead) {
  TempDir dir;
  std::string ros =
      "image_width: 1280\r\nimage_height: 720\r\ncamera_name: 'cam one'\r\n"
      "camera_matrix:\r\n  rows: 3\r\n  cols: 3\r\n  data:\r\n";
  for (double v : {1157.25, 0.0, 666.125, 0.0, 1152.5, 389.75, 0.0, 0.0, 1.0}) {
    std::ostringstream line;
    line << "    - " << v << "\r\n";
    ros += line.str();
  }
  ros +=
      "distortion_model: rational_polynomial\r\ndistortion_coefficients:\r\n  rows: 1\r\n"
      "  cols: 8\r\n  data: [-0.2, 0.01, 0, 0, 0, 0.1, 0, 0]\r\n";
  const LoadedCalibration c = LoadCalibration(dir.Write("crlf.yaml", ros));
  EXPECT_DOUBLE_EQ(c.camera.fx(), 1157.25);
  EXPECT_DOUBLE_EQ(c.camera.cy(), 389.75);
  EXPECT_EQ(c.camera.distortion.size(), 8u);
  EXPECT_DOUBLE_EQ(c.camera.distortion[5], 0.1);
}

TEST(LoadCalibration, KittiCameraOptionSelectsTheMatrix) {
  TempDir dir;
  const std::string path = dir.Write("calib_cam_to_cam.txt", kKittiCamToCam);
  CalibrationLoadOptions options;
  options.kitti_camera = "00";
  const Camera c00 = LoadCalibration(path, options).camera;
  options.kitti_camera = "02";
  const Camera c02 = LoadCalibration(path, options).camera;
  EXPECT_DOUBLE_EQ(c00.fx(), 721.5377);
  EXPECT_DOUBLE_EQ(c00.cx(), 609.5593);
  EXPECT_EQ(c00.width, 1242);
  ExpectSameK(c02.K, KittiK());
  EXPECT_EQ(c02.width, 1226);

  options.kitti_camera = "03";
  try {
    LoadCalibration(path, options);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": missing key P_rect_03"), std::string::npos)
        << e.what();
  }
}

TEST(LoadCalibration, InvalidOptionsAreRejectedNamingTheField) {
  TempDir dir;
  const std::string path = dir.Write("calib_cam_to_cam.txt", kKittiCamToCam);
  for (const char* bad : {"2", "002", "0a", ""}) {
    CalibrationLoadOptions options;
    options.kitti_camera = bad;
    try {
      LoadCalibration(path, options);
      FAIL() << "accepted kitti_camera '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("kitti_camera"), std::string::npos);
    }
  }
}

// Replaces the first occurrence of `from` in `text`; the test fails if there is none, so a
// fixture edit cannot silently turn a bad-file case into a good file.
std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "fixture lacks '" << from << "'";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// kDistortedYaml with its camera_matrix or distortion_coefficients block replaced.
std::string WithYamlMatrix(const std::string& key, const std::string& next_key, int rows, int cols,
                           const std::string& data) {
  std::string text = kDistortedYaml;
  const size_t begin = text.find(key + ": !!opencv-matrix");
  const size_t end = text.find(next_key + ":", begin);
  EXPECT_TRUE(begin != std::string::npos && end != std::string::npos) << key;
  text.replace(begin, end - begin,
               key + ": !!opencv-matrix\n   rows: " + std::to_string(rows) + "\n   cols: " +
                   std::to_string(cols) + "\n   dt: d\n   data: [ " + data + " ]\n");
  return text;
}
std::string WithK(int rows, int cols, const std::string& data) {
  return WithYamlMatrix("camera_matrix", "distortion_coefficients", rows, cols, data);
}
std::string WithD(int rows, int cols, const std::string& data) {
  return WithYamlMatrix("distortion_coefficients", "avg_reprojection_error", rows, cols, data);
}

// "<path>: ..." or, for an error at a line, "<path>:<line>: ...".
bool NamesThePath(const std::string& what, const std::string& path) {
  if (what.rfind(path + ": ", 0) == 0) return true;
  if (what.rfind(path + ":", 0) != 0) return false;
  const size_t digits = path.size() + 1;
  size_t i = digits;
  while (i < what.size() && std::isdigit(static_cast<unsigned char>(what[i]))) ++i;
  return i > digits && what.compare(i, 2, ": ") == 0;
}

struct BadFile {
  std::string name;      // test case label, also the file name
  std::string content;   // the file's bytes
  std::string expected;  // must appear in what() after "<path>: "
};

TEST(LoadCalibration, BadFilesGiveOneLineErrorsNamingPathAndField) {
  const std::vector<BadFile> cases = {
      {"garbage.bin", std::string("\x00\x01\x02garbage\xff\xfe", 12), "not a recognised"},
      {"prose.txt", "hello world\nthis is not a calibration\n", "not a recognised"},
      {"empty.yaml", "", "file is empty"},
      {"k2x3.yaml", WithK(2, 3, "1., 0., 2., 0., 1., 2."), "camera_matrix is not 3x3 (got 2x3)"},
      {"kcount.yaml", WithK(3, 3, "1., 0., 2., 0., 1., 2., 0., 1."),
       "camera_matrix: data has 8 values but the matrix is 3x3"},
      {"kstring.yaml", WithK(3, 3, "1., abc, 2., 0., 1., 2., 0., 0., 1."),
       "camera_matrix: data[1] is not a number (got a string)"},
      {"negative_fx.yaml", Replace(kDistortedYaml, "1.1572500000000000e+03", "-1157.25"),
       "camera_matrix: fx must be > 0"},
      {"nan.yaml", Replace(kDistortedYaml, "1.1525000000000000e+03", ".nan"),
       "camera_matrix: contains a non-finite value"},
      {"width_string.yaml", Replace(kDistortedYaml, "image_width: 1280", "image_width: wide"),
       "image_width must be an integer (got a string)"},
      {"width_real.yaml", Replace(kDistortedYaml, "image_width: 1280", "image_width: 1280.5"),
       "image_width must be an integer (got a real number)"},
      {"no_height.yaml", Replace(kDistortedYaml, "image_height: 720\n", ""),
       "missing key image_height"},
      {"no_k.xml",
       Replace(Replace(kDistortedXml, "<camera_matrix ", "<camera_matrox "), "</camera_matrix>",
               "</camera_matrox>"),
       "missing key camera_matrix"},
      {"tall.yaml", Replace(kDistortedYaml, "camera_height: 1.4", "camera_height: 120."),
       "camera_height: absurd"},
      {"negative_height.xml", Replace(kDistortedXml, "<camera_height>1.4<", "<camera_height>-1.4<"),
       "camera_height: must be a finite value > 0"},
      {"height_string.yaml", Replace(kDistortedYaml, "camera_height: 1.4", "camera_height: tall"),
       "camera_height must be a number"},
      {"fps_zero.yaml", Replace(kDistortedYaml, "fps: 25.", "fps: 0"), "fps: must be"},
      {"d2x3.yaml", WithD(2, 3, "1., 2., 3., 4., 5., 6."),
       "distortion_coefficients must be 1xN or Nx1 (got 2x3)"},
      {"d3.yaml", WithD(3, 1, "-0.2, 0.01, 0."), "distortion_coefficients: length must be"},
      {"dup.yaml",
       Replace(kDistortedYaml, "image_width: 1280\n", "image_width: 1280\nimage_width: 640\n"),
       "duplicate key image_width"},
      {"syntax.yaml", Replace(kDistortedYaml, "0., 0., 1. ]", "0., 0., 1. "),
       ":17: a line inside '[' must be indented more than its key"},
      {"syntax.xml", Replace(kDistortedXml, "</camera_matrix>", "</camera_matrx>"),
       ":11: malformed XML (</camera_matrx> does not match)"},
      {"top_seq.yaml", "%YAML:1.0\n- 1\n- 2\n",
       ":2: the top level must be key: value pairs, not a sequence"},
      {"empty_doc.yaml", "%YAML:1.0\n---\n# nothing\n", "no key: value pairs"},
      {"tab.yaml", Replace(kDistortedYaml, "   rows: 3", "\trows: 3"), ":12: tab character"},
      {"no_space.yaml", Replace(kDistortedYaml, "image_width: 1280", "image_width:1280"),
       ":5: expected a space after ':'"},
      {"missing_colon.yaml", Replace(kDistortedYaml, "image_width: 1280", "image_width 1280"),
       ":5: expected ':' after key"},
      {"nested_dup.yaml", Replace(kDistortedYaml, "   cols: 3\n", "   cols: 3\n   cols: 3\n"),
       ":14: duplicate key cols"},
      {"nested_dup.xml", Replace(kDistortedXml, "<cols>3</cols>", "<cols>3</cols><cols>3</cols>"),
       "duplicate key cols"},
      {"octal.yaml", Replace(kDistortedYaml, "image_width: 1280", "image_width: 01280"),
       ":5: '01280': a leading zero is ambiguous"},
      {"anchor.yaml", Replace(kDistortedYaml, "fps: 25.", "fps: &f 25."), ":26: anchors"},
      // Found by fuzz/calibration_opencv_fuzzer: OpenCV's parser throws std::length_error (now
      // our reader's plain syntax error).
      {"length_error.yaml", "%YAML:1.0\n s:3\n :", ":2: expected a space after ':'"},
      // Found by fuzz/calibration_opencv_fuzzer: OpenCV's XML reader dereferences NULL.
      {"cut_header.xml", "<?xml p=", ":1: malformed XML (unquoted attribute)"},
      {"nul.xml", std::string("<?xml o=\0?><a/>", 15), "NUL byte"},
      {"bare_attr.xml", "<?xml o=?><a/>", "malformed XML (unquoted attribute)"},
      {"cut.xml", std::string(kDistortedXml).substr(0, 300), "malformed XML"},
      {"unquoted.xml", "<?xml version=\"1.0\"?>\n<opencv_storage a=1></opencv_storage>",
       ":2: malformed XML (unquoted attribute)"},
      {"kitti_missing.txt", Replace(kKittiCamToCam, "P_rect_02:", "P_rect_12:"),
       "missing key P_rect_02 (file has P_rect_00, P_rect_12)"},
      {"kitti_no_size.txt", Replace(kKittiCamToCam, "S_rect_02:", "S_rect_12:"),
       "missing key S_rect_02 (file has S_rect_00, S_rect_12)"},
      {"kitti_short.txt", Replace(kKittiCamToCam, " 6.203223e-03", ""),
       "P_rect_02 has 11 values, expected 12"},
      {"kitti_word.txt", Replace(kKittiCamToCam, "1.831104e+02", "1.83l104e+02"),
       "P_rect_02: '1.83l104e+02' is not a number"},
      {"kitti_nan.txt", Replace(kKittiCamToCam, "P_rect_02: 7.070912e+02", "P_rect_02: nan"),
       "P_rect_02: contains a non-finite value"},
      {"kitti_size.txt", Replace(kKittiCamToCam, "S_rect_02: 1.226000e+03", "S_rect_02: 1226.5"),
       "S_rect_02 must be two whole numbers"},
      {"kitti_dup.txt", std::string(kKittiCamToCam) + "S_rect_02: 1 1\n",
       ":16: duplicate key S_rect_02"},
      {"kitti_noise.txt", std::string(kKittiCamToCam) + "this line has no key\n",
       ":16: expected 'key: values'"},
      {"ros_fisheye.yaml", Replace(kDistortedRos, "plumb_bob", "equidistant"),
       "distortion_model 'equidistant' is not supported"},
      {"ros_no_model.yaml", Replace(kDistortedRos, "distortion_model: plumb_bob\n", ""),
       "missing key distortion_model"},
      {"ros_d4.yaml", Replace(Replace(kDistortedRos, "cols: 5", "cols: 4"), ", 0.106]", "]"),
       "distortion_coefficients: plumb_bob needs 5 values, got 4"},
      {"ros_syntax.yaml", Replace(kDistortedRos, "  data: [-0.238,", "  data: [-0.238 ,,"),
       ":14: empty element"},
      {"ros_block.yaml", Replace(kDistortedRos, "camera_name: narrow_stereo", "camera_name: |"),
       ":3: block scalars (| >) are not supported"},
      {"ros_k_scalar.yaml",
       Replace(kDistortedRos, "camera_matrix:\n  rows: 3", "camera_matrix: 3\ncm:\n  rows: 3"),
       "camera_matrix must be a matrix with rows, cols and data (got an integer)"},
  };
  TempDir dir;
  for (const BadFile& bad : cases) {
    SCOPED_TRACE(bad.name);
    const std::string path = dir.Write(bad.name, bad.content);
    try {
      const LoadedCalibration c = LoadCalibration(path);
      ADD_FAILURE() << "accepted, fx = " << c.camera.fx();
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_TRUE(NamesThePath(what, path)) << what;
      EXPECT_NE(what.find(bad.expected), std::string::npos) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
}

TEST(LoadCalibration, ParseErrorLineNumbersAreThoseOfTheFile) {
  TempDir dir;
  // Line 7 of the ROS file (which has no %YAML line), and line 11 of an XML file.
  const std::string ros = Replace(kDistortedRos, "  data: [1157.25, 0.00000, 666.125,",
                                  "  data: [1157.25 0.00000, 666.125,");
  const std::string ros_path = dir.Write("ros.yaml", ros);
  try {
    LoadCalibration(ros_path);
    FAIL() << "expected a parse error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), ros_path + ":7: expected ',' or ']'");
  }
  const std::string xml_path =
      dir.Write("c.xml", Replace(kDistortedXml, "<rows>1</rows>", "<rows>1</rows"));
  try {
    LoadCalibration(xml_path);
    FAIL() << "expected a parse error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(xml_path + ":13: malformed XML", 0), 0u) << e.what();
  }
}

// The in-memory entry point must be the file loader minus the file: same camera, same format,
// same messages with the caller's name in place of the path.
TEST(ParseCalibration, MatchesLoadCalibrationWithoutAFile) {
  TempDir dir;
  for (const char* text : {kDistortedYaml, kDistortedXml, kDistortedRos, kKittiCamToCam}) {
    const LoadedCalibration from_file = LoadCalibration(dir.Write("c", text));
    const LoadedCalibration from_text = ParseCalibration(text, "memory");
    EXPECT_EQ(from_text.format, from_file.format);
    ExpectSameK(from_text.camera.K, from_file.camera.K);
    EXPECT_EQ(from_text.camera.distortion, from_file.camera.distortion);
    EXPECT_EQ(from_text.camera.width, from_file.camera.width);
  }
  for (const std::string& bad :
       {std::string(), std::string(" \n"), Replace(kDistortedYaml, "image_height: 720\n", ""),
        std::string(5u << 20, 'x')}) {
    try {
      ParseCalibration(bad, "memory");
      ADD_FAILURE() << "accepted " << bad.substr(0, 40);
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("memory: ", 0), 0u) << e.what();
    }
  }
}

TEST(LoadCalibration, MissingFileAndDirectoryAreErrors) {
  TempDir dir;
  const std::string missing = dir.Path("nope.yaml");
  try {
    LoadCalibration(missing);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), missing + ": no such file");
  }
  const std::string folder = dir.path().string();
  try {
    LoadCalibration(folder);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), folder + ": not a regular file");
  }
}

Camera SampleCamera() {
  Camera c;
  c.width = 1280;
  c.height = 720;
  c.K << 1157.123456789012, 0, 666.987654321, 0, 1152.5, 389.0001, 0, 0, 1;
  c.distortion = {-0.2380001, -0.085, -0.0008, -0.0001, 0.106};
  c.camera_height_m = 1.4;
  c.fps = 25.0;
  return c;
}

TEST(SaveOpenCvCalibration, RoundTripsYamlAndXml) {
  TempDir dir;
  const Camera original = SampleCamera();
  for (const char* name : {"calib.yaml", "calib.xml"}) {
    SCOPED_TRACE(name);
    const std::string path = dir.Path(name);
    SaveOpenCvCalibration(path, original, 0.853, "camera_height is an assumption\nsecond line");
    const LoadedCalibration back = LoadCalibration(path);
    EXPECT_EQ(back.format, CalibrationFormat::kOpenCv);
    ExpectSameK(back.camera.K, original.K);
    ASSERT_EQ(back.camera.distortion.size(), original.distortion.size());
    for (size_t i = 0; i < original.distortion.size(); ++i) {
      EXPECT_DOUBLE_EQ(back.camera.distortion[i], original.distortion[i]);
    }
    EXPECT_EQ(back.camera.width, 1280);
    EXPECT_EQ(back.camera.height, 720);
    EXPECT_EQ(back.camera.camera_height_m, original.camera_height_m);
    EXPECT_EQ(back.camera.fps, original.fps);

    std::ifstream in(path);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("camera_height is an assumption"), std::string::npos);
    EXPECT_NE(text.find("second line"), std::string::npos);
    EXPECT_NE(text.find("avg_reprojection_error"), std::string::npos);
  }
  EXPECT_NE(
      std::string(std::istreambuf_iterator<char>(std::ifstream(dir.Path("calib.xml")).rdbuf()),
                  std::istreambuf_iterator<char>())
          .find("<?xml"),
      std::string::npos);
  // Only the two targets remain: the temporaries were renamed, not left behind.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    ++files;
    EXPECT_EQ(entry.path().extension() == ".tmp", false) << entry.path();
  }
  EXPECT_EQ(files, 2);
}

TEST(SaveOpenCvCalibration, OptionalFieldsAndNoDistortion) {
  TempDir dir;
  Camera c = SampleCamera();
  c.distortion.clear();
  c.camera_height_m.reset();
  c.fps.reset();
  const std::string path = dir.Path("plain.yaml");
  SaveOpenCvCalibration(path, c);
  const LoadedCalibration back = LoadCalibration(path);
  EXPECT_FALSE(back.camera.HasDistortion());
  EXPECT_FALSE(back.camera.camera_height_m.has_value());
  EXPECT_FALSE(back.camera.fps.has_value());
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text.find("avg_reprojection_error"), std::string::npos);
}

TEST(SaveOpenCvCalibration, ReplacesExistingFileAndReportsUnwritableTarget) {
  TempDir dir;
  const std::string path = dir.Write("calib.yaml", "old contents");
  SaveOpenCvCalibration(path, SampleCamera());
  EXPECT_DOUBLE_EQ(LoadCalibration(path).camera.fy(), 1152.5);

  const std::string unwritable = dir.Path("no/such/folder/calib.yaml");
  try {
    SaveOpenCvCalibration(unwritable, SampleCamera());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(unwritable + ": cannot write", 0), 0u) << e.what();
  }
}

// A write that fails part-way (a file-size limit here; a full disk fails the same write(2))
// names the file and the reason and leaves the previous calibration as it was.
TEST(SaveOpenCvCalibration, FailedWriteKeepsTheExistingFile) {
  TempDir dir;
  const std::string path = dir.Write("calib.yaml", "old contents");
  {
    test_limits::FileSizeLimit limit(100);  // a calibration file is about 600 bytes
    if (!limit.ok()) GTEST_SKIP() << "cannot lower RLIMIT_FSIZE";
    try {
      SaveOpenCvCalibration(path, SampleCamera());
      FAIL() << "no error";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), path + ": write failed (File too large)");
    }
  }
  EXPECT_EQ(ReadFile(path), "old contents");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator()), 1);
}

TEST(SaveOpenCvCalibration, RefusesInvalidCamera) {
  TempDir dir;
  Camera c = SampleCamera();
  c.K(0, 0) = -1;
  EXPECT_THROW(SaveOpenCvCalibration(dir.Path("a.yaml"), c), std::invalid_argument);
  c = SampleCamera();
  c.width = 0;
  EXPECT_THROW(SaveOpenCvCalibration(dir.Path("a.yaml"), c), std::invalid_argument);
  EXPECT_THROW(SaveOpenCvCalibration(dir.Path("a.yaml"), SampleCamera(), -0.5),
               std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir.Path("a.yaml")));
}

}  // namespace
}  // namespace foeground

namespace foeground {
namespace {

// The calibration shipped in the repository (docs/calibrate.md) must stay loadable.
TEST(LoadCalibration, ShippedUdacityCalibrationLoads) {
  const std::string path = std::string(FOEGROUND_SOURCE_DIR) + "/data/udacity-highway/calib.yaml";
  const LoadedCalibration c = LoadCalibration(path);
  EXPECT_EQ(c.format, CalibrationFormat::kOpenCv);
  EXPECT_EQ(c.camera.width, 1280);
  EXPECT_EQ(c.camera.height, 720);
  EXPECT_NEAR(c.camera.fx(), 1160.0, 20.0);
  EXPECT_NEAR(c.camera.fy(), 1155.0, 20.0);
  EXPECT_EQ(c.camera.distortion.size(), 5u);
  EXPECT_LT(c.camera.distortion[0], 0.0);  // barrel distortion
  ASSERT_TRUE(c.camera.camera_height_m && c.camera.fps);
  EXPECT_DOUBLE_EQ(*c.camera.camera_height_m, 1.4);
  EXPECT_DOUBLE_EQ(*c.camera.fps, 25.0);
}

}  // namespace
}  // namespace foeground

namespace foeground {
namespace {

// Found by fuzzing: OpenCV 4.6's YAML reader never returns on these inputs. Our reader must
// refuse them at once, naming the file and the line.
TEST(ParseCalibration, InputsThatHangOpenCvAreRefusedFast) {
  const std::string fuzzed_hang =
      ReadFile(std::string(FOEGROUND_SOURCE_DIR) +
               "/fuzz/corpus/calibration_opencv_yaml/opencv-hang-2.yaml");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"%YAML:1.0\n----------ml ?>?>\n<o---m-----------------------------9\ne",
       "hang.yaml:2: expected ':' after key"},
      {fuzzed_hang, "hang.yaml:47: control character 0x08"},
      {"%YAML:1.0\n s:3\n<!--\n\n", "hang.yaml:2: expected a space after ':'"},
      {"%YAML:1.0\na: 1\n...\n-x\n", "hang.yaml:4: text after the end of the document ('...')"},
  };
  for (const auto& [text, message] : cases) {
    SCOPED_TRACE(text);
    const auto start = std::chrono::steady_clock::now();
    try {
      ParseCalibration(text, "hang.yaml");
      ADD_FAILURE() << "accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()), message);
    }
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
  }
  // The document marker itself stays valid: this file parses and lacks keys.
  try {
    ParseCalibration("%YAML:1.0\n---\nimage_width: 640\n", "ok.yaml");
    FAIL() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "ok.yaml: missing key image_height");
  }
}

// OpenCV's XML reader recurses per element and overflows the stack on deep nesting (a 350 kB
// file of 50000 levels crashes it); the well-formedness check caps the depth before it.
TEST(ParseCalibration, DeeplyNestedXmlIsRefusedBeforeOpenCv) {
  std::string xml = "<?xml version=\"1.0\"?>\n<opencv_storage>\n";
  for (int i = 0; i < 50000; ++i) xml += "<a>";
  for (int i = 0; i < 50000; ++i) xml += "</a>";
  xml += "\n</opencv_storage>\n";
  try {
    ParseCalibration(xml, "deep.xml");
    FAIL() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "deep.xml:3: malformed XML (nesting deeper than 32 levels)");
  }
}

// The camera cv::FileStorage reads from a valid file, as foeground read it before it had its
// own YAML reader (ROS files get the %YAML line FileStorage needs).
Camera CameraByOpenCv(std::string text) {
  if (text.rfind("%YAML", 0) != 0 && text.rfind("<", 0) != 0) text = "%YAML:1.0\n" + text;
  cv::FileStorage fs(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  Camera c;
  c.width = static_cast<int>(fs["image_width"]);
  c.height = static_cast<int>(fs["image_height"]);
  std::vector<double> k;
  fs["camera_matrix"]["data"] >> k;
  EXPECT_EQ(k.size(), 9u);
  for (int i = 0; i < 9 && i < static_cast<int>(k.size()); ++i) c.K(i / 3, i % 3) = k[i];
  fs["distortion_coefficients"]["data"] >> c.distortion;
  if (!fs["camera_height"].empty()) c.camera_height_m = static_cast<double>(fs["camera_height"]);
  if (!fs["fps"].empty()) c.fps = static_cast<double>(fs["fps"]);
  return c;
}

// Every valid file the project has (fixtures, the shipped calibration, the fuzz seeds) gives
// bit-identical cameras through our reader and through cv::FileStorage.
TEST(LoadCalibration, ReadsEveryValidFileExactlyAsOpenCvDoes) {
  const std::string root = FOEGROUND_SOURCE_DIR;
  std::vector<std::pair<std::string, std::string>> files = {
      {"kKittiOpenCvYaml", kKittiOpenCvYaml}, {"kKittiRos", kKittiRos},
      {"kDistortedYaml", kDistortedYaml},     {"kDistortedXml", kDistortedXml},
      {"kDistortedRos", kDistortedRos},
  };
  for (const char* path :
       {"/data/udacity-highway/calib.yaml", "/fuzz/corpus/calibration_opencv_yaml/kitti.yaml",
        "/fuzz/corpus/calibration_opencv_yaml/sample.yaml",
        "/fuzz/corpus/calibration_opencv_yaml/udacity.yaml",
        "/fuzz/corpus/calibration_opencv_xml/sample.xml",
        "/fuzz/corpus/calibration_opencv_xml/udacity.xml",
        "/fuzz/corpus/calibration_ros/kitti.yaml", "/fuzz/corpus/calibration_ros/ost.yaml",
        "/fuzz/corpus/calibration_ros/crlf-block.yaml"}) {
    files.emplace_back(path, ReadFile(root + path));
  }
  for (const auto& [name, text] : files) {
    SCOPED_TRACE(name);
    const Camera ours = ParseCalibration(text, name).camera;
    const Camera theirs = CameraByOpenCv(text);
    EXPECT_EQ(ours.width, theirs.width);
    EXPECT_EQ(ours.height, theirs.height);
    EXPECT_EQ(ours.K, theirs.K);  // bit-identical, not merely close
    EXPECT_EQ(ours.distortion, theirs.distortion);
    EXPECT_EQ(ours.camera_height_m, theirs.camera_height_m);
    EXPECT_EQ(ours.fps, theirs.fps);
  }
}

TEST(CheckCalibrationSize, RefusesAnotherImageSizeAndAcceptsAnUnknownOne) {
  Camera camera = Camera::Approximate(1280, 720);
  EXPECT_NO_THROW(CheckCalibrationSize(camera, "calib.yaml", cv::Size(1280, 720), "clip.mp4"));
  try {
    CheckCalibrationSize(camera, "calib.yaml", cv::Size(640, 360), "clip.mp4");
    FAIL() << "no error for another image size";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()),
              "calib.yaml: calibration is for 1280x720 images but clip.mp4 is 640x360");
  }
  camera.width = camera.height = 0;  // unknown size: nothing to check
  EXPECT_NO_THROW(CheckCalibrationSize(camera, "calib.yaml", cv::Size(640, 360), "clip.mp4"));
}

}  // namespace
}  // namespace foeground
