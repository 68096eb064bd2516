#include "foeground/io/calibration.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

namespace foeground {
namespace {

namespace fs = std::filesystem;

// Calibration files are a few kilobytes; the cap keeps a wrong argument (a video, a disk image)
// from being slurped into memory and handed to a parser.
constexpr std::uintmax_t kMaxFileBytes = 4u << 20;

constexpr char kUnrecognised[] =
    "not a recognised calibration format (OpenCV YAML/XML, KITTI calib_cam_to_cam.txt, ROS "
    "camera_info)";

// A problem with the file's content. LoadCalibration prefixes the path and rethrows it as a
// std::runtime_error, so the parsers below never need to know the path.
class ContentError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

[[noreturn]] void Fail(const std::string& message) { throw ContentError(message); }

// Messages end up as one line on a terminal: OpenCV's own messages contain newlines.
std::string OneLine(const std::string& text) {
  std::string out;
  bool space = false;
  for (char c : text) {
    if (std::isspace(static_cast<unsigned char>(c))) {
      space = !out.empty();
      continue;
    }
    if (space) out += ' ';
    space = false;
    out += c;
  }
  return out;
}

bool StartsWith(std::string_view text, std::string_view prefix) {
  return text.substr(0, prefix.size()) == prefix;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> SplitLines(std::string_view text) {
  std::vector<std::string_view> lines;
  while (!text.empty()) {
    const size_t end = text.find('\n');
    std::string_view line = text.substr(0, end);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
  return lines;
}

// Strict number parsing: the whole token must be a number. std::from_chars is used because it
// ignores the C locale (strtod would read "7,07" in a German locale).
std::optional<double> ParseNumber(std::string_view token) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || end != token.data() + token.size() || token.empty()) {
    return std::nullopt;
  }
  return value;
}

std::string FormatNumber(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string ReadSmallFile(const std::string& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) Fail("no such file");
  // Directories, FIFOs and devices are refused before opening: reading a FIFO could block.
  if (!fs::is_regular_file(status)) Fail("not a regular file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) Fail("cannot read (" + ec.message() + ")");
  if (size > kMaxFileBytes) {
    Fail("file is " + std::to_string(size) + " bytes, too large for a calibration file; " +
         kUnrecognised);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(std::string("cannot open (") + std::strerror(errno) + ")");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) Fail("read error");
  return text;
}

// ---------------------------------------------------------------------------------------------
// Content sniffing.

enum class Container { kFileStorage, kKitti, kRosYaml, kUnknown };

Container Sniff(std::string_view text) {
  if (StartsWith(text, "\xEF\xBB\xBF")) text.remove_prefix(3);  // UTF-8 byte-order mark
  const std::string_view head = Trim(text);
  if (StartsWith(head, "%YAML") || StartsWith(head, "<?xml") ||
      StartsWith(head, "<opencv_storage")) {
    return Container::kFileStorage;
  }
  bool kitti = false;
  bool ros = false;
  for (std::string_view line : SplitLines(text)) {
    // Only keys at column 0: an indented "camera_matrix:" is not a top-level key.
    const size_t colon = line.find(':');
    if (colon == std::string_view::npos) continue;
    const std::string_view key = line.substr(0, colon);
    if (StartsWith(key, "P_rect_") || StartsWith(key, "S_rect_") || key == "calib_time") {
      kitti = true;
    }
    if (key == "camera_matrix") ros = true;
  }
  if (kitti) return Container::kKitti;
  if (ros) return Container::kRosYaml;
  return Container::kUnknown;
}

// ---------------------------------------------------------------------------------------------
// cv::FileStorage (OpenCV YAML/XML, and ROS camera_info YAML given an in-memory header).

std::string NodeTypeName(const cv::FileNode& node) {
  if (node.isInt()) return "an integer";
  if (node.isReal()) return "a real number";
  if (node.isString()) return "a string";
  if (node.isSeq()) return "a sequence";
  if (node.isMap()) return "a map";
  return "nothing";
}

bool IsMissing(const cv::FileNode& node) { return node.empty() || node.isNone(); }

std::optional<int> ReadInt(const cv::FileNode& root, const std::string& key, bool required) {
  const cv::FileNode node = root[key];
  if (IsMissing(node)) {
    if (required) Fail("missing key " + key);
    return std::nullopt;
  }
  if (!node.isInt()) Fail(key + " must be an integer (got " + NodeTypeName(node) + ")");
  return static_cast<int>(node);
}

std::optional<double> ReadReal(const cv::FileNode& root, const std::string& key) {
  const cv::FileNode node = root[key];
  if (IsMissing(node)) return std::nullopt;
  if (!node.isInt() && !node.isReal()) {
    Fail(key + " must be a number (got " + NodeTypeName(node) + ")");
  }
  return static_cast<double>(node);
}

struct MatrixValues {
  int rows = 0;
  int cols = 0;
  std::vector<double> data;  // row-major
  bool has_dt = false;       // OpenCV's opencv-matrix carries an element type; ROS does not
};

// Reads {rows, cols, data} by hand rather than with `node >> cv::Mat`: OpenCV asserts (with a
// multi-line message) on a size mismatch and silently turns a string element into DBL_MAX.
MatrixValues ReadMatrix(const cv::FileNode& root, const std::string& key) {
  const cv::FileNode node = root[key];
  if (IsMissing(node)) Fail("missing key " + key);
  if (!node.isMap()) {
    Fail(key + " must be a matrix with rows, cols and data (got " + NodeTypeName(node) + ")");
  }
  MatrixValues m;
  for (const char* part : {"rows", "cols"}) {
    const cv::FileNode n = node[part];
    if (IsMissing(n)) Fail(key + ": missing key " + part);
    if (!n.isInt()) Fail(key + ": " + part + " must be an integer (got " + NodeTypeName(n) + ")");
    const int v = static_cast<int>(n);
    if (v < 0) Fail(key + ": " + part + " must be >= 0");
    (std::strcmp(part, "rows") == 0 ? m.rows : m.cols) = v;
  }
  m.has_dt = !IsMissing(node["dt"]);
  const cv::FileNode data = node["data"];
  if (IsMissing(data)) Fail(key + ": missing key data");
  // OpenCV stores a one-element sequence as a scalar in some writers; accept both.
  std::vector<cv::FileNode> elements;
  if (data.isSeq()) {
    for (const cv::FileNode& e : data) elements.push_back(e);
  } else if (data.isInt() || data.isReal()) {
    elements.push_back(data);
  } else {
    Fail(key + ": data must be a sequence of numbers (got " + NodeTypeName(data) + ")");
  }
  for (size_t i = 0; i < elements.size(); ++i) {
    if (!elements[i].isInt() && !elements[i].isReal()) {
      Fail(key + ": data[" + std::to_string(i) + "] is not a number (got " +
           NodeTypeName(elements[i]) + ")");
    }
    m.data.push_back(static_cast<double>(elements[i]));
  }
  if (static_cast<long long>(m.data.size()) != static_cast<long long>(m.rows) * m.cols) {
    Fail(key + ": data has " + std::to_string(m.data.size()) + " values but the matrix is " +
         std::to_string(m.rows) + "x" + std::to_string(m.cols));
  }
  return m;
}

// OpenCV reports YAML/XML syntax errors as cv::Exception with err = the parser function name and
// func = "(<line>): <message>"; turn that into "parse error at line N: message".
std::string FileStorageErrorMessage(const cv::Exception& e, int header_lines_added) {
  const std::string& where = e.func;
  if (e.code == cv::Error::StsParseError && StartsWith(where, "(")) {
    const size_t close = where.find("):");
    if (close != std::string::npos) {
      const std::optional<double> line = ParseNumber(std::string_view(where).substr(1, close - 1));
      if (line) {
        return "parse error at line " +
               std::to_string(static_cast<long long>(*line) - header_lines_added) + ": " +
               OneLine(where.substr(close + 2));
      }
    }
    return "parse error: " + OneLine(where);
  }
  return std::string(kUnrecognised) + " (OpenCV: " + OneLine(e.err) + ")";
}

Camera CameraFromFileStorage(const cv::FileNode& root, CalibrationFormat* format) {
  if (!root.isMap() || root.size() == 0) {
    Fail(std::string("no key: value pairs at the top level; ") + kUnrecognised);
  }
  // FileStorage keeps both copies of a repeated key and answers lookups with one of them; a
  // repeated key in a calibration file is a merge accident that should not pass silently.
  std::vector<std::string> keys = root.keys();
  std::sort(keys.begin(), keys.end());
  const auto dup = std::adjacent_find(keys.begin(), keys.end());
  if (dup != keys.end()) Fail("duplicate key " + *dup);

  Camera camera;
  camera.width = *ReadInt(root, "image_width", true);
  camera.height = *ReadInt(root, "image_height", true);
  if (camera.width <= 0) Fail("image_width must be > 0");
  if (camera.height <= 0) Fail("image_height must be > 0");

  const MatrixValues k = ReadMatrix(root, "camera_matrix");
  if (k.rows != 3 || k.cols != 3) {
    Fail("camera_matrix is not 3x3 (got " + std::to_string(k.rows) + "x" + std::to_string(k.cols) +
         ")");
  }
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) camera.K(r, c) = k.data[3 * r + c];
  }
  // The opencv-matrix element type distinguishes the two YAML dialects; everything else about
  // them is read the same way.
  *format = k.has_dt ? CalibrationFormat::kOpenCv : CalibrationFormat::kRosCameraInfo;

