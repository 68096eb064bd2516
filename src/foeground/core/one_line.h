#pragma once

#include <string>

namespace foeground {

// Collapses every run of whitespace (newlines included) to one space and trims both ends: what
// reaches a terminal or a log is one line, while OpenCV's and CLI11's messages can span several.
std::string OneLine(const std::string& text);

}  // namespace foeground
