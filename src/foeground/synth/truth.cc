#include "foeground/synth/truth.h"

#include <cmath>
#include <fstream>
#include <map>
#include <stdexcept>

namespace foeground::synth {

nlohmann::json TruthToJson(const FrameTruth& t) {
  nlohmann::json j;
  j["frame"] = t.frame;
  if (t.has_camera) {
    std::vector<double> r(9);
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) r[row * 3 + col] = t.camera.R_wc(row, col);
    }
    j["camera"] = {{"R_wc", r},
                   {"t_wc", {t.camera.t_wc.x(), t.camera.t_wc.y(), t.camera.t_wc.z()}}};
  }
  j["foe"] = t.foe ? nlohmann::json::array({t.foe->x(), t.foe->y()}) : nlohmann::json(nullptr);
  j["reverse"] = t.reverse;
  j["speed_kmh"] = t.speed_kmh ? nlohmann::json(*t.speed_kmh) : nlohmann::json(nullptr);
  j["yaw_rate_dps"] = t.yaw_rate_dps ? nlohmann::json(*t.yaw_rate_dps) : nlohmann::json(nullptr);
  nlohmann::json objects = nlohmann::json::array();
  for (const ObjectTruth& o : t.objects) {
    objects.push_back({{"id", o.id}, {"box", {o.x, o.y, o.w, o.h}}});
  }
  j["objects"] = objects;
  return j;
}

FrameTruth TruthFromJson(const nlohmann::json& j) {
  auto fail = [](const std::string& field, const std::string& why) {
    throw std::runtime_error("truth field '" + field + "': " + why);
  };
  if (!j.is_object()) fail("(line)", "not a JSON object");
  FrameTruth t;
  if (!j.contains("frame") || !j["frame"].is_number_integer())
    fail("frame", "missing or not an integer");
  t.frame = j["frame"].get<int>();
  if (j.contains("camera") && !j["camera"].is_null()) {
    const auto& c = j["camera"];
    if (!c.contains("R_wc") || !c["R_wc"].is_array() || c["R_wc"].size() != 9) {
      fail("camera.R_wc", "must be 9 numbers");
    }
    if (!c.contains("t_wc") || !c["t_wc"].is_array() || c["t_wc"].size() != 3) {
      fail("camera.t_wc", "must be 3 numbers");
    }
    for (int k = 0; k < 9; ++k) t.camera.R_wc(k / 3, k % 3) = c["R_wc"][k].get<double>();
    for (int k = 0; k < 3; ++k) t.camera.t_wc[k] = c["t_wc"][k].get<double>();
    t.has_camera = true;
  }
  if (j.contains("foe") && !j["foe"].is_null()) {
    if (!j["foe"].is_array() || j["foe"].size() != 2) fail("foe", "must be [x, y] or null");
    t.foe = Eigen::Vector2d(j["foe"][0].get<double>(), j["foe"][1].get<double>());
  }
  if (j.contains("reverse") && j["reverse"].is_boolean()) t.reverse = j["reverse"].get<bool>();
  if (j.contains("speed_kmh") && !j["speed_kmh"].is_null()) {
    if (!j["speed_kmh"].is_number()) fail("speed_kmh", "must be a number or null");
    t.speed_kmh = j["speed_kmh"].get<double>();
  }
  if (j.contains("yaw_rate_dps") && !j["yaw_rate_dps"].is_null()) {
    if (!j["yaw_rate_dps"].is_number()) fail("yaw_rate_dps", "must be a number or null");
    t.yaw_rate_dps = j["yaw_rate_dps"].get<double>();
  }
  if (j.contains("objects")) {
    if (!j["objects"].is_array()) fail("objects", "must be an array");
    for (const auto& o : j["objects"]) {
      if (!o.contains("box") || !o["box"].is_array() || o["box"].size() != 4) {
        fail("objects[].box", "must be [x, y, w, h]");
      }
      ObjectTruth ot;
      ot.id = o.contains("id") && o["id"].is_number_integer() ? o["id"].get<int>() : 0;
      ot.x = static_cast<int>(std::lround(o["box"][0].get<double>()));
      ot.y = static_cast<int>(std::lround(o["box"][1].get<double>()));
      ot.w = static_cast<int>(std::lround(o["box"][2].get<double>()));
      ot.h = static_cast<int>(std::lround(o["box"][3].get<double>()));
      t.objects.push_back(ot);
    }
  }
  return t;
}

std::vector<FrameTruth> ReadTruthJsonl(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::vector<FrameTruth> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    try {
      out.push_back(TruthFromJson(nlohmann::json::parse(line)));
    } catch (const std::exception& e) {
      throw std::runtime_error(path + ":" + std::to_string(n) + ": " + e.what());
    }
  }
  return out;
}

std::optional<Eigen::Vector2d> TrueFoe(const Camera& camera, const Pose& prev, const Pose& cur,
                                       bool* reverse) {
  const Eigen::Vector3d t = prev.R_wc.transpose() * (cur.t_wc - prev.t_wc);
  *reverse = t.z() < 0.0;
  if (t.norm() < kMinFoeTranslationM) return std::nullopt;
  // A translation (nearly) parallel to the image plane has its FOE at infinity.
  if (std::abs(t.z()) < 1e-6 * t.norm()) return std::nullopt;
  return camera.Project(t / t.z());
}

std::vector<ObjectTruth> VisibleObjectBoxes(const cv::Mat& ids) {
  CV_Assert(ids.type() == CV_32S);
  std::map<int, cv::Vec4i> extent;  // x0, y0, x1, y1; ordered by id: deterministic output
  for (int y = 0; y < ids.rows; ++y) {
    const auto* row = ids.ptr<std::int32_t>(y);
    for (int x = 0; x < ids.cols; ++x) {
      const int id = row[x];
      if (id <= 0) continue;
      auto it = extent.find(id);
      if (it == extent.end()) {
        extent[id] = cv::Vec4i(x, y, x, y);
      } else {
        cv::Vec4i& e = it->second;
        e[0] = std::min(e[0], x);
        e[1] = std::min(e[1], y);
        e[2] = std::max(e[2], x);
        e[3] = std::max(e[3], y);
      }
    }
  }
  std::vector<ObjectTruth> out;
  for (const auto& [id, e] : extent) {
    out.push_back({id, e[0], e[1], e[2] - e[0] + 1, e[3] - e[1] + 1});
  }
  return out;
}

}  // namespace foeground::synth
