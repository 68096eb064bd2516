#include "foeground/eval/sequences.h"

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

namespace foeground::eval {
namespace {

namespace fs = std::filesystem;

// Parses names of the form <prefix><digits exactly n><suffix>; returns -1 otherwise.
int NumberedName(const std::string& name, const std::string& prefix, int digits,
                 const std::string& suffix) {
  if (name.size() != prefix.size() + digits + suffix.size()) return -1;
  if (name.compare(0, prefix.size(), prefix) != 0) return -1;
  if (name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) return -1;
  int v = 0;
  for (int i = 0; i < digits; ++i) {
    const char c = name[prefix.size() + i];
    if (!std::isdigit(static_cast<unsigned char>(c))) return -1;
    v = v * 10 + (c - '0');
  }
  return v;
}

std::map<int, std::string> ListNumbered(const fs::path& dir, const std::string& prefix, int digits,
                                        const std::string& suffix) {
  std::map<int, std::string> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file()) continue;
    const int n = NumberedName(e.path().filename().string(), prefix, digits, suffix);
    if (n >= 0) out[n] = e.path().string();
  }
  return out;
}

void LoadCdnetExtras(GroundTruthSequence* gt) {
  const fs::path root(gt->root_dir);
  for (const char* name : {"ROI.bmp", "ROI.jpg", "ROI.png"}) {
    const fs::path p = root / name;
    if (!fs::exists(p)) continue;
    cv::Mat roi = cv::imread(p.string(), cv::IMREAD_GRAYSCALE);
    if (roi.empty()) throw std::runtime_error("cannot read ROI " + p.string());
    // JPEG ROIs are not exactly 0/255.
    gt->roi = roi >= 128;
    gt->roi_path = p.string();
    break;
  }
  const fs::path troi = root / "temporalROI.txt";
  if (fs::exists(troi)) {
    std::ifstream in(troi);
    int first = 0, last = 0;
    if (!(in >> first >> last) || last < first) {
      throw std::runtime_error("malformed " + troi.string() + " (expected 'first last')");
    }
    gt->temporal_roi = std::make_pair(first - gt->file_index_offset, last - gt->file_index_offset);
  }
}

}  // namespace

const char* GtFormatName(GtFormat format) { return format == GtFormat::kDavis ? "davis" : "cdnet"; }

GroundTruthSequence FindGroundTruth(const std::string& gt_dir) {
  const fs::path dir(gt_dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw std::runtime_error("not a directory: " + gt_dir);
  GroundTruthSequence gt;
  auto finish_cdnet = [&](const fs::path& images, const fs::path& root,
                          std::map<int, std::string> files) {
    gt.format = GtFormat::kCdnet;
    gt.image_dir = images.string();
    gt.root_dir = root.string();
    // Ours start at gt000000.png = frame 0; CDnet's at gt000001.png = first input frame.
    gt.file_index_offset = files.count(0) ? 0 : 1;
    for (const auto& [n, path] : files) gt.masks[n - gt.file_index_offset] = path;
    LoadCdnetExtras(&gt);
  };
  if (auto files = ListNumbered(dir / "groundtruth", "gt", 6, ".png"); !files.empty()) {
    finish_cdnet(dir / "groundtruth", dir, std::move(files));
  } else if (auto here = ListNumbered(dir, "gt", 6, ".png"); !here.empty()) {
    const fs::path abs = fs::absolute(dir).lexically_normal();
    finish_cdnet(dir, abs.has_parent_path() ? abs.parent_path() : abs, std::move(here));
  } else if (auto davis = ListNumbered(dir, "", 5, ".png"); !davis.empty()) {
    gt.format = GtFormat::kDavis;
    gt.image_dir = gt.root_dir = dir.string();
    gt.masks = std::move(davis);
  } else {
    std::vector<fs::path> candidates;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      if (e.is_directory() && !ListNumbered(e.path(), "", 5, ".png").empty()) {
        candidates.push_back(e.path());
      }
    }
    if (candidates.size() != 1) {
      throw std::runtime_error(
          gt_dir +
          ": no ground truth found (expected groundtruth/gt%06d.png, gt%06d.png or "
          "DAVIS %05d.png masks" +
          (candidates.size() > 1 ? std::string(", or one sub-folder of them; found ") +
                                       std::to_string(candidates.size())
                                 : std::string()) +
          ")");
    }
    gt.format = GtFormat::kDavis;
    gt.image_dir = gt.root_dir = candidates[0].string();
    gt.masks = ListNumbered(candidates[0], "", 5, ".png");
  }
  const fs::path truth = fs::path(gt.root_dir) / "truth.jsonl";
  if (fs::exists(truth)) gt.truth_path = truth.string();
  return gt;
}

