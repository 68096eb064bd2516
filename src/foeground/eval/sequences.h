#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "foeground/core/types.h"
#include "foeground/eval/metrics.h"

namespace foeground::eval {

enum class GtFormat : std::uint8_t {
  kCdnet = 0,  // groundtruth/gt%06d.png: CDnet 2014 (numbered from 1) or foeground synth (from 0)
  kDavis = 1,  // %05d.png object masks, numbered from 0, any non-zero value = foreground
};

const char* GtFormatName(GtFormat format);

// A ground-truth sequence on disk, resolved by FindGroundTruth.
struct GroundTruthSequence {
  GtFormat format = GtFormat::kCdnet;
  std::string image_dir;  // folder holding the mask images
  // Sequence root: the folder holding groundtruth/ (CDnet, synth) or the mask folder (DAVIS).
  // ROI.bmp / ROI.jpg, temporalROI.txt and truth.jsonl are looked up here.
  std::string root_dir;
  // Mask file number = frame index + file_index_offset: 1 for CDnet (gt000001.png belongs to
  // the first input frame, in000001.jpg, which is our frame 0), 0 for synth and DAVIS.
  int file_index_offset = 0;
  std::map<int, std::string> masks;  // frame index -> mask path
  cv::Mat roi;                       // empty, or CV_8U with 0 = outside the ROI
  std::string roi_path;
  // CDnet temporalROI.txt converted to frame indices [first, last]; frames outside are not
  // evaluated.
  std::optional<std::pair<int, int>> temporal_roi;
  std::string truth_path;  // root_dir/truth.jsonl if it exists, else empty
};

// Resolves `gt_dir`, which may be: a sequence root holding groundtruth/gt*.png; the
// groundtruth folder itself; a DAVIS folder of %05d.png masks; or the parent of exactly one
// such DAVIS folder. Throws std::runtime_error explaining what was expected.
GroundTruthSequence FindGroundTruth(const std::string& gt_dir);

// Options for reading ground-truth labels.
struct GtReadOptions {
  // CDnet shadow label (50): false = not counted (like 85 and 170), true = background.
  bool shadow_is_background = false;
};

// Reads one mask and maps it to kGtBackground / kGtForeground / kGtIgnore. CDnet: 255
// foreground, 0 background, 50 / 85 / 170 ignored (50: see GtReadOptions), any other value
// >= 128 foreground, else background. DAVIS: non-zero foreground. Throws std::runtime_error.
cv::Mat ReadGroundTruthMask(const GroundTruthSequence& gt, const std::string& path,
                            const GtReadOptions& options = GtReadOptions());

// A detector output directory (`foeground run`).
struct PredictionDir {
  std::string dir;
  std::map<int, std::string> masks;  // frame index -> masks/%06d.png
  std::string frames_jsonl;          // empty if absent
  std::string vectors_csv;           // empty if absent
};

// Throws std::runtime_error if `pred_dir` is not a directory.
PredictionDir FindPrediction(const std::string& pred_dir);

// Reads a prediction mask; values >= 128 are "moving". Throws std::runtime_error.
cv::Mat ReadPredictionMask(const std::string& path);

// One line of frames.jsonl.
struct PredictedFrame {
  int frame = 0;
  std::optional<Eigen::Vector2d> foe;
  std::optional<double> speed_kmh;
  int n_vectors = 0, n_static = 0, n_moving = 0, n_outlier = 0;
  std::vector<BoxPx> objects;
};

// Throws std::runtime_error with the line number on malformed input.
std::vector<PredictedFrame> ReadPredictedFrames(const std::string& path);

// One row of vectors.csv.
struct LabelledVector {
  int frame = 0;
  std::int64_t track_id = -1;
  Eigen::Vector2d p0 = Eigen::Vector2d::Zero();  // in frame - 1
  Eigen::Vector2d p1 = Eigen::Vector2d::Zero();  // in frame
  VectorLabel label = VectorLabel::kStatic;
};

// Expects the header `frame,track_id,x0,y0,x1,y1,label`. Throws std::runtime_error.
std::vector<LabelledVector> ReadVectorsCsv(const std::string& path);

}  // namespace foeground::eval
