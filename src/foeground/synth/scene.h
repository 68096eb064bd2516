#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace foeground::synth {

// World frame used by the synthetic scenes: x forward along the road at its start, y left,
// z up, ground plane z = 0, metres. Right-hand traffic: we drive in the right lane.

// A camera pose as the camera-to-world transform: p_world = R_wc * p_camera + t_wc, with the
// camera frame of core/camera.h (x right, y down, z forward). t_wc is the optical centre.
struct Pose {
  Eigen::Matrix3d R_wc = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_wc = Eigen::Vector3d::Zero();

  Eigen::Vector3d ToCamera(const Eigen::Vector3d& p_world) const {
    return R_wc.transpose() * (p_world - t_wc);
  }
};

// A road with a constant-curvature centreline starting at the world origin heading +x.
// Road coordinates: s = arc length along the centreline (m), d = signed lateral offset, left
// positive (m). A straight road (curvature 0) has s = x and d = y.
struct Road {
  // Centreline curvature, 1/m; > 0 turns left. |curvature| * |d| must stay < 1 where used.
  double curvature = 0.0;

  // World (x, y) of the road point (s, d).
  Eigen::Vector2d Point(double s, double d) const;
  // Heading of the centreline tangent at s, radians from +x, counter-clockwise.
  double Heading(double s) const;
  // Inverse of Point() for points within the curve's radius (curved roads: the angle is taken
  // in (-pi, pi], so s is unique only within half a circle of the start).
  void ToRoad(const Eigen::Vector2d& xy, double* s, double* d) const;
};

// Surface kinds; they select the procedural texture.
enum class Material : std::uint8_t {
  kBuilding = 0,
  kCarBody = 1,
  kCarCabin = 2,
  kPole = 3,
  kPerson = 4,
  kBike = 5,
};

// An oriented box (rotated about the world z axis only) at one instant.
struct Box {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();     // world, m
  Eigen::Vector3d half_size = Eigen::Vector3d::Ones();  // local x (length), y, z half extents, m
  double yaw = 0.0;  // rotation of the local x axis from world +x, radians
  Material material = Material::kBuilding;
  // Base albedo, linear RGB in [0, 1].
  Eigen::Vector3f color = Eigen::Vector3f::Constant(0.5f);
  // Seeds the box's procedural texture, so identical boxes still look different.
  std::uint32_t texture_seed = 0;
  // -1 for static structure, otherwise the id of the moving object the box belongs to.
  int object_id = -1;
};

enum class ObjectKind : std::uint8_t { kCar = 0, kPedestrian = 1, kCyclist = 2 };

// An independently moving object with a constant velocity in road coordinates.
struct MovingObject {
  int id = 0;  // >= 1, stable over the sequence
  ObjectKind kind = ObjectKind::kCar;
  double s0 = 0.0;       // road position at t = 0, m
  double d0 = 0.0;       // lateral offset at t = 0, m
  double v_s = 0.0;      // speed along the road, m/s (negative = towards decreasing s)
  double v_d = 0.0;      // lateral speed, m/s (positive = to the left)
  double rel_yaw = 0.0;  // heading relative to the road tangent, radians (pi = oncoming)
  Eigen::Vector3f color = Eigen::Vector3f::Constant(0.5f);
  Eigen::Vector3f color2 = Eigen::Vector3f::Constant(0.3f);  // trousers / rider colour
  std::uint32_t texture_seed = 0;
};

// Periodic pitch / roll / heave of the camera (road unevenness, "bumpy" scenario).
struct Oscillation {
  double pitch_amp_deg = 0.0;  // amplitude, degrees
  double pitch_hz = 0.0;
  double roll_amp_deg = 0.0;
  double roll_hz = 0.0;
  double heave_amp_m = 0.0;  // vertical bounce of the camera, metres
  double heave_hz = 0.0;
};

// A complete scenario: road, static structure, moving objects and the ego trajectory.
// All motion is an analytic function of time t (seconds from frame 0), so any frame can be
// rendered independently and the truth is exact.
struct Scene {
  std::string name;
  Road road;
  // Ego lane offset (m, right lane centre) and camera mounting.
  double ego_d = -1.75;
  double camera_height_m = 1.5;
  double camera_pitch_deg = 4.0;  // static downward pitch of the optical axis, degrees
  // Ego speed along the road as a piecewise-linear function of time: (t s, v m/s) knots with
  // increasing t, held constant outside. Negative v = reversing.
  std::vector<std::pair<double, double>> ego_speed_knots;
  Oscillation bump;
  // Zebra crossings and side streets, as road s ranges [first, second] (m). Side streets
  // replace kerb and sidewalk with asphalt.
  std::vector<std::pair<double, double>> crosswalks;
  std::vector<std::pair<double, double>> side_streets;
  std::vector<Box> static_boxes;
  std::vector<MovingObject> objects;
  // Seeds the ground texture (asphalt, sidewalk, verge).
  std::uint32_t ground_seed = 0;

  double EgoSpeed(double t) const;  // m/s, signed
  double EgoS(double t) const;      // m, exact integral of EgoSpeed from 0
  double EgoYaw(double t) const;    // vehicle heading, radians
  Pose CameraPose(double t) const;
  // The boxes of all moving objects at time t (several boxes per object).
  std::vector<Box> MovingBoxes(double t) const;
};

// Names accepted by BuildScenario, in documentation order.
const std::vector<std::string>& ScenarioNames();

// Builds a scenario. `duration_s` is the sequence length (frames / fps); only stop-and-go
// scales its phases with it. Static clutter (buildings, parked cars, poles, colours) is drawn
// from `seed`. Throws std::invalid_argument for an unknown name.
Scene BuildScenario(const std::string& name, std::uint64_t seed, double duration_s);

// Deterministic pseudo-random numbers (SplitMix64): identical on every platform and standard
// library, unlike std:: distributions.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next();
  double Uniform(double lo, double hi);  // [lo, hi)

 private:
  std::uint64_t state_;
};

}  // namespace foeground::synth
