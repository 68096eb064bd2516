// libFuzzer target: OpenCV FileStorage YAML calibration files through ParseCalibration, which
// reads them with yaml::Parse (io/yaml_reader.h). Inputs that do not start with "%YAML" get the
// directive, so every input reaches the YAML reader rather than being refused by the sniffer.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/calibration_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string text(reinterpret_cast<const char*>(data), size);
  if (text.rfind("%YAML", 0) != 0) text = "%YAML:1.0\n" + text;
  foeground::fuzz::CheckParseCalibration(text, foeground::fuzz::IsFileStorageFormat);
  foeground::fuzz::CheckYamlReader(text);
  return 0;
}