cv::Mat ReadGroundTruthMask(const GroundTruthSequence& gt, const std::string& path,
                            const GtReadOptions& options) {
  const cv::Mat raw = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (raw.empty()) throw std::runtime_error("cannot read ground-truth mask " + path);
  cv::Mat out(raw.size(), CV_8U);
  for (int y = 0; y < raw.rows; ++y) {
    const unsigned char* r = raw.ptr<unsigned char>(y);
    unsigned char* o = out.ptr<unsigned char>(y);
    for (int x = 0; x < raw.cols; ++x) {
      const unsigned char v = r[x];
      if (gt.format == GtFormat::kDavis) {
        o[x] = v ? kGtForeground : kGtBackground;
      } else if (v == 85 || v == 170 || (v == 50 && !options.shadow_is_background)) {
        o[x] = kGtIgnore;
      } else {
        o[x] = v >= 128 ? kGtForeground : kGtBackground;
      }
    }
  }
  return out;
}

PredictionDir FindPrediction(const std::string& pred_dir) {
  const fs::path dir(pred_dir);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw std::runtime_error("not a directory: " + pred_dir);
  PredictionDir p;
  p.dir = pred_dir;
  p.masks = ListNumbered(dir / "masks", "", 6, ".png");
  if (fs::exists(dir / "frames.jsonl")) p.frames_jsonl = (dir / "frames.jsonl").string();
  if (fs::exists(dir / "vectors.csv")) p.vectors_csv = (dir / "vectors.csv").string();
  return p;
}

cv::Mat ReadPredictionMask(const std::string& path) {
  const cv::Mat raw = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (raw.empty()) throw std::runtime_error("cannot read prediction mask " + path);
  return raw >= 128;
}

std::vector<PredictedFrame> ReadPredictedFrames(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<PredictedFrame> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    try {
      const nlohmann::json j = nlohmann::json::parse(line);
      PredictedFrame f;
      if (!j.contains("frame") || !j["frame"].is_number_integer()) {
        throw std::runtime_error("'frame' missing or not an integer");
      }
      f.frame = j["frame"].get<int>();
      if (j.contains("foe") && !j["foe"].is_null()) {
        if (!j["foe"].is_array() || j["foe"].size() != 2) throw std::runtime_error("bad 'foe'");
        f.foe = Eigen::Vector2d(j["foe"][0].get<double>(), j["foe"][1].get<double>());
      }
      if (j.contains("speed_kmh") && !j["speed_kmh"].is_null()) {
        f.speed_kmh = j["speed_kmh"].get<double>();
      }
      f.n_vectors = j.value("n_vectors", 0);
      f.n_static = j.value("n_static", 0);
      f.n_moving = j.value("n_moving", 0);
      f.n_outlier = j.value("n_outlier", 0);
      if (j.contains("objects")) {
        for (const auto& o : j["objects"]) {
          if (!o.contains("box") || !o["box"].is_array() || o["box"].size() != 4) {
            throw std::runtime_error("object without a 4-number 'box'");
          }
          f.objects.push_back({o["box"][0].get<double>(), o["box"][1].get<double>(),
                               o["box"][2].get<double>(), o["box"][3].get<double>()});
        }
      }
      out.push_back(std::move(f));
    } catch (const std::exception& e) {
      throw std::runtime_error(path + ":" + std::to_string(n) + ": " + e.what());
    }
  }
  return out;
}

std::vector<LabelledVector> ReadVectorsCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + ": empty file");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != "frame,track_id,x0,y0,x1,y1,label") {
    throw std::runtime_error(path + ": unexpected header '" + line + "'");
  }
  std::vector<LabelledVector> out;
  for (int n = 2; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string item; std::getline(ss, item, ',');) f.push_back(item);
    auto fail = [&](const std::string& why) {
      throw std::runtime_error(path + ":" + std::to_string(n) + ": " + why);
    };
    if (f.size() != 7) fail("expected 7 fields");
    LabelledVector v;
    char* end = nullptr;
    auto num = [&](const std::string& s) {
      const double d = std::strtod(s.c_str(), &end);
      if (s.empty() || *end != '\0') fail("not a number: '" + s + "'");
      return d;
    };
    v.frame = static_cast<int>(num(f[0]));
    v.track_id = static_cast<std::int64_t>(num(f[1]));
    v.p0 = {num(f[2]), num(f[3])};
    v.p1 = {num(f[4]), num(f[5])};
    if (f[6] == "static") {
      v.label = VectorLabel::kStatic;
    } else if (f[6] == "moving") {
      v.label = VectorLabel::kMoving;
    } else if (f[6] == "outlier") {
      v.label = VectorLabel::kOutlier;
    } else {
      fail("label must be static, moving or outlier, got '" + f[6] + "'");
    }
    out.push_back(v);
  }
  return out;
}

}  // namespace foeground::eval