  const MatrixValues d = ReadMatrix(root, "distortion_coefficients");
  if (d.rows != 1 && d.cols != 1 && !d.data.empty()) {
    Fail("distortion_coefficients must be 1xN or Nx1 (got " + std::to_string(d.rows) + "x" +
         std::to_string(d.cols) + ")");
  }
  camera.distortion = d.data;

  if (*format == CalibrationFormat::kRosCameraInfo) {
    const cv::FileNode model = root["distortion_model"];
    if (IsMissing(model)) Fail("missing key distortion_model");
    if (!model.isString()) {
      Fail("distortion_model must be a string (got " + NodeTypeName(model) + ")");
    }
    const std::string name = static_cast<std::string>(model);
    // ROS's two OpenCV-compatible models; "equidistant" (fisheye) is a different projection
    // that Camera cannot represent, so it is refused rather than misread.
    size_t expected = 0;
    if (name == "plumb_bob") {
      expected = 5;
    } else if (name == "rational_polynomial") {
      expected = 8;
    } else {
      Fail("distortion_model '" + name + "' is not supported (plumb_bob, rational_polynomial)");
    }
    if (camera.distortion.size() != expected) {
      Fail("distortion_coefficients: " + name + " needs " + std::to_string(expected) +
           " values, got " + std::to_string(camera.distortion.size()));
    }
  }

