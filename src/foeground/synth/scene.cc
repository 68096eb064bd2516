#include "foeground/synth/scene.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

namespace foeground::synth {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kKmh = 1.0 / 3.6;  // m/s per km/h

// Lane and kerb layout (road coordinates, m); render.cc uses the same numbers for markings.
constexpr double kParkedD = 4.6;       // centre of the parking strips
constexpr double kPoleD = 6.4;         // poles stand on the sidewalk
constexpr double kBuildingMinD = 9.6;  // facades start behind the sidewalk

std::uint64_t Mix(std::uint64_t a, std::uint64_t b) {
  Rng r(a * 0x9E3779B97F4A7C15ull + b);
  r.Next();
  return r.Next();
}

Eigen::Vector3f Scaled(const Eigen::Vector3f& c, double k) {
  return (c * static_cast<float>(k)).cwiseMin(1.0f);
}

const std::vector<Eigen::Vector3f>& CarPalette() {
  static const std::vector<Eigen::Vector3f> kColors = {
      {0.70f, 0.10f, 0.10f}, {0.15f, 0.25f, 0.60f}, {0.70f, 0.72f, 0.74f}, {0.10f, 0.10f, 0.11f},
      {0.88f, 0.88f, 0.86f}, {0.10f, 0.35f, 0.20f}, {0.85f, 0.70f, 0.10f}, {0.45f, 0.45f, 0.48f}};
  return kColors;
}

const std::vector<Eigen::Vector3f>& BuildingPalette() {
  static const std::vector<Eigen::Vector3f> kColors = {
      {0.75f, 0.68f, 0.55f}, {0.60f, 0.32f, 0.25f}, {0.60f, 0.60f, 0.62f},
      {0.80f, 0.75f, 0.50f}, {0.45f, 0.50f, 0.58f}, {0.85f, 0.84f, 0.80f}};
  return kColors;
}

Eigen::Vector3f PickColor(Rng& rng, const std::vector<Eigen::Vector3f>& palette) {
  const auto i = static_cast<size_t>(rng.Next() % palette.size());
  return Scaled(palette[i], rng.Uniform(0.85, 1.1));
}

// Appends a box given its ground-contact centre, yaw, local offset and half sizes.
void AppendPart(const Eigen::Vector2d& xy, double yaw, const Eigen::Vector3d& offset,
                const Eigen::Vector3d& half, Material material, const Eigen::Vector3f& color,
                std::uint32_t seed, int object_id, std::vector<Box>* out) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  Box b;
  b.center = {xy.x() + c * offset.x() - s * offset.y(), xy.y() + s * offset.x() + c * offset.y(),
              offset.z()};
  b.half_size = half;
  b.yaw = yaw;
  b.material = material;
  b.color = color;
  b.texture_seed = seed;
  b.object_id = object_id;
  out->push_back(b);
}

// A car as two boxes: body (with a gap under it showing the road) and a narrower cabin.
void AppendCar(const Eigen::Vector2d& xy, double yaw, const Eigen::Vector3f& color,
               std::uint32_t seed, int object_id, std::vector<Box>* out) {
  AppendPart(xy, yaw, {0.0, 0.0, 0.585}, {2.2, 0.9, 0.365}, Material::kCarBody, color, seed,
             object_id, out);
  AppendPart(xy, yaw, {-0.25, 0.0, 1.2}, {1.2, 0.8, 0.25}, Material::kCarCabin, color, seed + 1,
             object_id, out);
}

bool InZones(double s0, double s1, const std::vector<std::pair<double, double>>& zones) {
  for (const auto& z : zones) {
    if (s1 > z.first && s0 < z.second) return true;
  }
  return false;
}

struct ClutterSpec {
  double s_lo = 0.0, s_hi = 0.0;
  // No parked cars or poles here (crossing paths must stay visible).
  std::vector<std::pair<double, double>> clear;
};

