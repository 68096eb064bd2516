// libFuzzer target: KITTI calib_cam_to_cam.txt through ParseCalibration. A "calib_time" first
// line makes the sniffer pick the KITTI parser for every input.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/calibration_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  if (text.rfind("calib_time:", 0) != 0) text = "calib_time: fuzz\n" + text;
  foeground::fuzz::CheckParseCalibration(text, [](foeground::CalibrationFormat f) {
    return f == foeground::CalibrationFormat::kKitti;
  });
  return 0;
}
