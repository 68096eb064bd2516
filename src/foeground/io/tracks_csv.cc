#include "foeground/io/tracks_csv.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <unordered_set>

#include "foeground/io/atomic_file.h"

namespace foeground {
namespace {

constexpr const char* kTracksHeader = "frame,track_id,x,y";
constexpr const char* kTracksApertureHeader =
    "frame,track_id,x,y,aperture_xx,aperture_xy,aperture_yy";
constexpr const char* kLabelsHeader = "frame,track_id,label,p_moving";

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  return s;
}

std::vector<std::string_view> Split(std::string_view line) {
  std::vector<std::string_view> fields;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    fields.push_back(Trim(line.substr(start, comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

// Parses the whole field or fails: "12abc", "", "1e3" for an integer are all errors.
template <typename T>
bool ParseWhole(std::string_view s, T* value) {
  if (s.empty()) return false;
  const char* end = s.data() + s.size();
  const auto [ptr, ec] = std::from_chars(s.data(), end, *value);
  return ec == std::errc() && ptr == end;
}

std::vector<TrackFrame> ReadTracks(std::istream& in, const std::string& path) {
  std::vector<TrackFrame> frames;
  // Track ids of the current frame (rows are sorted, so duplicates can only be within it).
  std::unordered_set<std::int64_t> ids;
  std::string line;
  int line_no = 0;
  bool with_aperture = false;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(path + ":" + std::to_string(line_no) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view text = Trim(line);
    if (line_no == 1) {
      with_aperture = text == kTracksApertureHeader;
      if (text != kTracksHeader && !with_aperture) {
        fail("expected the header '" + std::string(kTracksHeader) + "' or '" +
             kTracksApertureHeader + "', got '" + std::string(text.substr(0, 60)) + "'");
      }
      continue;
    }
    if (text.empty()) fail("empty line");
    const std::vector<std::string_view> f = Split(text);
    if (!with_aperture && f.size() != 4) {
      fail("expected 4 columns (frame,track_id,x,y), got " + std::to_string(f.size()));
    }
    if (with_aperture && f.size() != 7) {
      fail("expected 7 columns (" + std::string(kTracksApertureHeader) + "), got " +
           std::to_string(f.size()));
    }
    int frame = 0;
    std::int64_t track_id = 0;
    double x = 0.0, y = 0.0;
    if (!ParseWhole(f[0], &frame)) fail("frame: not an integer: '" + std::string(f[0]) + "'");
    if (frame < 0) fail("frame: must be >= 0, got " + std::to_string(frame));
    if (!ParseWhole(f[1], &track_id)) {
      fail("track_id: not an integer: '" + std::string(f[1]) + "'");
    }
    if (!ParseWhole(f[2], &x)) fail("x: not a number: '" + std::string(f[2]) + "'");
    if (!ParseWhole(f[3], &y)) fail("y: not a number: '" + std::string(f[3]) + "'");
    if (!std::isfinite(x)) fail("x: must be finite, got '" + std::string(f[2]) + "'");
    if (!std::isfinite(y)) fail("y: must be finite, got '" + std::string(f[3]) + "'");
    if (frames.empty() || frame > frames.back().frame) {
      frames.push_back({frame, {}});
      ids.clear();
    } else if (frame < frames.back().frame) {
      fail("frame " + std::to_string(frame) + " after frame " +
           std::to_string(frames.back().frame) + ": rows must be sorted by frame");
    }
    if (!ids.insert(track_id).second) {
      fail("track " + std::to_string(track_id) + " appears twice in frame " +
           std::to_string(frame));
    }
    TrackObservation o{track_id, Eigen::Vector2d(x, y)};
    if (with_aperture) {
      static const char* const kNames[3] = {"aperture_xx", "aperture_xy", "aperture_yy"};
      double a[3];
      for (int k = 0; k < 3; ++k) {
        const std::string_view field = f[4 + k];
        if (!ParseWhole(field, &a[k])) {
          fail(std::string(kNames[k]) + ": not a number: '" + std::string(field) + "'");
        }
        if (!std::isfinite(a[k])) {
          fail(std::string(kNames[k]) + ": must be finite, got '" + std::string(field) + "'");
        }
      }
      o.aperture << a[0], a[1], a[1], a[2];
      // The check TrackClassifier::AddFrame makes, here with the line number.
      if (!IsValidAperture(o.aperture)) {
        fail(
            "aperture: must be positive definite (aperture_xx > 0, aperture_xx aperture_yy - "
            "aperture_xy^2 > 0)");
      }
    }
    frames.back().points.push_back(o);
  }
  if (in.bad()) throw std::runtime_error(path + ": read error");
  if (line_no == 0) throw std::runtime_error(path + ": empty file (expected a header)");
  return frames;
}

}  // namespace

std::vector<TrackFrame> ReadTracksCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  return ReadTracks(in, path);
}

std::vector<TrackFrame> ParseTracksCsv(const std::string& text, const std::string& name) {
  std::istringstream in(text);
  return ReadTracks(in, name);
}

void WriteTrackLabelsCsv(const std::string& path, const std::vector<FrameResult>& results) {
  std::string text = std::string(kLabelsHeader) + "\n";
  char buf[96];
  for (const FrameResult& r : results) {
    for (size_t i = 0; i < r.vectors.size(); ++i) {
      // Clamped so that the documented range holds even for a rounding error upstream.
      const double p = std::clamp(r.p_moving[i], 0.0, 1.0);
      std::snprintf(buf, sizeof(buf), "%d,%lld,%s,%.6f\n", r.frame_index,
                    static_cast<long long>(r.vectors[i].track_id), LabelName(r.labels[i]), p);
      text += buf;
    }
  }
  WriteFileAtomic(path, text);
}

}  // namespace foeground