void AddClutter(const ClutterSpec& spec, Rng& rng, Scene* scene) {
  const Road& road = scene->road;
  for (int side : {-1, 1}) {
    // Building facades: a row of blocks with small gaps, varied setback and height.
    for (double s = spec.s_lo; s < spec.s_hi;) {
      const double len = rng.Uniform(8.0, 24.0);
      const double setback = rng.Uniform(kBuildingMinD, kBuildingMinD + 2.5);
      const double depth = rng.Uniform(8.0, 14.0);
      const double height = rng.Uniform(5.0, 18.0);
      const Eigen::Vector3f color = PickColor(rng, BuildingPalette());
      const std::uint32_t seed = static_cast<std::uint32_t>(rng.Next() >> 32);
      if (!InZones(s, s + len, scene->side_streets)) {
        const double sm = s + 0.5 * len;
        AppendPart(road.Point(sm, side * (setback + 0.5 * depth)), road.Heading(sm),
                   {0.0, 0.0, 0.5 * height}, {0.5 * len, 0.5 * depth, 0.5 * height},
                   Material::kBuilding, color, seed, -1, &scene->static_boxes);
      }
      s += len + rng.Uniform(0.5, 5.0);
    }
    // Parked cars in the parking strip, facing the traffic direction of their side.
    for (double s = spec.s_lo + rng.Uniform(0.0, 6.0); s < spec.s_hi; s += rng.Uniform(5.5, 14.0)) {
      const bool present = rng.Uniform(0.0, 1.0) < 0.65;
      const Eigen::Vector3f color = PickColor(rng, CarPalette());
      const std::uint32_t seed = static_cast<std::uint32_t>(rng.Next() >> 32);
      const double jitter = rng.Uniform(-0.04, 0.04);
      const double dj = rng.Uniform(-0.15, 0.15);
      if (!present || InZones(s - 3.0, s + 3.0, spec.clear) ||
          InZones(s - 3.0, s + 3.0, scene->side_streets)) {
        continue;
      }
      const double yaw = road.Heading(s) + (side > 0 ? kPi : 0.0) + jitter;
      AppendCar(road.Point(s, side * kParkedD + dj), yaw, color, seed, -1, &scene->static_boxes);
    }
    // Street-light poles.
    for (double s = spec.s_lo + rng.Uniform(0.0, 10.0); s < spec.s_hi;
         s += rng.Uniform(18.0, 32.0)) {
      const double h = rng.Uniform(4.5, 6.0);
      const std::uint32_t seed = static_cast<std::uint32_t>(rng.Next() >> 32);
      if (InZones(s - 1.0, s + 1.0, spec.clear) || InZones(s - 1.0, s + 1.0, scene->side_streets)) {
        continue;
      }
      AppendPart(road.Point(s, side * kPoleD), road.Heading(s), {0.0, 0.0, 0.5 * h},
                 {0.09, 0.09, 0.5 * h}, Material::kPole, Eigen::Vector3f(0.5f, 0.5f, 0.52f), seed,
                 -1, &scene->static_boxes);
    }
  }
}

MovingObject MakeObject(int id, ObjectKind kind, double s0, double d0, double v_s, double v_d,
                        double rel_yaw, Rng& rng) {
  MovingObject o;
  o.id = id;
  o.kind = kind;
  o.s0 = s0;
  o.d0 = d0;
  o.v_s = v_s;
  o.v_d = v_d;
  o.rel_yaw = rel_yaw;
  if (kind == ObjectKind::kCar) {
    o.color = PickColor(rng, CarPalette());
  } else {
    // Clothing: saturated top, darker trousers.
    o.color = Eigen::Vector3f(static_cast<float>(rng.Uniform(0.2, 0.9)),
                              static_cast<float>(rng.Uniform(0.1, 0.7)),
                              static_cast<float>(rng.Uniform(0.1, 0.8)));
    o.color2 = Eigen::Vector3f(static_cast<float>(rng.Uniform(0.05, 0.3)),
                               static_cast<float>(rng.Uniform(0.05, 0.3)),
                               static_cast<float>(rng.Uniform(0.1, 0.45)));
  }
  o.texture_seed = static_cast<std::uint32_t>(rng.Next() >> 32);
  return o;
}

}  // namespace

