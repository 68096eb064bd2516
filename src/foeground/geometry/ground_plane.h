#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "foeground/core/camera.h"

namespace foeground {

// The road as a plane below a camera translating parallel to it (the paper's assumption:
// camera height fixed, vehicle driving on a flat road, no rotation between frames).
//
// The FOE is the image of the translation direction t. The road is parallel to t, so the
// horizon passes through the FOE. One degree of freedom is left (roll about t); we take the road
// normal closest to the camera's "down" axis, i.e. zero roll, which is what a camera mounted
// level on a vehicle gives. The paper does not say how it placed the plane; this is the only
// choice that uses nothing but the intrinsics, the height and the FOE, as the paper says it does.
struct GroundPlane {
  // Unit road normal in the camera frame, pointing from the camera down to the road.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitY();
  // Unit direction of travel in the camera frame (forward: positive z).
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();
  // Camera height above the road, metres.
  double height_m = 1.0;

  // Builds the plane from an FOE in ideal (undistorted) pixels. `contracting` = the vehicle
  // reverses (the flow converges on the FOE), so the direction of travel is -K^-1 foe.
  // Fails (nullopt) when the FOE direction is within 5 degrees of the camera's vertical axis.
  static std::optional<GroundPlane> FromFoe(const Camera& camera, const Eigen::Vector2d& foe_ideal,
                                            double height_m, bool contracting = false);

  // The road point seen at ideal pixel `ideal`, camera frame, metres; nullopt at or above the
  // horizon.
  std::optional<Eigen::Vector3d> Intersect(const Camera& camera,
                                           const Eigen::Vector2d& ideal) const;

  // Exact image motion (ideal pixels) from frame t-1 to t of the road point seen at `ideal` in
  // frame t-1, when the camera moves `step_m` metres along `direction` without rotating:
  //   X = h / (n . r) r,   r = K^-1 [u v 1]^T,   flow = pi(K (X - step t)) - [u v]^T.
  // nullopt above the horizon or when the point would end up behind the camera.
  std::optional<Eigen::Vector2d> ExactFlow(const Camera& camera, const Eigen::Vector2d& ideal,
                                           double step_m) const;

  // Signed distance (pixels, positive below) of an ideal pixel from the horizon line
  // n . K^-1 [u v 1]^T = 0.
  double BelowHorizonPx(const Camera& camera, const Eigen::Vector2d& ideal) const;
};

struct GroundFlowModelOptions {
  // Speed at which the model flow is simulated, km/h (paper: 50). > 0.
  double reference_speed_kmh = 50.0;
  // Number of simulated road points (paper: 2000). >= 10.
  int num_points = 2000;
  // Simulated points lie no farther than this along the direction of travel, metres: beyond,
  // road flow at any speed is below tracking noise and the points would only crowd the horizon.
  double max_distance_m = 80.0;
  // Seed of the deterministic point sampler.
  unsigned seed = 20190801;

  void Check() const;
};

// The paper's model (Sec. 3, eq. 7): road points simulated from the intrinsics, the camera
// height and the FOE, projected before and after one frame of motion at the reference speed,
// and a multiple linear regression |flow| = b0 + b1 x + b2 y of their flow magnitude on pixel
// position.
//
// How the 2000 points are spread is not stated in the paper. Uniform in 3D would put most of them
// at the horizon, where the flow is zero; we draw them so that their images are uniform over the
// visible road (back-projecting uniform pixels below the horizon onto the plane), which matches
// the grid-spread features the fit is then applied to.
//
// The regression is only an approximation: ground flow magnitude relative to the FOE at (u, v)
// is |(u, v)| * v * step / (f h - v step), i.e. close to quadratic in the pixel offsets, not
// linear. `relative_error_*` reports how far off the plane fit is on the simulated points
// themselves; GroundPlane::ExactFlow is the closed form without that error.
struct GroundFlowModel {
  bool success = false;
  std::string failure_reason;
  GroundPlane plane;
  // Displacement per frame at the reference speed, metres (reference_speed / 3.6 / fps).
  double step_m = 0.0;
  double reference_speed_kmh = 0.0;
  // Eq. 7 coefficients b0, b1, b2 (pixels per frame, pixels per frame per pixel).
  Eigen::Vector3d coefficients = Eigen::Vector3d::Zero();
  // Simulated points (ideal pixels in frame t-1) and their exact flows.
  std::vector<Eigen::Vector2d> points;
  std::vector<Eigen::Vector2d> flows;
  // Fit quality on the simulated points.
  double rms_residual_px = 0.0;
  double r_squared = 0.0;
  double relative_error_median = 0.0;  // median |fit - exact| / exact
  double relative_error_p90 = 0.0;     // 90th percentile of the same

  // Eq. 7 at an ideal pixel: the modelled flow magnitude at the reference speed, pixels/frame.
  double Predict(const Eigen::Vector2d& ideal) const {
    return coefficients(0) + coefficients(1) * ideal.x() + coefficients(2) * ideal.y();
  }
};

// image_width/height: the frame size (pixels) in which the points are simulated.
GroundFlowModel SimulateGroundFlowModel(const Camera& camera, int image_width, int image_height,
                                        const Eigen::Vector2d& foe_ideal, bool contracting,
                                        double height_m, double fps,
                                        const GroundFlowModelOptions& options);

}  // namespace foeground
