#include "tools/output_dir.h"

#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "tools/commands.h"

namespace foeground::tools {

void PrepareOutputDirectory(const std::string& out, bool overwrite) {
  namespace fs = std::filesystem;
  static const char* const kOutputs[] = {"frames.jsonl", "vectors.csv", "tracks.csv",
                                         "overlay.mp4",  "masks",       "overlay"};
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec)) throw UsageError(out + ": exists and is not a directory");
  bool has_results = false;
  for (const char* name : kOutputs) has_results = has_results || fs::exists(fs::path(out) / name);
  if (!has_results) return;
  if (!overwrite) throw UsageError(out + ": already holds results (use --overwrite)");
  for (const char* name : kOutputs) {
    fs::remove_all(fs::path(out) / name, ec);
    if (ec) {
      throw std::runtime_error((fs::path(out) / name).string() +
                               ": cannot remove: " + ec.message());
    }
  }
}

}  // namespace foeground::tools