std::uint64_t Rng::Next() {
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double Rng::Uniform(double lo, double hi) {
  // 53 random bits -> [0, 1).
  const double u = static_cast<double>(Next() >> 11) * (1.0 / 9007199254740992.0);
  return lo + (hi - lo) * u;
}

Eigen::Vector2d Road::Point(double s, double d) const {
  const double psi = Heading(s);
  Eigen::Vector2d centre;
  if (std::abs(curvature) < 1e-12) {
    centre = {s, 0.0};
  } else {
    const double r = 1.0 / curvature;  // signed radius
    centre = {std::sin(psi) * r, r * (1.0 - std::cos(psi))};
  }
  return centre + d * Eigen::Vector2d(-std::sin(psi), std::cos(psi));
}

double Road::Heading(double s) const { return curvature * s; }

void Road::ToRoad(const Eigen::Vector2d& xy, double* s, double* d) const {
  if (std::abs(curvature) < 1e-12) {
    *s = xy.x();
    *d = xy.y();
    return;
  }
  const double r = 1.0 / curvature;
  const double sign = r > 0 ? 1.0 : -1.0;
  const Eigen::Vector2d c(0.0, r);
  const double dist = (xy - c).norm();
  *d = r - sign * dist;
  *s = std::abs(r) * std::atan2(xy.x() - c.x(), sign * (c.y() - xy.y()));
}

double Scene::EgoSpeed(double t) const {
  const auto& k = ego_speed_knots;
  if (k.empty()) return 0.0;
  if (t <= k.front().first) return k.front().second;
  if (t >= k.back().first) return k.back().second;
  for (size_t i = 1; i < k.size(); ++i) {
    if (t <= k[i].first) {
      const double a = (t - k[i - 1].first) / (k[i].first - k[i - 1].first);
      return k[i - 1].second + a * (k[i].second - k[i - 1].second);
    }
  }
  return k.back().second;
}

double Scene::EgoS(double t) const {
  const auto& k = ego_speed_knots;
  if (k.empty()) return 0.0;
  // Exact integral of the piecewise-linear speed: trapezoids between 0 and t. Knots before 0
  // or after t are clipped by evaluating the speed at the clip points.
  std::vector<double> ts{0.0};
  for (const auto& knot : k) {
    if (knot.first > 0.0 && knot.first < t) ts.push_back(knot.first);
  }
  ts.push_back(t);
  double s = 0.0;
  for (size_t i = 1; i < ts.size(); ++i) {
    s += 0.5 * (EgoSpeed(ts[i - 1]) + EgoSpeed(ts[i])) * (ts[i] - ts[i - 1]);
  }
  return s;
}

double Scene::EgoYaw(double t) const { return road.Heading(EgoS(t)); }

Pose Scene::CameraPose(double t) const {
  const double s = EgoS(t);
  const double two_pi_t = 2.0 * kPi * t;
  const double pitch =
      (camera_pitch_deg + bump.pitch_amp_deg * std::sin(bump.pitch_hz * two_pi_t)) * kDegToRad;
  const double roll = bump.roll_amp_deg * std::sin(bump.roll_hz * two_pi_t + 1.0) * kDegToRad;
  const double heave = bump.heave_amp_m * std::sin(bump.heave_hz * two_pi_t + 2.0);
  // Vehicle frame (x forward, y left, z up): yaw, then pitch (positive = nose down, a
  // rotation about +y), then roll about x.
  const Eigen::Matrix3d r_wv = (Eigen::AngleAxisd(road.Heading(s), Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  // Camera axes in the vehicle frame: x right = -y, y down = -z, z forward = +x.
  Eigen::Matrix3d r_vc;
  r_vc << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Pose pose;
  pose.R_wc = r_wv * r_vc;
  const Eigen::Vector2d xy = road.Point(s, ego_d);
  pose.t_wc = {xy.x(), xy.y(), camera_height_m + heave};
  return pose;
}

std::vector<Box> Scene::MovingBoxes(double t) const {
  std::vector<Box> boxes;
  for (const MovingObject& o : objects) {
    const double s = o.s0 + o.v_s * t;
    const double d = o.d0 + o.v_d * t;
    const Eigen::Vector2d xy = road.Point(s, d);
    const double yaw = road.Heading(s) + o.rel_yaw;
    switch (o.kind) {
      case ObjectKind::kCar:
        AppendCar(xy, yaw, o.color, o.texture_seed, o.id, &boxes);
        break;
      case ObjectKind::kPedestrian:
        AppendPart(xy, yaw, {0.0, 0.0, 0.875}, {0.18, 0.27, 0.875}, Material::kPerson, o.color,
                   o.texture_seed, o.id, &boxes);
        break;
      case ObjectKind::kCyclist:
        AppendPart(xy, yaw, {0.0, 0.0, 0.5}, {0.85, 0.12, 0.5}, Material::kBike, o.color2,
                   o.texture_seed, o.id, &boxes);
        AppendPart(xy, yaw, {-0.1, 0.0, 1.38}, {0.3, 0.22, 0.38}, Material::kPerson, o.color,
                   o.texture_seed + 1, o.id, &boxes);
        break;
    }
  }
  return boxes;
}

const std::vector<std::string>& ScenarioNames() {
  static const std::vector<std::string> kNames = {"straight", "lead-vehicle", "oncoming",
                                                  "crossing", "overtake",     "curve",
                                                  "bumpy",    "stop-and-go",  "reverse"};
  return kNames;
}

Scene BuildScenario(const std::string& name, std::uint64_t seed, double duration_s) {
  if (!(duration_s > 0.0) || !std::isfinite(duration_s)) {
    throw std::invalid_argument("duration_s: must be a finite value > 0");
  }
  const double T = duration_s;
  Scene scene;
  scene.name = name;
  scene.ground_seed = static_cast<std::uint32_t>(Mix(seed, 7) >> 32);
  Rng obj_rng(Mix(seed, 2));
  ClutterSpec clutter;
  constexpr double kEgoLane = -1.75, kOtherLane = 1.75;
  auto constant_speed = [&](double v) { scene.ego_speed_knots = {{0.0, v}}; };
  int id = 1;
  auto add = [&](ObjectKind kind, double s0, double d0, double v_s, double v_d, double rel_yaw) {
    scene.objects.push_back(MakeObject(id++, kind, s0, d0, v_s, v_d, rel_yaw, obj_rng));
  };

  if (name == "straight") {
    constant_speed(40 * kKmh);
    add(ObjectKind::kCar, 18.0, kEgoLane, 50 * kKmh, 0.0, 0.0);     // pulling away ahead
    add(ObjectKind::kCar, 90.0, kOtherLane, -38 * kKmh, 0.0, kPi);  // oncoming
  } else if (name == "lead-vehicle") {
    constant_speed(40 * kKmh);
    add(ObjectKind::kCar, 14.0, kEgoLane, 41.5 * kKmh, 0.0, 0.0);  // nearly our speed
    add(ObjectKind::kCar, 150.0, kOtherLane, -40 * kKmh, 0.0, kPi);
  } else if (name == "oncoming") {
    constant_speed(40 * kKmh);
    add(ObjectKind::kCar, 35.0, kOtherLane + 0.15, -40 * kKmh, 0.0, kPi);
    add(ObjectKind::kCar, 70.0, kOtherLane - 0.1, -45 * kKmh, 0.0, kPi);
    add(ObjectKind::kCar, 110.0, kOtherLane, -36 * kKmh, 0.0, kPi);
  } else if (name == "crossing") {
    constant_speed(30 * kKmh);
    scene.crosswalks.push_back({36.5, 40.5});
    clutter.clear = {{33.0, 43.0}, {46.0, 54.0}};
    add(ObjectKind::kPedestrian, 38.5, -6.5, 0.0, 1.5, kPi / 2);  // walking right to left
    add(ObjectKind::kCyclist, 50.0, 8.0, 0.0, -4.5, -kPi / 2);    // riding left to right
  } else if (name == "overtake") {
    constant_speed(40 * kKmh);
    add(ObjectKind::kCar, 0.5, kOtherLane, 65 * kKmh, 0.0, 0.0);  // passing on our left
    add(ObjectKind::kPedestrian, 40.0, 7.2, -1.4, 0.0, kPi);      // walking on the left sidewalk
  } else if (name == "curve") {
    const double v = 36 * kKmh;
    constant_speed(v);
    scene.road.curvature = (10.0 * kDegToRad) / v;  // yaw rate = v * curvature = 10 deg/s
    add(ObjectKind::kCar, 20.0, kEgoLane, 38 * kKmh, 0.0, 0.0);
    add(ObjectKind::kCar, 60.0, kOtherLane, -36 * kKmh, 0.0, kPi);
  } else if (name == "bumpy") {
    constant_speed(35 * kKmh);
    scene.bump = {1.5, 1.5, 1.2, 1.1, 0.015, 1.8};
    add(ObjectKind::kCar, 20.0, kEgoLane, 38 * kKmh, 0.0, 0.0);
    add(ObjectKind::kCar, 60.0, kOtherLane, -36 * kKmh, 0.0, kPi);
  } else if (name == "stop-and-go") {
    // Brake to a stop over the first 30 % of the sequence, wait while a car crosses on the
    // side street ahead, pull away over the last 35 %.
    const double v0 = 22 * kKmh;
    scene.ego_speed_knots = {{0.0, v0}, {0.3 * T, 0.0}, {0.65 * T, 0.0}, {T, 18 * kKmh}};
    const double s_stop = 0.5 * v0 * 0.3 * T;
    const double s_cross = s_stop + 9.5;
    scene.side_streets.push_back({s_cross - 5.5, s_cross + 5.5});
    clutter.clear = {{s_cross - 8.0, s_cross + 8.0}};
    // Crosses from d = -12 to +8 over the sequence: visible most of the time.
    add(ObjectKind::kCar, s_cross - 1.6, -12.0, 0.0, 20.0 / T, kPi / 2);
    add(ObjectKind::kCar, s_cross + 60.0, kOtherLane, -30 * kKmh, 0.0, kPi);
  } else if (name == "reverse") {
    constant_speed(-8 * kKmh);
    clutter.clear = {{7.0, 12.0}};
    add(ObjectKind::kPedestrian, 9.5, -6.0, 0.0, 1.3, kPi / 2);
    add(ObjectKind::kCar, 15.0, kOtherLane, 20 * kKmh, 0.0, 0.0);
  } else {
    std::string known;
    for (const auto& n : ScenarioNames()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("scenario: unknown name '" + name + "' (known: " + known + ")");
  }

  // Clutter covers what the camera can see: from behind the start to well past the end.
  double s_min = 0.0, s_max = 0.0;
  for (int i = 0; i <= 100; ++i) {
    const double s = scene.EgoS(T * i / 100.0);
    s_min = std::min(s_min, s);
    s_max = std::max(s_max, s);
  }
  clutter.s_lo = s_min - 40.0;
  // On the curve the road bends out of sight sooner; limiting the range keeps the box count
  // (and render time) down.
  clutter.s_hi = s_max + (scene.road.curvature != 0.0 ? 110.0 : 170.0);
  Rng clutter_rng(Mix(seed, 1));
  AddClutter(clutter, clutter_rng, &scene);
  return scene;
}

}  // namespace foeground::synth
