#include "foeground/geometry/ground_plane.h"

#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>

#include "foeground/estimators/linear_regression.h"
#include "foeground/estimators/statistics.h"

namespace foeground {

std::optional<GroundPlane> GroundPlane::FromFoe(const Camera& camera,
                                                const Eigen::Vector2d& foe_ideal, double height_m,
                                                bool contracting) {
  if (!foe_ideal.allFinite() || !(height_m > 0.0)) return std::nullopt;
  Eigen::Vector3d t = camera.Backproject(foe_ideal).normalized();
  if (contracting) t = -t;
  const Eigen::Vector3d down = Eigen::Vector3d::UnitY();
  // Gram-Schmidt: the road normal is "down" with its component along t removed.
  const Eigen::Vector3d n = down - down.dot(t) * t;
  if (n.norm() < std::sin(5.0 * M_PI / 180.0)) return std::nullopt;
  GroundPlane plane;
  plane.normal = n.normalized();
  plane.direction = t;
  plane.height_m = height_m;
  return plane;
}

std::optional<Eigen::Vector3d> GroundPlane::Intersect(const Camera& camera,
                                                      const Eigen::Vector2d& ideal) const {
  const Eigen::Vector3d ray = camera.Backproject(ideal);
  const double c = normal.dot(ray);
  if (!(c > 1e-9)) return std::nullopt;
  return (height_m / c) * ray;
}

std::optional<Eigen::Vector2d> GroundPlane::ExactFlow(const Camera& camera,
                                                      const Eigen::Vector2d& ideal,
                                                      double step_m) const {
  const std::optional<Eigen::Vector3d> X = Intersect(camera, ideal);
  if (!X) return std::nullopt;
  const Eigen::Vector3d moved = *X - step_m * direction;
  if (!(moved.z() > 1e-3)) return std::nullopt;
  return camera.Project(moved) - ideal;
}

double GroundPlane::BelowHorizonPx(const Camera& camera, const Eigen::Vector2d& ideal) const {
  // The horizon is the line l^T [u v 1] = 0 with l = K^-T n, scaled to pixel distance. In
  // closed form, without inverting K on every call (this runs for every dense pixel, 57600 a
  // frame at 1280x720, where the inversion cost about 1 ms): l^T [u v 1] = n . K^-1 [u v 1]
  // = n . Backproject(u, v), and with K = [fx s cx; 0 fy cy; 0 0 1] the first two entries of
  // K^-T n are n_x / fx and (n_y - s n_x / fx) / fy.
  const double lx = normal.x() / camera.fx();
  const double ly = (normal.y() - camera.K(0, 1) * lx) / camera.fy();
  return normal.dot(camera.Backproject(ideal)) / std::hypot(lx, ly);
}

void GroundFlowModelOptions::Check() const {
  if (!(reference_speed_kmh > 0.0)) {
    throw std::invalid_argument("GroundFlowModelOptions.reference_speed_kmh must be > 0");
  }
  if (num_points < 10)
    throw std::invalid_argument("GroundFlowModelOptions.num_points must be >= 10");
  if (!(max_distance_m > 0.0)) {
    throw std::invalid_argument("GroundFlowModelOptions.max_distance_m must be > 0");
  }
}

GroundFlowModel SimulateGroundFlowModel(const Camera& camera, int image_width, int image_height,
                                        const Eigen::Vector2d& foe_ideal, bool contracting,
                                        double height_m, double fps,
                                        const GroundFlowModelOptions& options) {
  options.Check();
  GroundFlowModel model;
  model.reference_speed_kmh = options.reference_speed_kmh;
  if (!(fps > 0.0) || image_width <= 0 || image_height <= 0) {
    model.failure_reason = "no frame rate or image size for the ground-flow model";
    return model;
  }
  const std::optional<GroundPlane> plane =
      GroundPlane::FromFoe(camera, foe_ideal, height_m, contracting);
  if (!plane) {
    model.failure_reason = "FOE direction is (nearly) vertical: no road plane";
    return model;
  }
  model.plane = *plane;
  model.step_m = options.reference_speed_kmh / 3.6 / fps;

  // Deterministic sampler independent of the standard library's distribution implementations.
  std::mt19937 rng(options.seed);
  auto uniform = [&rng]() { return (static_cast<double>(rng()) + 0.5) / 4294967296.0; };
  const int max_attempts = 200 * options.num_points;
  model.points.reserve(options.num_points);
  model.flows.reserve(options.num_points);
  for (int attempt = 0;
       attempt < max_attempts && static_cast<int>(model.points.size()) < options.num_points;
       ++attempt) {
    const Eigen::Vector2d px(uniform() * (image_width - 1), uniform() * (image_height - 1));
    const std::optional<Eigen::Vector3d> X = plane->Intersect(camera, px);
    if (!X || X->dot(plane->direction) > options.max_distance_m) continue;
    const std::optional<Eigen::Vector2d> flow = plane->ExactFlow(camera, px, model.step_m);
    if (!flow) continue;
    model.points.push_back(px);
    model.flows.push_back(*flow);
  }
  if (static_cast<int>(model.points.size()) < options.num_points) {
    model.failure_reason = "too little road visible below the horizon to simulate the model";
    return model;
  }

  const int n = static_cast<int>(model.points.size());
  Eigen::MatrixXd X(n, 2);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    X.row(i) = model.points[i].transpose();
    y(i) = model.flows[i].norm();
  }
  const LinearRegressionResult fit = FitLinearRegression(X, y);  // eq. 7
  if (!fit.success) {
    model.failure_reason = "regression of the simulated flow is rank deficient";
    return model;
  }
  model.coefficients = fit.coefficients.head<3>();
  model.rms_residual_px = fit.rms_residual;
  model.r_squared = fit.r_squared;
  std::vector<double> rel(n);
  for (int i = 0; i < n; ++i) {
    rel[i] = std::abs(model.Predict(model.points[i]) - y(i)) / std::max(y(i), 1e-9);
  }
  model.relative_error_median = Median(rel);
  model.relative_error_p90 = Percentile(rel, 90.0);
  model.success = true;
  return model;
}

}  // namespace foeground
