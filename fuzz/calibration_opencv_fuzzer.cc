// libFuzzer target: OpenCV FileStorage calibration files (YAML and XML) through
// ParseCalibration. Inputs that do not start like an XML file get the "%YAML:1.0" directive,
// so every input reaches cv::FileStorage rather than being refused by the format sniffer.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/calibration_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  if (text.rfind("<", 0) != 0 && text.rfind("%YAML", 0) != 0) text = "%YAML:1.0\n" + text;
  foeground::fuzz::CheckParseCalibration(text, [](foeground::CalibrationFormat f) {
    // Without "dt" in camera_matrix the YAML reads as the ROS dialect; both are FileStorage.
    return f == foeground::CalibrationFormat::kOpenCv ||
           f == foeground::CalibrationFormat::kRosCameraInfo;
  });
  return 0;
}
