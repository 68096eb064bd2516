#include "foeground/io/calibration.h"

#include <algorithm>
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
#include <unordered_set>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "foeground/core/one_line.h"
#include "foeground/io/atomic_file.h"
#include "foeground/io/yaml_reader.h"

namespace foeground {
namespace {

namespace fs = std::filesystem;

// Calibration files are a few kilobytes; the cap keeps a wrong argument (a video, a disk image)
// from being slurped into memory and handed to a parser.
constexpr std::uintmax_t kMaxFileBytes = 4u << 20;

constexpr char kUnrecognised[] =
    "not a recognised calibration format (OpenCV YAML/XML, KITTI calib_cam_to_cam.txt, ROS "
    "camera_info)";

// A problem with the file's content, at a line when one is known. LoadCalibration prefixes
// "<path>: " (or "<path>:<line>: ") and rethrows it as a std::runtime_error, so the parsers
// below never need to know the path.
class ContentError : public std::runtime_error {
 public:
  explicit ContentError(const std::string& message, int line = 0)
      : std::runtime_error(message), line_(line) {}
  int line() const { return line_; }

 private:
  int line_;
};

[[noreturn]] void Fail(const std::string& message) { throw ContentError(message); }
[[noreturn]] void FailAt(int line, const std::string& message) {
  throw ContentError(message, line);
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

std::string_view WithoutByteOrderMark(std::string_view text) {
  if (StartsWith(text, "\xEF\xBB\xBF")) text.remove_prefix(3);  // UTF-8 byte-order mark
  return text;
}

Container Sniff(std::string_view text) {
  text = WithoutByteOrderMark(text);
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
// OpenCV FileStorage YAML/XML and ROS camera_info YAML, read from the tree of yaml::Parse (or
// from cv::FileStorage's XML nodes turned into the same tree).

using yaml::Node;

bool IsMissing(const Node* node) { return node == nullptr || node->kind == Node::Kind::kNull; }

std::string TypeName(const Node& node) { return yaml::KindName(node.kind); }

std::optional<int> ReadInt(const Node& root, const std::string& key, bool required) {
  const Node* node = root.Find(key);
  if (IsMissing(node)) {
    if (required) Fail("missing key " + key);
    return std::nullopt;
  }
  if (node->kind != Node::Kind::kInt) {
    Fail(key + " must be an integer (got " + TypeName(*node) + ")");
  }
  return static_cast<int>(node->number);
}

std::optional<double> ReadReal(const Node& root, const std::string& key) {
  const Node* node = root.Find(key);
  if (IsMissing(node)) return std::nullopt;
  if (!node->IsNumber()) Fail(key + " must be a number (got " + TypeName(*node) + ")");
  return node->number;
}

struct MatrixValues {
  int rows = 0;
  int cols = 0;
  std::vector<double> data;  // row-major
  bool has_dt = false;       // OpenCV's opencv-matrix carries an element type; ROS does not
};

// Reads {rows, cols, data} element by element, checking each: OpenCV's `node >> cv::Mat` would
// assert (with a multi-line message) on a size mismatch and turn a string element into DBL_MAX.
MatrixValues ReadMatrix(const Node& root, const std::string& key) {
  const Node* node = root.Find(key);
  if (IsMissing(node)) Fail("missing key " + key);
  if (node->kind != Node::Kind::kMap) {
    Fail(key + " must be a matrix with rows, cols and data (got " + TypeName(*node) + ")");
  }
  MatrixValues m;
  for (const char* part : {"rows", "cols"}) {
    const Node* n = node->Find(part);
    if (IsMissing(n)) Fail(key + ": missing key " + part);
    if (n->kind != Node::Kind::kInt) {
      Fail(key + ": " + part + " must be an integer (got " + TypeName(*n) + ")");
    }
    const int v = static_cast<int>(n->number);
    if (v < 0) Fail(key + ": " + part + " must be >= 0");
    (std::strcmp(part, "rows") == 0 ? m.rows : m.cols) = v;
  }
  m.has_dt = !IsMissing(node->Find("dt"));
  const Node* data = node->Find("data");
  if (IsMissing(data)) Fail(key + ": missing key data");
  // OpenCV's XML reader gives a one-element sequence as a scalar; accept both.
  std::vector<const Node*> elements;
  if (data->kind == Node::Kind::kSeq) {
    for (const Node& e : data->items) elements.push_back(&e);
  } else if (data->IsNumber()) {
    elements.push_back(data);
  } else {
    Fail(key + ": data must be a sequence of numbers (got " + TypeName(*data) + ")");
  }
  for (size_t i = 0; i < elements.size(); ++i) {
    if (!elements[i]->IsNumber()) {
      Fail(key + ": data[" + std::to_string(i) + "] is not a number (got " +
           TypeName(*elements[i]) + ")");
    }
    m.data.push_back(elements[i]->number);
  }
  if (static_cast<long long>(m.data.size()) != static_cast<long long>(m.rows) * m.cols) {
    Fail(key + ": data has " + std::to_string(m.data.size()) + " values but the matrix is " +
         std::to_string(m.rows) + "x" + std::to_string(m.cols));
  }
  return m;
}

Camera CameraFromTree(const Node& root, CalibrationFormat* format) {
  // Repeated keys never get here: yaml::Parse and TreeFromFileNode refuse them.
  if (root.kind != Node::Kind::kMap || root.keys.empty()) {
    Fail(std::string("no key: value pairs at the top level; ") + kUnrecognised);
  }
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
    const Node* model = root.Find("distortion_model");
    if (IsMissing(model)) Fail("missing key distortion_model");
    if (model->kind != Node::Kind::kString) {
      Fail("distortion_model must be a string (got " + TypeName(*model) + ")");
    }
    const std::string& name = model->text;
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

// OpenCV FileStorage YAML and ROS camera_info YAML: our own reader (yaml_reader.h), because
// OpenCV 4.6's YAML reader never returns on some malformed inputs (found by fuzzing).
Camera ParseYaml(const std::string& text, CalibrationFormat* format) {
  Node root;
  try {
    root = yaml::Parse(text);
  } catch (const yaml::ParseError& e) {
    FailAt(e.line(), e.what());
  }
  return CameraFromTree(root, format);
}

// cv::FileStorage's XML nodes as the tree yaml::Parse gives, so that one function reads the
// camera from both. Repeated keys are refused at every level: FileStorage keeps both copies and
// answers lookups with one of them, and a repeated key is a merge accident that should not pass.
Node TreeFromFileNode(const cv::FileNode& node, int depth) {
  Node n;
  if (node.isInt()) {
    n.kind = Node::Kind::kInt;
    n.number = static_cast<int>(node);
  } else if (node.isReal()) {
    n.kind = Node::Kind::kReal;
    n.number = static_cast<double>(node);
  } else if (node.isString()) {
    n.kind = Node::Kind::kString;
    n.text = static_cast<std::string>(node);
  } else if (node.isSeq() || node.isMap()) {
    // CheckWellFormedXml caps the nesting already; this keeps the recursion bounded anyway.
    if (depth > yaml::kMaxDepth) Fail("nesting deeper than " + std::to_string(yaml::kMaxDepth));
    n.kind = node.isMap() ? Node::Kind::kMap : Node::Kind::kSeq;
    std::unordered_set<std::string> seen;
    for (const cv::FileNode& child : node) {
      if (n.kind == Node::Kind::kMap) {
        std::string name = child.name();
        if (!seen.insert(name).second) Fail("duplicate key " + name);
        n.keys.push_back(std::move(name));
      }
      n.items.push_back(TreeFromFileNode(child, depth + 1));
    }
  }
  return n;
}

// OpenCV reports XML syntax errors as cv::Exception with err = the parser function name and
// func = "(<line>): <message>"; turn that into the message at that line.
[[noreturn]] void FailFromFileStorage(const cv::Exception& e) {
  const std::string& where = e.func;
  if (e.code == cv::Error::StsParseError && StartsWith(where, "(")) {
    const size_t close = where.find("):");
    if (close != std::string::npos) {
      const std::optional<double> line = ParseNumber(std::string_view(where).substr(1, close - 1));
      if (line && *line >= 1 && *line < 1e9) {
        FailAt(static_cast<int>(*line), OneLine(where.substr(close + 2)));
      }
    }
    Fail("parse error: " + OneLine(where));
  }
  Fail(std::string(kUnrecognised) + " (OpenCV: " + OneLine(e.err) + ")");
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
  // `at`: where the problem is, to name its line (by default the current position).
  auto fail = [&](const std::string& why, size_t at = std::string_view::npos) {
    at = std::min(at == std::string_view::npos ? i : at, text.size());
    const auto line = std::count(text.begin(), text.begin() + at, '\n');
    FailAt(static_cast<int>(line) + 1, "malformed XML (" + why + ")");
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
      if (i >= text.size() || text[i] != '>') fail("unterminated closing tag", name_start);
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
      // OpenCV's XML reader recurses once per level and overflows the stack somewhere above
      // 20000 levels (a 350 kB file); a calibration file needs three.
      if (open.size() > static_cast<size_t>(yaml::kMaxDepth)) {
        fail("nesting deeper than " + std::to_string(yaml::kMaxDepth) + " levels");
      }
      ++i;
    } else {
      i += 2;  // "/>"
    }
  }
  if (!open.empty()) fail("<" + std::string(open.back()) + "> is never closed");
  if (!seen_element) fail("no element");
}

// OpenCV FileStorage XML: cv::FileStorage's reader, behind the checks above (fuzzing it for
// 60 s finds nothing once they are in place).
Camera ParseXml(const std::string& text, CalibrationFormat* format) {
  // cv::FileStorage reads a C string: a NUL byte would silently cut the text short (and, in a
  // declaration, crash its XML reader: "<?xml o=\0?>", found by fuzzing).
  const size_t nul = text.find('\0');
  if (nul != std::string::npos) {
    FailAt(static_cast<int>(std::count(text.begin(), text.begin() + nul, '\n')) + 1,
           "NUL byte in a text file");
  }
  CheckWellFormedXml(text);
  Node root;
  try {
    cv::FileStorage storage(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    if (!storage.isOpened()) Fail(kUnrecognised);
    root = TreeFromFileNode(storage.root(), 0);
  } catch (const ContentError&) {
    throw;
  } catch (const cv::Exception& e) {
    FailFromFileStorage(e);
  } catch (const std::exception& e) {
    // OpenCV 4.6's YAML reader let std::length_error escape on some inputs (found by fuzzing);
    // its XML reader shares that code, so anything it throws still becomes one line.
    Fail(std::string("parse error: OpenCV's XML parser gave up (") + e.what() + ")");
  }
  return CameraFromTree(root, format);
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
    if (key.empty()) FailAt(static_cast<int>(i) + 1, "expected 'key: values'");
    if (!entries.emplace(std::string(key), line.substr(colon + 1)).second) {
      FailAt(static_cast<int>(i) + 1, "duplicate key " + std::string(key));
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
      if (StartsWith(Trim(WithoutByteOrderMark(text)), "<")) {
        result.camera = ParseXml(std::string(WithoutByteOrderMark(text)), &result.format);
      } else {
        result.camera = ParseYaml(text, &result.format);
      }
      break;
    case Container::kRosYaml:
      // ROS writes no "%YAML" directive; yaml::Parse reads the file either way.
      result.camera = ParseYaml(text, &result.format);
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
    const std::string where = e.line() > 0 ? name + ":" + std::to_string(e.line()) : name;
    throw std::runtime_error(where + ": " + OneLine(e.what()));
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

  WriteFileAtomic(path, text);
}

}  // namespace foeground
