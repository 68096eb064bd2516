// Shared body of the calibration fuzz targets: the contract of ParseCalibration (io/calibration.h)
// is "a camera that passes Camera::Check() with a known image size, or std::runtime_error with
// one line naming the input (and the line, when there is one)". Anything else (a crash, a
// sanitizer report, another exception type, a multi-line message, an accepted but invalid camera,
// a run past libFuzzer's -timeout) is a finding.
#pragma once

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "foeground/io/calibration.h"
#include "foeground/io/yaml_reader.h"

namespace foeground::fuzz {

// "fuzz: ..." or "fuzz:<line>: ..." (line >= 1, no leading zero), on one line.
inline bool IsOneLineMessageNamingTheInput(const std::string& what) {
  if (what.find('\n') != std::string::npos || what.rfind("fuzz:", 0) != 0) return false;
  size_t i = 5;
  while (i < what.size() && std::isdigit(static_cast<unsigned char>(what[i]))) ++i;
  if (i == 5) return what.compare(5, 1, " ") == 0;
  return what[5] != '0' && what.compare(i, 2, ": ") == 0;
}

// The two YAML dialects (OpenCV, ROS) differ only in camera_matrix's "dt", so any FileStorage
// YAML or XML input may come back as either.
inline bool IsFileStorageFormat(CalibrationFormat f) {
  return f == CalibrationFormat::kOpenCv || f == CalibrationFormat::kRosCameraInfo;
}

inline void CheckParseCalibration(const std::string& text, bool (*format_ok)(CalibrationFormat)) {
  LoadedCalibration result;
  try {
    result = ParseCalibration(text, "fuzz");
  } catch (const std::runtime_error& e) {
    if (!IsOneLineMessageNamingTheInput(e.what())) std::abort();
    return;
  }
  // Accepted: the camera must be one the pipeline can use.
  result.camera.Check();  // throws (-> uncaught, a finding) when invalid
  if (result.camera.width <= 0 || result.camera.height <= 0) std::abort();
  if (!format_ok(result.format)) std::abort();
}

// The tree yaml::Parse promises (io/yaml_reader.h).
inline void CheckYamlTree(const yaml::Node& n, int depth, int lines) {
  using Kind = yaml::Node::Kind;
  if (depth > yaml::kMaxDepth || n.line < 0 || n.line > lines) std::abort();
  if (n.kind != Kind::kMap && !n.keys.empty()) std::abort();
  if (n.kind == Kind::kMap && n.keys.size() != n.items.size()) std::abort();
  if ((n.kind != Kind::kMap && n.kind != Kind::kSeq) && !n.items.empty()) std::abort();
  if (n.kind == Kind::kInt &&
      (n.number != std::floor(n.number) || n.number < -2147483648.0 || n.number > 2147483647.0)) {
    std::abort();
  }
  for (const yaml::Node& child : n.items) CheckYamlTree(child, depth + 1, lines);
}

// yaml::Parse's own contract: a map whose nodes keep the documented shape, or a ParseError at
// a line of the text with a one-line message.
inline void CheckYamlReader(const std::string& text) {
  const int lines = static_cast<int>(std::count(text.begin(), text.end(), '\n')) + 1;
  try {
    const yaml::Node root = yaml::Parse(text);
    if (root.kind != yaml::Node::Kind::kMap) std::abort();
    CheckYamlTree(root, 0, lines);
  } catch (const yaml::ParseError& e) {
    const std::string what = e.what();
    if (e.line() < 1 || e.line() > lines || what.empty() || what.find('\n') != std::string::npos) {
      std::abort();
    }
  }
}

}  // namespace foeground::fuzz
