#pragma once

#include <string>
#include <vector>

#include "foeground/detect/frame_result.h"
#include "foeground/detect/track_classifier.h"

namespace foeground {

// Reads a tracks CSV (README "classify"): header `frame,track_id,x,y`, then one row per tracked
// point; x, y in pixels of the original (distorted) image. Or header
// `frame,track_id,x,y,aperture_xx,aperture_xy,aperture_yy`: each point also carries its
// TrackObservation::aperture (symmetric, positive definite; `foeground run --write-tracks`
// writes this form). Any number of tracks may start and
// end at any frame; rows must be sorted by frame (ties in any order). One TrackFrame per
// distinct frame number, in file order, its points in row order.
//
// Strict: every row is used or the whole file is rejected. Throws std::runtime_error with a
// one-line what() "<path>:<line>: <problem>" for a missing or wrong header, a wrong column
// count, an empty line, a non-numeric field, a non-finite x or y (or aperture value), an
// aperture that is not positive definite, a negative frame, a frame
// smaller than the row before (unsorted), and a (frame, track_id) that occurs twice; and
// "<path>: ..." when the file cannot be read.
std::vector<TrackFrame> ReadTracksCsv(const std::string& path);

// ReadTracksCsv on text already in memory, with `name` in place of the path in messages. For
// callers that hold the text (the fuzzer): the same parser, no temporary file.
std::vector<TrackFrame> ParseTracksCsv(const std::string& text, const std::string& name);

// Writes the labels of classified frames as CSV `frame,track_id,label,p_moving`: one row per
// vector of each result (a point whose track also has a point at frame - 1), label static,
// moving or outlier, p_moving in [0, 1]. Written under a temporary name in the same folder and
// renamed into place: no half-written file ever has the name, and a failed write leaves an
// existing file untouched. Throws std::runtime_error "<path>: ..." when it cannot write.
void WriteTrackLabelsCsv(const std::string& path, const std::vector<FrameResult>& results);

}  // namespace foeground
