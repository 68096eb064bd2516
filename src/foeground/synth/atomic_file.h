#pragma once

#include <string>
#include <vector>

namespace foeground::synth {

// Writes `bytes` to `path` atomically: a sibling temporary file is written, flushed and then
// renamed over `path`, so readers never see a half-written file. Throws std::runtime_error.
void WriteFileAtomic(const std::string& path, const std::string& bytes);
void WriteFileAtomic(const std::string& path, const std::vector<unsigned char>& bytes);

}  // namespace foeground::synth
