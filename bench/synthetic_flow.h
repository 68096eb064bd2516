#pragma once

// Synthetic flow for the microbenchmarks (header-only): a camera driving forward at 1.2 m per
// frame with a slight yaw over static points (road and roadside structure 4..60 m ahead) and a
// fraction of independently moving points, projected with a pinhole K and 0.3 px noise. The
// cost of the estimators depends on n and little on the scene, so one plausible scene will do.

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "foeground/core/camera.h"
#include "foeground/core/types.h"

namespace foeground::bench_data {

struct SyntheticFlow {
  Camera camera;
  std::vector<Eigen::Vector2d> p0, p1;  // ideal pixels in frames t-1 and t
  std::vector<FlowVector> vectors;      // the same as flow vectors (no distortion)
};

// n vectors in a width x height image (camera: focal = width, centred, 1.4 m high, 25 fps).
inline SyntheticFlow MakeSyntheticFlow(int n, int width = 1280, int height = 720, unsigned seed = 1,
                                       double mover_fraction = 0.1) {
  SyntheticFlow s;
  s.camera = Camera::Approximate(width, height);
  s.camera.camera_height_m = 1.4;
  s.camera.fps = 25.0;
  const Eigen::Matrix3d K = s.camera.K;
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.3 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d c(0.02, 0.0, 1.2);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-15, 15), uy(-6, 1.4), uz(4, 60), u01(0, 1);
  std::normal_distribution<double> noise(0.0, 0.3);
  while (static_cast<int>(s.p0.size()) < n) {
    Eigen::Vector3d X(ux(rng), uy(rng), uz(rng));
    if (u01(rng) < 0.4) X.y() = 1.4;  // on the road
    const bool moving = u01(rng) < mover_fraction;
    const Eigen::Vector3d Xm = moving ? X + Eigen::Vector3d(0.3, 0, 1.0) : X;
    const Eigen::Vector3d X1 = R * (Xm - c);
    if (X1.z() < 1.0) continue;
    const Eigen::Vector3d a = K * X, b = K * X1;
    const Eigen::Vector2d q0 = a.head<2>() / a.z(), q1 = b.head<2>() / b.z();
    if (q0.x() < 8 || q0.y() < 8 || q0.x() > width - 8 || q0.y() > height - 8) continue;
    if (q1.x() < 8 || q1.y() < 8 || q1.x() > width - 8 || q1.y() > height - 8) continue;
    s.p0.push_back(q0 + Eigen::Vector2d(noise(rng), noise(rng)));
    s.p1.push_back(q1 + Eigen::Vector2d(noise(rng), noise(rng)));
    FlowVector v;
    v.track_id = static_cast<std::int64_t>(s.vectors.size());
    v.p0 = s.p0.back();
    v.p1 = s.p1.back();
    s.vectors.push_back(v);
  }
  return s;
}

// The numbers of vectors every microbenchmark runs at (the range FeatureTrackerOptions
// .max_features spans in practice).
template <typename Benchmark>
void VectorCounts(Benchmark* b) {
  for (int n : {250, 500, 1000, 2000, 4000}) b->Arg(n);
}

}  // namespace foeground::bench_data
