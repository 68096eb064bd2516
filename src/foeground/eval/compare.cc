#include "foeground/eval/compare.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "foeground/baselines/foeground_method.h"
#include "foeground/baselines/mask_method.h"
#include "foeground/synth/truth.h"

namespace foeground::eval {
namespace {

constexpr const char* kOurModes[] = {"geometric", "paper"};

bool IsOurMode(const std::string& name) {
  return std::find(std::begin(kOurModes), std::end(kOurModes), name) != std::end(kOurModes);
}

std::string JoinNames(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

std::string SizeText(cv::Size s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

nlohmann::json Num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json Opt(const std::optional<double>& v) { return v ? Num(*v) : nlohmann::json(nullptr); }

nlohmann::json CountsJson(const ConfusionCounts& c) {
  return {{"tp", c.tp}, {"fp", c.fp}, {"tn", c.tn}, {"fn", c.fn}};
}

nlohmann::json MetricsJson(const CdnetMetrics& m) {
  return {{"recall", Num(m.recall)},
          {"specificity", Num(m.specificity)},
          {"fpr", Num(m.fpr)},
          {"fnr", Num(m.fnr)},
          {"pwc", Num(m.pwc)},
          {"precision", Num(m.precision)},
          {"f_measure", Num(m.f_measure)}};
}

std::string Fmt(double v, int decimals) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

// One method being compared, with what it has produced so far.
struct Runner {
  std::unique_ptr<MaskMethod> method;
  FoegroundMethod* ours = nullptr;       // == method.get() for our modes, else null
  std::vector<PredictedFrame> ego_pred;  // our modes: FOE and speed per frame >= 1
  CompareRow row;
};

}  // namespace

std::vector<std::string> CompareMethodNames() {
  std::vector<std::string> names(std::begin(kOurModes), std::end(kOurModes));
  for (const std::string& n : MaskMethodNames()) names.push_back(n);
  return names;
}

std::vector<std::string> ParseMethodList(const std::string& list) {
  std::vector<std::string> names;
  std::stringstream ss(list);
  std::string item;
  const auto blank = [](unsigned char c) { return std::isspace(c) != 0; };
  while (std::getline(ss, item, ',')) {
    item.erase(item.begin(), std::find_if_not(item.begin(), item.end(), blank));
    item.erase(std::find_if_not(item.rbegin(), item.rend(), blank).base(), item.end());
    if (item.empty()) throw std::invalid_argument("methods: empty entry in '" + list + "'");
    names.push_back(item);
  }
  // getline drops a trailing empty field ("mog2,"): still a typo worth reporting.
  if (list.empty() || list.back() == ',') {
    throw std::invalid_argument("methods: empty entry in '" + list + "'");
  }
  return names;
}

void CompareOptions::Check() const {
  if (methods.empty()) throw std::invalid_argument("methods: at least one method is needed");
  const std::vector<std::string> known = CompareMethodNames();
  std::set<std::string> seen;
  for (const std::string& m : methods) {
    if (std::find(known.begin(), known.end(), m) == known.end()) {
      throw std::invalid_argument("methods: unknown method '" + m +
                                  "' (accepted: " + JoinNames(known) + ")");
    }
    if (!seen.insert(m).second) {
      throw std::invalid_argument("methods: '" + m + "' is listed twice");
    }
  }
  if (gt_dir.empty()) throw std::invalid_argument("gt_dir: must be set");
  if (camera) camera->Check();
  if (camera_height_m && !(std::isfinite(*camera_height_m) && *camera_height_m > 0.0)) {
    throw std::invalid_argument("camera_height_m: must be a finite value > 0");
  }
  if (fps && !(std::isfinite(*fps) && *fps > 0.0)) {
    throw std::invalid_argument("fps: must be a finite value > 0");
  }
  if (!ignore_mask.empty() && ignore_mask.type() != CV_8UC1) {
    throw std::invalid_argument("ignore_mask: must be 8-bit single-channel");
  }
  if (max_frames < 0) throw std::invalid_argument("max_frames: must be >= 0 (0 = all)");
  if (!(min_speed_for_percent_kmh >= 0.0) || !std::isfinite(min_speed_for_percent_kmh)) {
    throw std::invalid_argument("min_speed_for_percent_kmh: must be a finite value >= 0");
  }
  pipeline.Check();
  baselines.Check();
}

CompareReport Compare(const CompareOptions& options, FrameSource& source,
                      const std::string& input) {
  options.Check();
  CompareReport r;
  r.input = input.empty() ? source.description() : input;
  r.gt_dir = options.gt_dir;
  try {
    r.gt = FindGroundTruth(options.gt_dir);
    std::vector<synth::FrameTruth> truth;
    if (!r.gt.truth_path.empty()) truth = synth::ReadTruthJsonl(r.gt.truth_path);

    cv::Mat frame;
    if (!source.Read(&frame)) {
      throw std::runtime_error(source.error().empty() ? r.input + ": no frame could be read"
                                                      : source.error());
    }
    r.frame_size = frame.size();

    r.approximate_camera = !options.camera;
    r.camera = options.camera ? *options.camera
                              : Camera::Approximate(r.frame_size.width, r.frame_size.height);
    if (r.camera.width > 0 && r.camera.height > 0 &&
        cv::Size(r.camera.width, r.camera.height) != r.frame_size) {
      throw std::runtime_error("the calibration is for " +
                               SizeText({r.camera.width, r.camera.height}) + " images but " +
                               r.input + " is " + SizeText(r.frame_size));
    }
    if (!options.ignore_mask.empty() && options.ignore_mask.size() != r.frame_size) {
      throw std::runtime_error("ignore mask is " + SizeText(options.ignore_mask.size()) +
                               " but frames are " + SizeText(r.frame_size));
    }
    r.fps = options.fps ? options.fps : r.camera.fps ? r.camera.fps : source.fps();
    if (!r.approximate_camera) {
      r.camera_height_m =
          options.camera_height_m ? options.camera_height_m : r.camera.camera_height_m;
    }
    if (r.approximate_camera) {
      r.notes.push_back(
          "no calibration: our modes use an approximate camera (focal length = "
          "image width, centred principal point); speed is not estimated");
    } else if (!r.camera_height_m) {
      r.notes.push_back("camera height unknown: speed is not estimated");
    }
    if (!r.fps) r.notes.push_back("frame rate unknown: speed is not estimated");
    if (r.gt.truth_path.empty()) {
      r.notes.push_back("no truth.jsonl next to the ground truth: FOE and speed errors skipped");
    }

    std::vector<Runner> runners;
    for (const std::string& m : options.methods) {
      Runner run;
      if (IsOurMode(m)) {
        PipelineOptions po = options.pipeline;
        po.mode = ParseDetectionMode(m);
        auto ours = std::make_unique<FoegroundMethod>(r.camera, r.camera_height_m, r.fps,
                                                      r.frame_size, po, options.ignore_mask);
        run.ours = ours.get();
        run.method = std::move(ours);
      } else {
        run.method = CreateMaskMethod(m, options.baselines);
      }
      run.row.method = m;
      run.row.name = run.method->name();
      runners.push_back(std::move(run));
    }

    using Clock = std::chrono::steady_clock;
    int index = 0;
    while (true) {
      if (frame.size() != r.frame_size) {
        throw std::runtime_error(r.input + ": frame " + std::to_string(index) + " is " +
                                 SizeText(frame.size()) + ", expected " + SizeText(r.frame_size));
      }
      // The methods take BGR; a grey source is converted once, outside the timed part.
      if (frame.channels() == 1) cv::cvtColor(frame, frame, cv::COLOR_GRAY2BGR);

      cv::Mat gt_mask;
      const auto gt_it = r.gt.masks.find(index);
      if (gt_it == r.gt.masks.end()) {
        ++r.frames_without_gt;
      } else if (r.gt.temporal_roi &&
                 (index < r.gt.temporal_roi->first || index > r.gt.temporal_roi->second)) {
        ++r.frames_outside_temporal_roi;
      } else {
        gt_mask = ReadGroundTruthMask(r.gt, gt_it->second, options.gt_read);
        ++r.frames_scored;
      }

      for (Runner& run : runners) {
        const Clock::time_point start = Clock::now();
        const cv::Mat mask = run.method->Apply(frame);
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
        CompareFrame f;
        f.frame = index;
        f.ms = ms;
        run.row.total_ms += ms;
        if (!gt_mask.empty()) {
          try {
            f.counts = CountMaskPixels(mask, gt_mask, r.gt.roi);
          } catch (const std::invalid_argument& e) {
            throw std::runtime_error(run.row.method + ", frame " + std::to_string(index) + ": " +
                                     e.what());
          }
          f.scored = true;
          run.row.counts += f.counts;
        }
        run.row.frames.push_back(f);
        // frames.jsonl, which `foeground eval` scores, starts at frame 1: same here.
        if (run.ours && index >= 1) {
          const FrameResult& res = run.ours->last_result();
          PredictedFrame p;
          p.frame = index;
          p.foe = res.foe;
          p.speed_kmh = res.speed_kmh;
          run.ego_pred.push_back(p);
        }
      }
      ++index;
      r.frames_processed = index;
      if (options.progress) options.progress(index);
      if (options.max_frames > 0 && index >= options.max_frames) break;
      // A fresh Mat per frame: a method may keep a shallow reference to the previous frame,
      // which a decoder reusing the buffer would overwrite.
      frame = cv::Mat();
      if (!source.Read(&frame)) {
        if (!source.error().empty()) throw std::runtime_error(source.error());
        break;
      }
    }
    for (const auto& entry : r.gt.masks) r.gt_frames_not_processed += entry.first >= index;

    for (Runner& run : runners) {
      run.row.metrics = ComputeCdnetMetrics(run.row.counts);
      run.row.ms_per_frame = run.row.total_ms / r.frames_processed;
      if (run.ours && !truth.empty()) {
        run.row.ego = EvaluateEgoMotion(run.ego_pred, truth, options.min_speed_for_percent_kmh);
      }
      r.rows.push_back(std::move(run.row));
    }
    if (r.frames_scored == 0) {
      r.notes.push_back("no processed frame has ground truth: every metric is undefined");
    }
    if (r.gt_frames_not_processed > 0) {
      r.notes.push_back(std::to_string(r.gt_frames_not_processed) +
                        " ground-truth frames lie beyond the last processed frame: not scored");
    }
    r.success = true;
  } catch (const std::exception& e) {
    r.error = e.what();
    r.rows.clear();
  }
  return r;
}

nlohmann::json CompareReportToJson(const CompareReport& r) {
  nlohmann::json j;
  j["success"] = r.success;
  if (!r.success) j["error"] = r.error;
  j["input"] = r.input;
  j["gt_dir"] = r.gt_dir;
  j["ground_truth"] = GroundTruthToJson(r.gt);
  j["frame_size"] = {r.frame_size.width, r.frame_size.height};
  j["frames_processed"] = r.frames_processed;
  j["frames_scored"] = r.frames_scored;
  j["frames_without_gt"] = r.frames_without_gt;
  j["frames_outside_temporal_roi"] = r.frames_outside_temporal_roi;
  j["gt_frames_not_processed"] = r.gt_frames_not_processed;
  j["camera"] = {{"approximate", r.approximate_camera},
                 {"fx", r.camera.fx()},
                 {"fy", r.camera.fy()},
                 {"cx", r.camera.cx()},
                 {"cy", r.camera.cy()},
                 {"camera_height_m", Opt(r.camera_height_m)},
                 {"fps", Opt(r.fps)}};
  nlohmann::json rows = nlohmann::json::array();
  for (const CompareRow& row : r.rows) {
    nlohmann::json jr = {{"method", row.method},
                         {"name", row.name},
                         {"counts", CountsJson(row.counts)},
                         {"metrics", MetricsJson(row.metrics)},
                         {"ms_per_frame", Num(row.ms_per_frame)},
                         {"total_ms", Num(row.total_ms)}};
    if (row.ego) {
      AddEgoMotionJson(*row.ego, &jr);
    }
    nlohmann::json frames = nlohmann::json::array();
    for (const CompareFrame& f : row.frames) {
      nlohmann::json jf = {{"frame", f.frame}, {"ms", Num(f.ms)}, {"scored", f.scored}};
      if (f.scored) jf["counts"] = CountsJson(f.counts);
      frames.push_back(jf);
    }
    jr["per_frame"] = frames;
    rows.push_back(jr);
  }
  j["methods"] = rows;
  j["notes"] = r.notes;
  return j;
}

std::string FormatCompareReport(const CompareReport& r) {
  std::ostringstream out;
  if (!r.success) {
    out << "comparison failed: " << r.error << "\n";
    return out.str();
  }
  out << "input:        " << r.input << " (" << r.frames_processed << " frames, "
      << SizeText(r.frame_size) << ")\n";
  out << "ground truth: " << r.gt.image_dir << " (" << GtFormatName(r.gt.format) << ", "
      << r.frames_scored << " frames scored";
  if (!r.gt.roi_path.empty()) out << ", ROI " << r.gt.roi_path;
  out << ")\n";
  out << "camera:       " << (r.approximate_camera ? "approximate (no calibration)" : "calibrated")
      << ", fx " << Fmt(r.camera.fx(), 1) << ", height "
      << (r.camera_height_m ? Fmt(*r.camera_height_m, 2) + " m" : std::string("unknown"))
      << ", fps " << (r.fps ? Fmt(*r.fps, 2) : std::string("unknown")) << "\n\n";
  char line[256];
  std::snprintf(line, sizeof(line), "%-16s %9s %9s %9s %8s %9s %11s %13s\n", "method", "F-measure",
                "precision", "recall", "PWC", "ms/frame", "FOE err px", "speed err km/h");
  out << line;
  for (const CompareRow& row : r.rows) {
    std::string foe = "-", speed = "-";
    if (row.ego) {
      foe = Fmt(row.ego->foe_median_px, 2);
      speed = Fmt(row.ego->speed_median_abs_kmh, 2);
    }
    std::snprintf(line, sizeof(line), "%-16s %9s %9s %9s %8s %9s %11s %13s\n", row.method.c_str(),
                  Fmt(row.metrics.f_measure, 4).c_str(), Fmt(row.metrics.precision, 4).c_str(),
                  Fmt(row.metrics.recall, 4).c_str(), Fmt(row.metrics.pwc, 3).c_str(),
                  Fmt(row.ms_per_frame, 1).c_str(), foe.c_str(), speed.c_str());
    out << line;
  }
  out << "\nF-measure, precision, recall, PWC: CDnet 2014, pixels summed over the scored frames "
         "(n/a = undefined).\nms/frame: mean time of the method alone, decode excluded. "
         "FOE / speed err: median over frames >= 1 (our modes, needs truth.jsonl).\n";
  for (const std::string& n : r.notes) out << "note: " << n << "\n";
  return out.str();
}

}  // namespace foeground::eval
