#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace foeground {

// Writes `bytes` to `path` atomically: a hidden temporary in the same folder (unique per process
// and call, ending in ".tmp") is written and closed, each step checked, then renamed over
// `path`. Readers never see a half-written file. On any failure (folder missing, disk full, a
// file-size limit, rename refused) the temporary is removed and `path` is untouched: a file that
// existed keeps its old content, a new one is not created. Throws std::runtime_error
// "<path>: cannot write (<reason>)", "<path>: write failed (<reason>)" or
// "<path>: cannot rename into place (<reason>)", reason from errno ("No space left on device").
void WriteFileAtomic(const std::string& path, std::string_view bytes);
void WriteFileAtomic(const std::string& path, const std::vector<unsigned char>& bytes);

}  // namespace foeground
