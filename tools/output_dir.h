#pragma once

#include <string>

namespace foeground::tools {

// Refuses to mix a new run's outputs with an old one's: a directory that already holds results
// (frames.jsonl, vectors.csv, tracks.csv, overlay.mp4, masks/, overlay/) needs `overwrite`, which
// removes exactly those (nothing else in the directory). UsageError when they are there without
// `overwrite` or when `out` is not a directory; std::runtime_error when one cannot be removed.
// Used by `run --out` and `bench --write`.
void PrepareOutputDirectory(const std::string& out, bool overwrite);

}  // namespace foeground::tools