  camera.camera_height_m = ReadReal(root, "camera_height");
  camera.fps = ReadReal(root, "fps");
  return camera;
}

// OpenCV 4.6's XML reader dereferences NULL on some malformed input (found by fuzzing:
// "<?xml p=", a header cut short), a crash that no try/catch contains. The text is therefore
// checked to be well-formed XML of the shape FileStorage writes (declaration, comments,
// elements with quoted attributes, balanced tags, text) before OpenCV sees it; a real
// calibration file passes, a truncated or corrupted one gets a message instead of a crash.
void CheckWellFormedXml(std::string_view text) {
  auto name_char = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' ||
           c == ':';
  };
  auto is_space = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
  std::vector<std::string_view> open;
  bool seen_element = false;
  size_t i = 0;
  auto fail = [&](const std::string& why) {
    const long long line = std::count(text.begin(), text.begin() + std::min(i, text.size()), '\n');
    Fail("parse error at line " + std::to_string(line + 1) + ": malformed XML (" + why + ")");
  };
  while (i < text.size()) {
    if (text[i] != '<') {
      ++i;
      continue;
    }
    const std::string_view rest = text.substr(i);
    if (StartsWith(rest, "<!--")) {
      const size_t close = text.find("-->", i + 4);
      if (close == std::string_view::npos) fail("unterminated comment");
      i = close + 3;
      continue;
    }
    // The declaration's attributes are read by the same OpenCV code as an element's (the
    // second fuzzing crash was "<?xml o=?>"), so they get the same checks.
    const bool declaration = StartsWith(rest, "<?");
    const bool closing = StartsWith(rest, "</");
    i += closing || declaration ? 2 : 1;
    const size_t name_start = i;
    while (i < text.size() && name_char(text[i])) ++i;
    const std::string_view name = text.substr(name_start, i - name_start);
    if (name.empty()) fail("tag without a name");
    if (closing) {
      while (i < text.size() && is_space(text[i])) ++i;
      if (i >= text.size() || text[i] != '>') fail("unterminated closing tag");
      if (open.empty() || open.back() != name) fail("</" + std::string(name) + "> does not match");
      open.pop_back();
      ++i;
      continue;
    }
    for (;;) {
      while (i < text.size() && is_space(text[i])) ++i;
      if (i >= text.size()) fail("unterminated tag");
      if (declaration && StartsWith(text.substr(i), "?>")) break;
      if (!declaration && (text[i] == '>' || StartsWith(text.substr(i), "/>"))) break;
      const size_t attr = i;
      while (i < text.size() && name_char(text[i])) ++i;
      if (i == attr || i >= text.size() || text[i] != '=') fail("attribute without a value");
      ++i;
      if (i >= text.size() || (text[i] != '"' && text[i] != '\'')) fail("unquoted attribute");
      const size_t close = text.find(text[i], i + 1);
      if (close == std::string_view::npos) fail("unterminated attribute");
      i = close + 1;
    }
    if (declaration) {
      i += 2;
      continue;
    }
    seen_element = true;
    if (text[i] == '>') {
      open.push_back(name);
      ++i;
    } else {
      i += 2;  // "/>"
    }
  }
  if (!open.empty()) fail("<" + std::string(open.back()) + "> is never closed");
  if (!seen_element) fail("no element");
}

