// Shared body of the calibration fuzz targets: the contract of ParseCalibration (io/calibration.h)
// is "a camera that passes Camera::Check() with a known image size, or std::runtime_error with
// one line naming the input". Anything else (a crash, a sanitizer report, another exception
// type, a multi-line message, an accepted but invalid camera) is a finding.
#pragma once

#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "foeground/io/calibration.h"

namespace foeground::fuzz {

inline void CheckParseCalibration(const std::string& text, bool (*format_ok)(CalibrationFormat)) {
  LoadedCalibration result;
  try {
    result = ParseCalibration(text, "fuzz");
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    if (what.rfind("fuzz: ", 0) != 0 || what.find('\n') != std::string::npos) std::abort();
    return;
  }
  // Accepted: the camera must be one the pipeline can use.
  result.camera.Check();  // throws (-> uncaught, a finding) when invalid
  if (result.camera.width <= 0 || result.camera.height <= 0) std::abort();
  if (!format_ok(result.format)) std::abort();
}

}  // namespace foeground::fuzz
