// libFuzzer target: the tracks CSV of `foeground classify` (io/tracks_csv.h) through
// ParseTracksCsv. Its contract: every row becomes one point or the whole input is refused with
// a std::runtime_error "fuzz:<line>: ..." (or "fuzz: ..."), on one line. An accepted input must
// hold what the header promises: frames >= 0 in increasing order, finite coordinates, each
// track at most once per frame, and exactly one point per data row.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <stdexcept>
#include <string>

#include "foeground/io/tracks_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<foeground::TrackFrame> frames;
  try {
    frames = foeground::ParseTracksCsv(text, "fuzz");
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    if (what.rfind("fuzz:", 0) != 0 || what.find('\n') != std::string::npos) std::abort();
    return 0;
  }
  // Rows as std::getline counts them: the lines, less an empty last one, less the header.
  size_t lines = static_cast<size_t>(std::count(text.begin(), text.end(), '\n'));
  if (!text.empty() && text.back() != '\n') ++lines;
  size_t points = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].frame < 0 || (i > 0 && frames[i].frame <= frames[i - 1].frame)) std::abort();
    if (frames[i].points.empty()) std::abort();
    std::set<std::int64_t> ids;
    for (const foeground::TrackObservation& p : frames[i].points) {
      if (!p.p.allFinite() || !ids.insert(p.track_id).second) std::abort();
    }
    points += frames[i].points.size();
  }
  if (lines == 0 || points != lines - 1) std::abort();
  return 0;
}