Camera ParseFileStorage(const std::string& text, int header_lines_added,
                        CalibrationFormat* format) {
  // cv::FileStorage reads a C string: a NUL byte would silently cut the text short (and, in a
  // declaration, crash its XML reader: "<?xml o=\0?>", found by fuzzing).
  if (text.find('\0') != std::string::npos) Fail("parse error: NUL byte in a text file");
  if (StartsWith(Trim(text), "<")) {
    CheckWellFormedXml(text);
  } else {
    // Found by fuzzing: OpenCV 4.6's YAML reader never returns on some lines that begin with a
    // run of dashes but are not the document marker "---" (e.g. "----------ml ?>"). A
    // calibration file has no such line, so it is refused before OpenCV sees it.
    size_t start = 0;
    int line = 1;
    while (start < text.size()) {
      size_t end = text.find('\n', start);
      if (end == std::string::npos) end = text.size();
      const std::string_view l(text.data() + start, end - start);
      const std::string_view t = Trim(l);
      if (StartsWith(t, "--") && t != "---") {
        Fail("parse error at line " + std::to_string(line - header_lines_added) +
             ": a line starting with dashes is not YAML a calibration file holds");
      }
      start = end + 1;
      ++line;
    }
  }
  try {
    cv::FileStorage storage(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!storage.isOpened()) Fail(kUnrecognised);
    return CameraFromFileStorage(storage.root(), format);
  } catch (const ContentError&) {
    throw;
  } catch (const cv::Exception& e) {
    Fail(FileStorageErrorMessage(e, header_lines_added));
  } catch (const std::exception& e) {
    // Found by fuzzing: OpenCV 4.6's YAML parser lets std::length_error ("basic_string::
    // _M_create") escape from the FileStorage constructor on some malformed aliases, which would
    // reach the user as a message naming neither the file nor the problem.
    Fail(std::string("parse error: OpenCV's YAML/XML parser gave up (") + e.what() + ")");
  }
}

// ---------------------------------------------------------------------------------------------
// KITTI calib_cam_to_cam.txt: "key: v1 v2 ..." lines.

std::vector<double> ParseKittiNumbers(const std::string& key, std::string_view values,
                                      size_t expected) {
  std::vector<double> out;
  std::istringstream tokens{std::string(values)};
  std::string token;
  while (tokens >> token) {
    const std::optional<double> v = ParseNumber(token);
    if (!v) Fail(key + ": '" + token + "' is not a number");
    out.push_back(*v);
  }
  if (out.size() != expected) {
    Fail(key + " has " + std::to_string(out.size()) + " values, expected " +
         std::to_string(expected));
  }
  return out;
}

