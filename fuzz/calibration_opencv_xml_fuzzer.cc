// libFuzzer target: OpenCV FileStorage XML calibration files through ParseCalibration. Inputs
// that do not start with '<' get an XML declaration, so every input takes the XML path (the
// well-formedness check, then cv::FileStorage) rather than being refused by the sniffer.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/calibration_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  if (text.rfind("<", 0) != 0) text = "<?xml version=\"1.0\"?>\n" + text;
  foeground::fuzz::CheckParseCalibration(text, foeground::fuzz::IsFileStorageFormat);
  return 0;
}
