// libFuzzer target: ROS camera_info YAML (no %YAML directive) through ParseCalibration. Inputs
// the sniffer would send to another parser are rejected (-1 keeps them out of the corpus), so
// the time goes to the ROS path: sniffed by its column-0 camera_matrix key, read by
// yaml::Parse.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/calibration_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (text.find("camera_matrix:") == std::string::npos) return -1;
  for (const char* other : {"P_rect_", "S_rect_", "calib_time", "%YAML", "<"}) {
    if (text.find(other) != std::string::npos) return -1;
  }
  foeground::fuzz::CheckParseCalibration(text, foeground::fuzz::IsFileStorageFormat);
  foeground::fuzz::CheckYamlReader(text);
  return 0;
}