Camera ParseKitti(const std::string& text, const std::string& camera_id) {
  std::map<std::string, std::string_view, std::less<>> entries;
  const std::vector<std::string_view> lines = SplitLines(text);
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string_view line = Trim(lines[i]);
    if (line.empty()) continue;
    const size_t colon = line.find(':');
    const std::string_view key = colon == std::string_view::npos ? "" : Trim(line.substr(0, colon));
    if (key.empty()) {
      Fail("line " + std::to_string(i + 1) + ": expected 'key: values'");
    }
    if (!entries.emplace(std::string(key), line.substr(colon + 1)).second) {
      Fail("line " + std::to_string(i + 1) + ": duplicate key " + std::string(key));
    }
  }
  auto require = [&](const std::string& key) {
    const auto it = entries.find(key);
    if (it != entries.end()) return it->second;
    // Name the cameras the file does have: a wrong --kitti-camera is the likely cause.
    const std::string prefix = key.substr(0, key.size() - 2);
    std::string present;
    for (const auto& [name, unused] : entries) {
      if (StartsWith(name, prefix)) present += (present.empty() ? "" : ", ") + name;
    }
    Fail("missing key " + key + (present.empty() ? "" : " (file has " + present + ")"));
  };

  const std::string p_key = "P_rect_" + camera_id;
  const std::string s_key = "S_rect_" + camera_id;
  // Rectified images are what KITTI's image_XX/data folders contain, so the rectified
  // projection P = K [I | t] is the right camera: its left 3x3 is K and there is no distortion.
  const std::vector<double> p = ParseKittiNumbers(p_key, require(p_key), 12);
  const std::vector<double> s = ParseKittiNumbers(s_key, require(s_key), 2);
  for (double v : s) {
    if (!(std::isfinite(v) && v > 0 && v == std::floor(v) && v < 1e6)) {
      Fail(s_key + " must be two whole numbers > 0 (width height), got " + FormatNumber(s[0]) +
           " " + FormatNumber(s[1]));
    }
  }
  for (double v : p) {
    if (!std::isfinite(v)) Fail(p_key + ": contains a non-finite value");
  }
  Camera camera;
  camera.width = static_cast<int>(s[0]);
  camera.height = static_cast<int>(s[1]);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) camera.K(r, c) = p[4 * r + c];
  }
  return camera;
}

bool EndsWithXml(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".xml";
}

}  // namespace

void CalibrationLoadOptions::Check() const {
  if (kitti_camera.size() != 2 || !std::isdigit(static_cast<unsigned char>(kitti_camera[0])) ||
      !std::isdigit(static_cast<unsigned char>(kitti_camera[1]))) {
    throw std::invalid_argument("kitti_camera: must be two digits such as \"02\", got \"" +
                                kitti_camera + "\"");
  }
}

const char* CalibrationFormatName(CalibrationFormat format) {
  switch (format) {
    case CalibrationFormat::kOpenCv:
      return "OpenCV";
    case CalibrationFormat::kKitti:
      return "KITTI";
    case CalibrationFormat::kRosCameraInfo:
      return "ROS camera_info";
  }
  return "OpenCV";
}

namespace {

LoadedCalibration ParseText(const std::string& text, const CalibrationLoadOptions& options) {
  if (text.size() > kMaxFileBytes) {
    Fail(std::to_string(text.size()) + " bytes, too large for a calibration file; " +
         kUnrecognised);
  }
  if (Trim(text).empty()) Fail("file is empty");
  LoadedCalibration result;
  switch (Sniff(text)) {
    case Container::kFileStorage:
      result.camera = ParseFileStorage(text, 0, &result.format);
      break;
    case Container::kRosYaml:
      // ROS writes YAML without the "%YAML" directive that cv::FileStorage needs to pick its
      // YAML parser; with the directive prepended FileStorage reads this subset (block and
      // multi-line flow sequences, quotes, comments, CRLF). Line numbers are shifted back.
      result.camera = ParseFileStorage("%YAML:1.0\n" + text, 1, &result.format);
      break;
    case Container::kKitti:
      result.camera = ParseKitti(text, options.kitti_camera);
      result.format = CalibrationFormat::kKitti;
      break;
    case Container::kUnknown:
      Fail(kUnrecognised);
  }
  try {
    result.camera.Check();
  } catch (const std::invalid_argument& e) {
    Fail(e.what());
  }
  return result;
}

// Runs `parse` and turns every content problem into std::runtime_error("<name>: <one line>").
template <typename Parse>
LoadedCalibration WithName(const std::string& name, Parse parse) {
  try {
    return parse();
  } catch (const ContentError& e) {
    throw std::runtime_error(name + ": " + OneLine(e.what()));
  } catch (const cv::Exception& e) {
    // Anything OpenCV throws outside the parse (it should not) still becomes one line.
    throw std::runtime_error(name + ": " + OneLine(e.err));
  }
}

}  // namespace

LoadedCalibration LoadCalibration(const std::string& path, const CalibrationLoadOptions& options) {
  options.Check();
  return WithName(path, [&] { return ParseText(ReadSmallFile(path), options); });
}

LoadedCalibration ParseCalibration(const std::string& text, const std::string& name,
                                   const CalibrationLoadOptions& options) {
  options.Check();
  return WithName(name, [&] { return ParseText(text, options); });
}

void CheckCalibrationSize(const Camera& camera, const std::string& calib_name, cv::Size frame_size,
                          const std::string& input_name) {
  if (camera.width <= 0 || camera.height <= 0) return;
  if (camera.width == frame_size.width && camera.height == frame_size.height) return;
  throw std::runtime_error(calib_name + ": calibration is for " + std::to_string(camera.width) +
                           "x" + std::to_string(camera.height) + " images but " + input_name +
                           " is " + std::to_string(frame_size.width) + "x" +
                           std::to_string(frame_size.height));
}

void SaveOpenCvCalibration(const std::string& path, const Camera& camera,
                           std::optional<double> rms_px, const std::string& comment) {
  try {
    camera.Check();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
  // LoadCalibration requires the image size, so a file without it could not be read back.
  if (camera.width <= 0 || camera.height <= 0) {
    throw std::invalid_argument(path + ": image_width/image_height: must be known (> 0)");
  }
  if (rms_px && !(std::isfinite(*rms_px) && *rms_px >= 0.0)) {
    throw std::invalid_argument(path + ": rms_px: must be a finite value >= 0");
  }

  std::string text;
  try {
    const bool xml = EndsWithXml(path);
    cv::FileStorage storage(xml ? ".xml" : ".yaml",
                            cv::FileStorage::WRITE | cv::FileStorage::MEMORY |
                                (xml ? cv::FileStorage::FORMAT_XML : cv::FileStorage::FORMAT_YAML));
    for (std::string_view line : SplitLines(comment)) {
      storage.writeComment(std::string(line), false);
    }
    storage << "image_width" << camera.width;
    storage << "image_height" << camera.height;
    storage << "camera_matrix" << camera.CvCameraMatrix();
    storage << "distortion_coefficients"
            << (camera.distortion.empty() ? cv::Mat::zeros(1, 5, CV_64F) : camera.CvDistortion());
    if (camera.camera_height_m) storage << "camera_height" << *camera.camera_height_m;
    if (camera.fps) storage << "fps" << *camera.fps;
    if (rms_px) storage << "avg_reprojection_error" << *rms_px;
    text = storage.releaseAndGetString();
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot encode calibration (" + OneLine(e.err) + ")");
  }

  // Same folder as the target so rename() is atomic (no cross-filesystem copy). The pid and a
  // counter keep concurrent writers from sharing a temporary.
  static std::atomic<unsigned> counter{0};
  const fs::path target(path);
  const fs::path temp =
      target.parent_path() / ("." + target.filename().string() + "." + std::to_string(getpid()) +
                              "." + std::to_string(counter++) + ".tmp");
  {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
    }
    out << text;
    out.close();
    if (!out) {
      std::error_code ignored;
      fs::remove(temp, ignored);
      throw std::runtime_error(path + ": write failed (" + std::strerror(errno) + ")");
    }
  }
  std::error_code ec;
  fs::rename(temp, target, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temp, ignored);
    throw std::runtime_error(path + ": cannot write (" + ec.message() + ")");
  }
}

}  // namespace foeground
