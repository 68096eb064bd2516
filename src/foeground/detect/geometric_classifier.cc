#include "foeground/detect/geometric_classifier.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <functional>
#include <iterator>
#include <limits>
#include <memory_resource>
#include <optional>
#include <stdexcept>
#include <unordered_map>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

#include "foeground/core/area_resize.h"
#include "foeground/core/neighbor_grid.h"
#include "foeground/core/stopwatch.h"
#include "foeground/detect/mask_ops.h"
#include "foeground/estimators/homography_estimator.h"
#include "foeground/estimators/scale_translation.h"
#include "foeground/estimators/statistics.h"
#include "foeground/flow/min_eigen.h"

namespace foeground {
namespace {

constexpr double kNominalHeightM = 1.5;  // only for the road-region bounds when unknown
// 75th percentile of the length of a 2D residual with independent N(0, s^2) components, in
// units of s: sqrt(2 ln 4) (Rayleigh distribution).
constexpr double kRayleighQuantile75 = 1.6651092223153954;

double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

double IoU(const cv::Rect& a, const cv::Rect& b) {
  const double inter = (a & b).area();
  const double uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0.0;
}

// Points a and b as parts of one object at one depth coming closer or drawing away: the
// de-rotated flow of such an object is an expansion (contraction) about the FOE,
// d = tau (p - FOE) with one rate tau, so across it the flow varies in proportion to the
// distance between its points. The pair fits when |d_a - d_b - tau_ab (p_a - p_b)| is within
// tol_px + tol_rel x the larger de-rotated flow (tau_ab the mean of the two points' own rates,
// which must have one sign; p at frame t - 1, undistorted). A near car is large in the image and
// its few tracks lie far apart: at 100 px/frame, two of its tracks 100 px apart flow 40 px
// differently, beyond the plain test of GroupByFlow. Only pairs whose de-rotated flows both
// reach min_flow_px: slower, the rates are noisy (the FOE's error, the rotation's) and the
// plain test suffices.
struct Expansion {
  std::vector<Eigen::Vector2d> positions;  // undistorted, frame t - 1 (pixels)
  std::vector<Eigen::Vector2d> flows;      // de-rotated (pixels per frame)
  std::vector<double> tau;                 // radial flow / distance from the FOE (per frame)
  double min_flow_px = 0.0;
};

bool Expands(const Expansion& e, size_t a, size_t b, double tol_px, double tol_rel) {
  const double ta = e.tau[a], tb = e.tau[b];
  if (!(ta * tb > 0.0)) return false;
  const double fa = e.flows[a].norm(), fb = e.flows[b].norm();
  if (std::min(fa, fb) < e.min_flow_px) return false;
  const Eigen::Vector2d residual =
      e.flows[a] - e.flows[b] - 0.5 * (ta + tb) * (e.positions[a] - e.positions[b]);
  return residual.norm() <= tol_px + tol_rel * std::max(fa, fb);
}

// Entries a and b of `flows` are one object's: their flows differ by at most
// tol_px + tol_rel x the larger one, or (with `expansion`) one expansion explains the
// difference (Expands). GroupByFlow's link test, and the bridges' (cluster_bridge_factor).
bool FlowsFit(const std::vector<Eigen::Vector2d>& flows, size_t a, size_t b, double tol_px,
              double tol_rel, const Expansion* expansion) {
  const double tol = tol_px + tol_rel * std::max(flows[a].norm(), flows[b].norm());
  return !((flows[a] - flows[b]).norm() > tol &&
           !(expansion && Expands(*expansion, a, b, tol_px, tol_rel)));
}

// Angle of a rotation matrix, degrees.
double RotationDeg(const Eigen::Matrix3d& R) {
  return Eigen::AngleAxisd(R).angle() * 180.0 / EIGEN_PI;
}

// Groups of tracks: root -> member indices.
using TrackGroups = std::pmr::unordered_map<int, std::pmr::vector<size_t>>;

// Single linkage over points closer than a link radius whose flows differ by less than
// tol_px + tol_rel x the larger flow: one rigid object moves coherently, two neighbouring ones
// rarely alike. The link radius of a pair is the larger of its two points' `link_radius`
// (pixels, > 0; see GeometricClassifierOptions::cluster_radius_flow_fraction). Returns root ->
// member indices (into `points`). Candidate pairs come from a grid (O(n + pairs), not all n^2
// pairs), visited in the order the all-pairs loop would (a ascending, then b > a ascending):
// the same unions, the same roots. With `expansion`, a pair whose flows differ by more than
// that may still link, when one expansion explains the difference (Expands).
// The groups and their members come from `memory` (the classifier's per-frame pool): the same
// containers as with the default allocator, so the same iteration order, which the attention
// regions follow, without a heap allocation per group.
TrackGroups GroupByFlow(const std::vector<Eigen::Vector2d>& points,
                        const std::vector<Eigen::Vector2d>& flows,
                        const std::vector<double>& link_radius, double tol_px, double tol_rel,
                        std::pmr::memory_resource* memory, const Expansion* expansion = nullptr) {
  const size_t m = points.size();
  TrackGroups groups(memory);
  if (m == 0) return groups;
  std::pmr::vector<int> parent(m, memory);
  for (size_t a = 0; a < m; ++a) parent[a] = static_cast<int>(a);
  auto find = [&](int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  const double max_radius = *std::max_element(link_radius.begin(), link_radius.end());
  const NeighborGrid grid(points, max_radius);
  std::vector<size_t> near;  // NeighborGrid's type
  for (size_t a = 0; a < m; ++a) {
    grid.Neighbors(a, &near);
    for (size_t b : near) {
      if (b <= a) continue;
      const double r = std::max(link_radius[a], link_radius[b]);
      if ((points[a] - points[b]).squaredNorm() > r * r) continue;
      if (!FlowsFit(flows, a, b, tol_px, tol_rel, expansion)) continue;
      parent[find(static_cast<int>(a))] = find(static_cast<int>(b));
    }
  }
  for (size_t a = 0; a < m; ++a) groups[find(static_cast<int>(a))].push_back(a);
  return groups;
}

}  // namespace

void GeometricClassifierOptions::Check() const {
  auto fail = [](const char* f, const char* why) {
    throw std::invalid_argument(std::string("GeometricClassifierOptions.") + f + " " + why);
  };
  ego.Check();
  refine.Check();
  outline.Check();
  evidence.Check();
  unobservable_homography.Check();
  if (!(flow_noise_px > 0.0 && std::isfinite(flow_noise_px))) {
    fail("flow_noise_px", "must be a finite value > 0");
  }
  if (!(flow_noise_rel >= 0.0 && std::isfinite(flow_noise_rel))) {
    fail("flow_noise_rel", "must be a finite value >= 0");
  }
  if (!(object_depth_max_height_m > 0.0)) fail("object_depth_max_height_m", "must be > 0");
  if (!(join_gate >= 0.0)) fail("join_gate", "must be >= 0");
  if (!(join_max_height_m > 0.0)) fail("join_max_height_m", "must be > 0");
  if (!(attached_min_road_flow_px > 0.0)) fail("attached_min_road_flow_px", "must be > 0");
  if (!(attached_max_flow_fraction >= 0.0 && attached_max_flow_fraction < 1.0)) {
    fail("attached_max_flow_fraction", "must be in [0, 1)");
  }
  if (!(foe_sigma_floor_px >= 0.0)) fail("foe_sigma_floor_px", "must be >= 0");
  if (!(min_foe_distance_px >= 0.0)) fail("min_foe_distance_px", "must be >= 0");
  if (!(max_foe_sigma_px > 0.0)) fail("max_foe_sigma_px", "must be > 0");
  if (!(ground_margin >= 0.0 && ground_margin < 1.0)) fail("ground_margin", "must be in [0, 1)");
  if (!(ground_min_below_horizon_px >= 0.0)) fail("ground_min_below_horizon_px", "must be >= 0");
  if (!(road_max_lateral_m > 0.0)) fail("road_max_lateral_m", "must be > 0");
  if (!(road_min_distance_m >= 0.0 && road_max_distance_m > road_min_distance_m)) {
    fail("road_max_distance_m", "must be > road_min_distance_m >= 0");
  }
  if (road_min_vectors < 3) fail("road_min_vectors", "must be >= 3");
  if (!(speed_process_noise > 0.0)) fail("speed_process_noise", "must be > 0");
  if (!(scale_gate_sigma > 0.0)) fail("scale_gate_sigma", "must be > 0");
  if (known_speed_kmh && !(*known_speed_kmh >= 0.0 && std::isfinite(*known_speed_kmh))) {
    fail("known_speed_kmh", "must be a finite value >= 0");
  }
  if (dense_downscale < 1) fail("dense_downscale", "must be >= 1");
  if (!(dense_z > 0.0)) fail("dense_z", "must be > 0");
  if (!(dense_min_texture >= 0.0)) fail("dense_min_texture", "must be >= 0");
  if (mask_radius_px < 1) fail("mask_radius_px", "must be >= 1");
  if (!(mask_radius_flow_fraction >= 0.0 && std::isfinite(mask_radius_flow_fraction))) {
    fail("mask_radius_flow_fraction", "must be a finite value >= 0");
  }
  if (mask_max_radius_px < 0) fail("mask_max_radius_px", "must be >= 0");
  if (min_object_area_px < 0) fail("min_object_area_px", "must be >= 0");
  if (!(min_object_area_m2 >= 0.0)) fail("min_object_area_m2", "must be >= 0");
  if (!(object_metric_max_distance_m > 0.0)) fail("object_metric_max_distance_m", "must be > 0");
  if (min_object_moving_vectors < 0) fail("min_object_moving_vectors", "must be >= 0");
  if (!(object_keep_area_fraction > 0.0 && object_keep_area_fraction <= 1.0)) {
    fail("object_keep_area_fraction", "must be in (0, 1]");
  }
  if (!(aperture_max_inflation >= 1.0)) fail("aperture_max_inflation", "must be >= 1");
  if (min_support_tracks < 0) fail("min_support_tracks", "must be >= 0");
  if (new_track_min_group < 0) fail("new_track_min_group", "must be >= 0");
  if (!std::isfinite(new_track_min_log_odds)) {
    fail("new_track_min_log_odds", "must be finite");
  }
  if (!std::isfinite(new_track_min_sum)) fail("new_track_min_sum", "must be finite");
  if (still_min_frames < 0) fail("still_min_frames", "must be >= 0");
  if (!(still_max_displacement_px > 0.0)) fail("still_max_displacement_px", "must be > 0");
  if (!(support_radius_px > 0.0)) fail("support_radius_px", "must be > 0");
  if (!(track_jump_sigmas >= 0.0 && std::isfinite(track_jump_sigmas))) {
    fail("track_jump_sigmas", "must be a finite value >= 0");
  }
  if (!(track_jump_rel >= 0.0 && std::isfinite(track_jump_rel))) {
    fail("track_jump_rel", "must be a finite value >= 0");
  }
  if (dense_min_tracks < 1) fail("dense_min_tracks", "must be >= 1");
  if (!(dense_grow_flow_tolerance_px >= 0.0)) fail("dense_grow_flow_tolerance_px", "must be >= 0");
  if (!(dense_grow_flow_tolerance_rel >= 0.0)) {
    fail("dense_grow_flow_tolerance_rel", "must be >= 0");
  }
  if (!(dense_grow_radius_px >= 0.0)) fail("dense_grow_radius_px", "must be >= 0");
  if (!(dense_max_road_flow_px > 0.0)) fail("dense_max_road_flow_px", "must be > 0");
  if (dense_grow_intensity_tolerance < 0) fail("dense_grow_intensity_tolerance", "must be >= 0");
  if (!(dense_grow_seed_min_z >= 0.0)) fail("dense_grow_seed_min_z", "must be >= 0");
  if (dense_support_px < 0) fail("dense_support_px", "must be >= 0");
  if (!(dense_support_flow_fraction >= 0.0) || !std::isfinite(dense_support_flow_fraction)) {
    fail("dense_support_flow_fraction", "must be finite and >= 0");
  }
  if (dense_support_max_px < 0) fail("dense_support_max_px", "must be >= 0");
  if (!(carry_min_flow_rad >= 0.0) || !std::isfinite(carry_min_flow_rad)) {
    fail("carry_min_flow_rad", "must be finite and >= 0");
  }
  if (carry_min_tracks < 2) fail("carry_min_tracks", "must be >= 2");
  if (!(carry_max_scale > 1.0) || !std::isfinite(carry_max_scale)) {
    fail("carry_max_scale", "must be finite and > 1");
  }
  if (!(carry_still_max_rotation_deg >= 0.0) || !std::isfinite(carry_still_max_rotation_deg)) {
    fail("carry_still_max_rotation_deg", "must be finite and >= 0");
  }
  if (!(carry_veto_radius_px >= 0.0) || !std::isfinite(carry_veto_radius_px)) {
    fail("carry_veto_radius_px", "must be finite and >= 0");
  }
  if (!(cluster_expansion_min_flow_px >= 0.0)) {
    fail("cluster_expansion_min_flow_px", "must be >= 0");
  }
  if (!(object_depth_band_px >= 0.0)) fail("object_depth_band_px", "must be >= 0");
  if (!(object_depth_margin >= 0.0)) fail("object_depth_margin", "must be >= 0");
  if (!(object_depth_road_tolerance >= 0.0)) fail("object_depth_road_tolerance", "must be >= 0");
  if (hull_min_tracks < 0) fail("hull_min_tracks", "must be >= 0");
  if (mask_min_tracks < 1) fail("mask_min_tracks", "must be >= 1");
  if (!(cluster_radius_px > 0.0)) fail("cluster_radius_px", "must be > 0");
  if (!(cluster_radius_flow_fraction >= 0.0 && std::isfinite(cluster_radius_flow_fraction))) {
    fail("cluster_radius_flow_fraction", "must be a finite value >= 0");
  }
  if (!(cluster_max_radius_px >= 0.0)) fail("cluster_max_radius_px", "must be >= 0");
  if (!(cluster_radius_metric_m >= 0.0)) fail("cluster_radius_metric_m", "must be >= 0");
  if (!(cluster_bridge_factor >= 1.0 && std::isfinite(cluster_bridge_factor))) {
    fail("cluster_bridge_factor", "must be a finite value >= 1");
  }
  if (!(cluster_bridge_clear_px >= 0.0 && std::isfinite(cluster_bridge_clear_px))) {
    fail("cluster_bridge_clear_px", "must be a finite value >= 0");
  }
  if (!(cluster_bridge_flat_fraction >= 0.0 && cluster_bridge_flat_fraction <= 1.0)) {
    fail("cluster_bridge_flat_fraction", "must be in [0, 1]");
  }
  if (!(cluster_flow_tolerance_px >= 0.0)) fail("cluster_flow_tolerance_px", "must be >= 0");
  if (!(cluster_flow_tolerance_rel >= 0.0)) fail("cluster_flow_tolerance_rel", "must be >= 0");
}

struct GeometricClassifier::Impl {
  Camera camera;
  Eigen::Matrix3d K, K_inv;
  std::optional<double> height;
  std::optional<double> fps;
  cv::Size size;
  GeometricClassifierOptions options;
  TrackEvidence evidence;

  // Scale filter state: q = camera displacement per frame in units of the camera height.
  bool scale_init = false;
  double q = 0.0, q_var = 0.0;
  int scale_updates = 0, scale_rejections = 0;
  // Camera height estimated from a known speed (running median of per-frame estimates).
  std::vector<double> height_samples;
  std::optional<GroundPlane> last_plane;
  std::optional<Eigen::Vector2d> last_foe;  // previous frame's FOE, a prior for ego-motion

  // Objects of the previous frame, for stable ids.
  std::vector<DetectedObject> prev_objects;
  std::vector<unsigned char> drop_label;  // Objects(): per component of the mask, not an object
  int next_object_id = 0;

  // Dense flow.
  cv::Ptr<cv::DISOpticalFlow> dis;
  cv::Size small_size;
  // The image-only half of the dense stage for one frame pair (PrepareDense): both frames at
  // the dense resolution, DIS flow between them, the first's texture.
  struct DenseInputs {
    cv::Mat prev_small, cur_small, flow, texture;
    const unsigned char* prev_data = nullptr;  // the pair it was made from (buffers, not pixels)
    const unsigned char* cur_data = nullptr;
    double ms = 0.0;  // what making it took
  };
  DenseInputs dense_in;    // the pair being classified; dense_in.flow seeds DIS's next call
  DenseInputs dense_next;  // PrepareDense's, taken by the next Dense() of that pair
  bool dense_next_ready = false;
  // The last PrepareDense's current image, reduced, and its buffer: the next pair's previous
  // image when the caller says it is the same (PrepareDense's prev_is_last).
  cv::Mat last_cur_small;
  const unsigned char* last_cur_data = nullptr;
  // The texture's working buffers, one set for both DenseInputs (PrepareDense runs one at a
  // time): about 60 bytes a dense pixel, 7.8 MB at 1920x1080.
  MinEigenScratch texture_scratch;
  // The frames' reduction to the dense size (PrepareDense; OpenCV's INTER_AREA pixels, faster
  // at non-integer factors: core/area_resize.h), and the sparse mask's (on the calling thread,
  // concurrently with PrepareDense: its own tables).
  AreaResizer dense_resizer, mask_resizer;
  double dense_flow_ms = 0.0;      // dense_in's making, for the report
  bool dense_flow_inline = false;  // made by Dense() itself (not prepared ahead)
  cv::Mat zmap, moving_small, grown;
  // dense_in's parts (references to the member: a swap changes what they hold, not them).
  cv::Mat& prev_small = dense_in.prev_small;
  cv::Mat& flow = dense_in.flow;
  cv::Mat& texture = dense_in.texture;
  // Per dense-grid pixel: its ideal (undistorted) full-resolution coordinate and the 2x2
  // Jacobian of the undistortion there (distorted flow -> ideal flow), row-major [a b c d].
  std::vector<Eigen::Vector2d> grid_ideal;
  std::vector<Eigen::Vector4d> grid_jacobian;
  // Full-resolution scratch images reused across frames: a fresh multi-megabyte cv::Mat per
  // frame costs page faults and zeroing (the label image alone is 4 bytes per pixel).
  cv::Mat sparse, sparse_small, support;
  cv::Rect sparse_bounds;  // holds every set pixel of `sparse` (FillTrackClusters)
  MaskRefineScratch refine_scratch;
  OutlineTrackScratch outline_scratch;
  std::vector<size_t> outline_candidates, outline_background;
  std::vector<bool> outline;
  std::vector<cv::Point> refine_seeds;
  FillHolesScratch fill_scratch;  // FillHoles' buffers
  // Groups whose dense support reaches farther than dense_support_px
  // (dense_support_flow_fraction): their hull's corners, or their tracks' end points for a
  // group of discs (full-resolution pixels), laid end to end in `wide_points`, and how far
  // their support reaches.
  struct WideSupport {
    size_t begin = 0, end = 0;  // range in wide_points
    bool hulled = false;        // filled by its hull (else discs of disc_px around its tracks)
    int disc_px = 0;
    double reach_px = 0.0;
  };
  std::vector<WideSupport> wide_support;
  std::vector<cv::Point> wide_points, wide_scaled;
  std::vector<cv::Point> refine_background;
  BoxedComponents components;
  // The previous frame's final mask, labelled (carry_masks; its `components`, swapped in), and
  // that frame's index (-2: none to carry).
  BoxedComponents carry_components;
  int carry_frame = -2;
  std::vector<std::vector<size_t>> carry_members;
  std::vector<Eigen::Vector2d> carry_from, carry_to;
  // CarryMasks' scratch, the mask's size (allocated once): one region, moved, in its box (an ROI).
  cv::Mat carried_scratch;
  std::vector<double> carry_flow;
  // BridgeGroups' scratch.
  std::vector<int> bridge_group, bridge_parent;
  std::vector<Eigen::Vector2d> bridge_static, bridge_static_x;
  std::vector<double> bridge_bottom, bridge_top;
  std::vector<size_t> bridge_near, bridge_nearest;

  Impl(const Camera& cam, std::optional<double> h, std::optional<double> f, cv::Size s,
       const GeometricClassifierOptions& o)
      : camera(cam), height(h), fps(f), size(s), options(o), evidence(o.evidence) {
    options.Check();
    camera.Check();
    if (size.width <= 0 || size.height <= 0) {
      throw std::invalid_argument("GeometricClassifier: image size must be positive");
    }
    K = camera.K;
    K_inv = K.inverse();
    if (options.dense) InitDense();
  }

  void InitDense() {
    const int ds = options.dense_downscale;
    small_size = cv::Size(std::max(8, size.width / ds), std::max(8, size.height / ds));
    dis = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_FAST);
    const int n = small_size.area();
    std::vector<Eigen::Vector2d> grid(n), dx(n), dy(n);
    const double sx = static_cast<double>(size.width) / small_size.width;
    const double sy = static_cast<double>(size.height) / small_size.height;
    for (int y = 0; y < small_size.height; ++y) {
      for (int x = 0; x < small_size.width; ++x) {
        const Eigen::Vector2d p((x + 0.5) * sx - 0.5, (y + 0.5) * sy - 0.5);
        grid[y * small_size.width + x] = p;
        dx[y * small_size.width + x] = p + Eigen::Vector2d(1, 0);
        dy[y * small_size.width + x] = p + Eigen::Vector2d(0, 1);
      }
    }
    grid_ideal = camera.UndistortPixels(grid);
    grid_jacobian.assign(n, Eigen::Vector4d(1, 0, 0, 1));
    if (camera.HasDistortion()) {
      const std::vector<Eigen::Vector2d> ux = camera.UndistortPixels(dx);
      const std::vector<Eigen::Vector2d> uy = camera.UndistortPixels(dy);
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector2d a = ux[i] - grid_ideal[i], b = uy[i] - grid_ideal[i];
        grid_jacobian[i] = Eigen::Vector4d(a.x(), b.x(), a.y(), b.y());
      }
    }
  }

  void Reset() {
    evidence.Clear();
    accumulators.clear();
    origins.clear();
    scale_init = false;
    q = q_var = 0.0;
    scale_updates = scale_rejections = 0;
    prev_objects.clear();
    carry_frame = -2;
    dense_in.prev_small.release();
    dense_next_ready = false;
    last_cur_small.release();
    last_cur_data = nullptr;
    last_plane.reset();
    last_foe.reset();
  }

  std::optional<double> Height() const {
    if (height) return height;
    if (height_samples.empty()) return std::nullopt;
    return Median(height_samples);
  }

  // Feeds one raw scale measurement into the filter.
  void UpdateScale(double measured, double sigma) {
    if (!scale_init || q <= 0.0) {
      q = measured;
      q_var = sigma * sigma;
      scale_init = true;
      scale_updates = 1;
      scale_rejections = 0;
      return;
    }
    const double process = options.speed_process_noise * q;
    q_var += process * process;
    const double innovation = measured - q;
    const double s2 = q_var + sigma * sigma;
    if (scale_updates >= 3 && std::abs(innovation) > options.scale_gate_sigma * std::sqrt(s2)) {
      // Three rejections in a row: the filter, not the measurements, is wrong.
      if (++scale_rejections >= 3) {
        q = measured;
        q_var = sigma * sigma;
        scale_rejections = 0;
      }
      return;
    }
    scale_rejections = 0;
    const double gain = q_var / s2;
    q += gain * innovation;
    q_var *= (1.0 - gain);
    ++scale_updates;
  }

  // Evidence of one (de-rotated) flow vector against the static model, in sigmas.
  // Residuals of one (de-rotated) flow vector against the static model, pixels, and the
  // frame's evidence score z (how many noise sigmas the worst test is off).
  struct Evidence {
    double z = 0.0;
    bool usable = true;
    bool near_foe = false;            // unusable only for being too close to the FOE (finite flow)
    double perp = 0.0, s_perp = 1.0;  // signed distance off the radial line, and its sigma
    double sys_perp = 0.0;            // part of s_perp that is the same every frame (FOE error)
    double back = 0.0;                // flow toward the FOE (> 0 = backwards)
    double ground = 0.0;              // road bound minus radial flow (> 0 = slower than road)
    double sys_ground = 0.0;          // systematic sigma of the bound (scale, road slope)
    bool has_ground = false;
    double s_par = 1.0;  // sigma of the radial component
    double par = 0.0;    // radial flow (away from the FOE; toward it when reversing)
    double road = 0.0;   // the road's radial flow at this pixel (when has_ground)
    double fast = 0.0;   // radial flow minus the object-depth bound (> 0 = faster than static)
    double sys_fast = 0.0;
    bool has_fast = false;
    double below = 0.0;  // pixels below the horizon (when a plane is known; else 0)
  };

  // Per-track sums of residuals over recent frames (exponentially weighted). A residual below
  // one frame's noise that persists frame after frame is evidence: the sum grows as k while its
  // standard deviation grows as sqrt(k). This is what finds a car ahead moving with us, whose
  // per-frame deficit against the road is a fraction of a pixel. Errors that repeat every frame
  // (the FOE's, the scale's) do not average out: their sigmas add linearly, not in quadrature.
  struct Accumulator {
    double perp = 0.0, v_perp = 0.0, sys_perp = 0.0;
    double back = 0.0, ground = 0.0, v_par = 0.0, v_ground = 0.0, sys_ground = 0.0;
    double fast = 0.0, v_fast = 0.0, sys_fast = 0.0;
    int last_frame = -1;
    Eigen::Vector2d last_d = Eigen::Vector2d::Zero();  // last vector's de-rotated flow, px
    // Object extent: decayed sum of the residual against a moving group's flow field, and its
    // variance, over the frames the track was tested (see JoinObjects).
    Eigen::Vector2d join = Eigen::Vector2d::Zero();
    double v_join = 0.0;
    int last_join_frame = -1;
  };
  // The per-track maps' nodes come from this pool: ~100 tracks are born and forgotten a frame,
  // and a node per birth in each map was a heap allocation (the same containers, so the same
  // behaviour, only the memory recycled).
  std::pmr::unsynchronized_pool_resource track_pool;
  // The track groups' maps (GroupByFlow), rebuilt several times a frame.
  std::pmr::unsynchronized_pool_resource frame_pool;
  std::pmr::unordered_map<std::int64_t, Accumulator> accumulators{&track_pool};

  // Where each track started and when it was last seen (still_min_frames).
  struct Origin {
    Eigen::Vector2d p;
    int first_frame = 0, last_frame = 0;
  };
  std::pmr::unordered_map<std::int64_t, Origin> origins{&track_pool};

  // Per vector: whether its track has stayed within still_max_displacement_px of its start
  // for still_min_frames frames or more. A gap (a track missing for a frame) starts it afresh.
  std::vector<char> StaysPut(const std::vector<FlowVector>& vectors, int frame) {
    std::vector<char> still(vectors.size(), 0);
    if (options.still_min_frames <= 0) return still;
    for (size_t i = 0; i < vectors.size(); ++i) {
      const FlowVector& v = vectors[i];
      auto [it, fresh] = origins.try_emplace(v.track_id, Origin{v.p0, frame - 1, frame});
      Origin& o = it->second;
      if (!fresh && o.last_frame != frame - 1) o = Origin{v.p0, frame - 1, frame};
      o.last_frame = frame;
      still[i] = frame - o.first_frame >= options.still_min_frames &&
                 (v.p1 - o.p).norm() < options.still_max_displacement_px;
    }
    for (auto it = origins.begin(); it != origins.end();) {
      it = it->second.last_frame < frame ? origins.erase(it) : std::next(it);
    }
    return still;
  }
  static constexpr double kAccumulatorDecay = 0.85;

  // Variance of one tracked vector's error, px^2, at flow_px of flow: the tracking floor and
  // LK's error that grows with the displacement (flow_noise_px, flow_noise_rel).
  double FlowNoiseVariance(double flow_px) const {
    const double rel = options.flow_noise_rel * flow_px;
    return options.flow_noise_px * options.flow_noise_px + rel * rel;
  }

  double Accumulate(std::int64_t id, int frame, const Evidence& ev, const Eigen::Vector2d& d) {
    Accumulator& a = accumulators[id];
    // A jump in the track's flow: it changed surface (track_jump_sigmas). The evidence sums
    // restart; the object-extent sums, kept for static-labelled tracks, are left as they are.
    if (options.track_jump_sigmas > 0.0 && a.last_frame >= 0 &&
        frame - a.last_frame <= AccumulatorMaxGap()) {
      const double m = std::max(d.norm(), a.last_d.norm());
      const double s = std::sqrt(FlowNoiseVariance(m));
      const double jump = (d - a.last_d).norm();
      if (jump > options.track_jump_sigmas * std::sqrt(2.0) * s &&
          jump > options.track_jump_rel * m) {
        Accumulator fresh;
        fresh.join = a.join;
        fresh.v_join = a.v_join;
        fresh.last_join_frame = a.last_join_frame;
        fresh.last_frame = frame - 1;  // one frame's decay of zero sums, not a gap
        a = fresh;
      }
    }
    // A gap (an external tracker's dropout: no vector across it) does not change what the
    // track is on: its sums decay over the frames missed, as the log-odds survive the gap too.
    // Only a track forgotten by the evidence starts afresh. (run's own tracks have no gaps.)
    double k = kAccumulatorDecay;
    if (a.last_frame != frame - 1) {
      if (a.last_frame >= 0 && frame - a.last_frame <= AccumulatorMaxGap()) {
        k = std::pow(k, frame - a.last_frame);
      } else {
        a = Accumulator();
      }
    }
    const double k2 = k * k;
    a.perp = k * a.perp + ev.perp;
    const double rand_perp2 = std::max(0.0, ev.s_perp * ev.s_perp - ev.sys_perp * ev.sys_perp);
    a.v_perp = k2 * a.v_perp + rand_perp2;
    a.sys_perp = k * a.sys_perp + ev.sys_perp;
    a.back = k * a.back + ev.back;
    a.v_par = k2 * a.v_par + ev.s_par * ev.s_par;
    // A bound that did not apply this frame only decays: its sums carry no new term.
    auto decay_add = [&](bool has, double value, double sys, double* sum, double* var,
                         double* sys_sum) {
      *sum = k * *sum + (has ? value : 0.0);
      *var = k2 * *var + (has ? ev.s_par * ev.s_par : 0.0);
      *sys_sum = k * *sys_sum + (has ? sys : 0.0);
    };
    decay_add(ev.has_ground, ev.ground, ev.sys_ground, &a.ground, &a.v_ground, &a.sys_ground);
    decay_add(ev.has_fast, ev.fast, ev.sys_fast, &a.fast, &a.v_fast, &a.sys_fast);
    a.last_frame = frame;
    a.last_d = d;
    double z = std::abs(a.perp) / std::sqrt(a.v_perp + a.sys_perp * a.sys_perp);
    if (a.v_fast > 0.0) z = std::max(z, a.fast / std::sqrt(a.v_fast + a.sys_fast * a.sys_fast));
    z = std::max(z, a.back / std::sqrt(a.v_par));
    if (a.v_ground > 0.0) {
      z = std::max(z, a.ground / std::sqrt(a.v_ground + a.sys_ground * a.sys_ground));
    }
    return z;
  }

  // Frames between two vectors of a track that still count as one history: the same span
  // after which TrackEvidence forgets a track (a one-frame dropout of an external track gives
  // vectors at f - 1 and f + 2).
  int AccumulatorMaxGap() const { return options.evidence.forget_after_frames + 1; }

  void PruneAccumulators(int frame) {
    for (auto it = accumulators.begin(); it != accumulators.end();) {
      // As TrackEvidence::Prune: kept for a vector at up to AccumulatorMaxGap() frames later.
      // A track near the FOE (an outlier) has only its object-extent sums.
      const int last = std::max(it->second.last_frame, it->second.last_join_frame);
      it = frame - last > options.evidence.forget_after_frames ? accumulators.erase(it)
                                                               : std::next(it);
    }
  }

  Evidence Score(const Eigen::Vector2d& p0, const Eigen::Vector2d& d, const Eigen::Vector2d& foe,
                 bool reversing, double sigma_foe, double noise, const GroundPlane* plane,
                 double step, double max_ground_flow = 1e9,
                 const Eigen::Matrix2d& aperture = Eigen::Matrix2d::Identity()) const {
    Evidence ev;
    const Eigen::Vector2d radial = p0 - foe;
    const double rho = radial.norm();
    if (!(rho >= options.min_foe_distance_px) || !d.allFinite()) {
      ev.usable = false;
      ev.near_foe = d.allFinite() && rho < options.min_foe_distance_px;
      return ev;
    }
    const Eigen::Vector2d e = (reversing ? -radial : radial) / rho;
    const double d_par = d.dot(e);
    // LK's error grows with the displacement (the patch changes scale and blurs between the
    // frames; coarse pyramid levels carry the match): a relative term on top of the floor.
    const double rel = options.flow_noise_rel * d.norm();
    noise = std::sqrt(noise * noise + rel * rel);
    // Across the radial line the noise grows with the tracking window's aperture there (see
    // aperture_max_inflation); e_perp' A e_perp is 1 for a corner.
    const Eigen::Vector2d e_perp(-e.y(), e.x());
    const double inflation =
        std::clamp(e_perp.dot(aperture * e_perp), 1.0, options.aperture_max_inflation);
    const double noise_perp2 = noise * noise * inflation;
    ev.perp = Cross(e, d);
    ev.sys_perp = d.norm() * sigma_foe / rho;
    ev.s_perp = std::sqrt(noise_perp2 + ev.sys_perp * ev.sys_perp);
    ev.back = -d_par;
    ev.par = d_par;
    ev.s_par = noise;
    double z = std::abs(ev.perp) / ev.s_perp;         // direction
    z = std::max(z, std::max(0.0, ev.back) / noise);  // backwards along the radial line
    if (plane) ev.below = plane->BelowHorizonPx(camera, p0);
    if (plane && step > 0.0 && ev.below > options.ground_min_below_horizon_px) {
      const std::optional<Eigen::Vector2d> g = plane->ExactFlow(camera, p0, step);
      if (g && g->norm() <= max_ground_flow) {
        ev.ground = (1.0 - options.ground_margin) * g->norm() - d_par;
        ev.sys_ground = 0.1 * g->norm();  // road slope / pitch model error, beyond the margin
        ev.has_ground = true;
        ev.road = g->norm();
        z = std::max(z, ev.ground / noise);  // slower than the road: farther
        // Still where the road streams past: fixed to the camera (a reflection in the
        // windshield, dirt on the lens, the hood), not an object of the scene.
        if (ev.road >= options.attached_min_road_flow_px &&
            d.norm() <= std::max(3.0 * noise, options.attached_max_flow_fraction * ev.road)) {
          ev.usable = false;
          ev.z = 0.0;
          return ev;
        }
      }
    }
    ev.z = z;
    return ev;
  }

  // On the radial line and as fast as the road at its pixel (a vector with the ground bound).
  bool RoadLike(const Evidence& ev) const {
    if (!ev.has_ground || std::abs(ev.perp) > 2.0 * ev.s_perp) return false;
    return std::abs(ev.par - ev.road) <=
           2.0 * options.flow_noise_px + options.object_depth_road_tolerance * ev.road;
  }

  // The road's own flow at this pixel is more than 2 noise sigmas from zero. Where it is not
  // (near the FOE, on the horizon), "road-like" says little: anything nearly still is as fast as
  // the road there, a car ahead at our speed and the lower body of a nearer parked car included.
  static bool RoadFlowAboveNoise(const Evidence& ev) { return ev.road > 2.0 * ev.s_par; }

  // A road track as ObjectDepthTest uses it.
  struct RoadPoint {
    double y, x, rate;  // rate = bound's radial flow (see ObjectDepthTest) / distance from the FOE
    double below;       // pixels below the horizon
  };
  std::vector<std::vector<RoadPoint>> road_points_by_bin;  // ObjectDepthTest's, per column band

  // Object depth. Whatever is seen above a visible road point, in the same image column, stands
  // behind it: the road point occludes nothing of it, so the object's foot is farther along the
  // road. A static point there can flow no faster than the road does at that road point (the
  // flow of a static point falls with depth), scaled to the point's own distance from the FOE:
  // radial flow / rho <= the road's radial flow / rho at the nearest road track below. Faster:
  // it is coming toward us (an oncoming car), which neither the direction test (its flow is
  // radial) nor the ground bound (it is closer than the road behind it) can see. Parked cars and
  // poles, standing still behind that road point, pass. The bound is the tighter the closer the
  // road track below is to the object's foot; with sparse tracks it is loose by the gap.
  void ObjectDepthTest(const std::vector<Eigen::Vector2d>& p0, const Eigen::Vector2d& foe,
                       const GroundPlane& plane, double height_m,
                       const std::vector<VectorLabel>& labels, std::vector<Evidence>* evidences) {
    const double band = options.object_depth_band_px;
    const int bins = std::max(1, static_cast<int>(std::ceil(size.width / band)));
    // The road points per column band, in buffers kept across frames.
    std::vector<std::vector<RoadPoint>>& by_bin = road_points_by_bin;
    if (static_cast<int>(by_bin.size()) < bins) by_bin.resize(bins);
    for (int b = 0; b < bins; ++b) by_bin[b].clear();
    auto bin_of = [&](double x) { return std::clamp(static_cast<int>(x / band), 0, bins - 1); };
    for (size_t j = 0; j < p0.size(); ++j) {
      const Evidence& ev = (*evidences)[j];
      if (labels[j] == VectorLabel::kOutlier || !ev.has_ground) continue;
      if (!RoadLike(ev)) continue;
      // Where the road itself flows within 2 noise sigmas of zero (near the FOE), the bound's
      // rate is the faster of the road's (the plane's flow at that pixel) and the track's own
      // measured one. "Road-like" admits 2 sigmas (0.7 px) beside the relative tolerance, and
      // there that admits the lower body of a parked car several times nearer than the road at
      // its pixel. What stands above it, its own upper body at its own depth, then flows faster
      // than the road's rate allows and was called oncoming: on `curve` seed 1 a parked van
      // near the FOE was an object in 26 of 60 frames (its cabin's rate 0.035-0.045 per frame,
      // the road model's 0.02 at its body's tracks), in none with this rule. A static point
      // above the track stands behind whatever the track is on, road or a nearer body, which
      // the tolerance cannot tell apart there: the bound takes the looser rate. Where the road
      // flows faster the relative tolerance decides and the road's rate stays: loosened
      // everywhere, the bound also let far oncoming cars' upper bodies pass on their own
      // road-like lower tracks (classify oncoming F 0.872 -> 0.862 causal, 0.916 -> 0.899
      // offline; mask F over 27 scenes 0.8117, this rule 0.8109).
      const double rho = (p0[j] - foe).norm();
      const double rate = (RoadFlowAboveNoise(ev) ? ev.road : std::max(ev.road, ev.par)) / rho;
      by_bin[bin_of(p0[j].x())].push_back(
          {p0[j].y(), p0[j].x(), rate, plane.BelowHorizonPx(camera, p0[j])});
    }
    for (int b = 0; b < bins; ++b) {
      std::sort(by_bin[b].begin(), by_bin[b].end(),
                [](const RoadPoint& a, const RoadPoint& c) { return a.y < c.y; });
    }
    for (size_t i = 0; i < p0.size(); ++i) {
      Evidence& ev = (*evidences)[i];
      if (labels[i] == VectorLabel::kOutlier || !ev.usable) continue;
      const double xi = p0[i].x(), yi = p0[i].y();
      const RoadPoint* best = nullptr;
      const int b0 = bin_of(xi);
      for (int b = std::max(0, b0 - 1); b <= std::min(bins - 1, b0 + 1); ++b) {
        const std::vector<RoadPoint>& v = by_bin[b];
        auto it = std::upper_bound(v.begin(), v.end(), yi,
                                   [](double y, const RoadPoint& rp) { return y < rp.y; });
        for (; it != v.end(); ++it) {
          if (best && it->y >= best->y) break;
          if (std::abs(it->x - xi) <= band) {
            best = &*it;
            break;
          }
        }
      }
      if (!best) continue;
      // Only what can stand on the road: at the road point's depth this point would be
      // h (b_road - b) / b_road above the road (b = pixels below the horizon; flat road, small
      // pitch). Higher than a truck: something overhanging (a tree's canopy, a sign gantry, a
      // bridge), which may be closer than the road point and flow faster without moving.
      const double b = plane.BelowHorizonPx(camera, p0[i]);
      if (best->below > 0.0 &&
          height_m * (best->below - b) / best->below > options.object_depth_max_height_m) {
        continue;
      }
      const double rho = (p0[i] - foe).norm();
      const double bound = rho * best->rate;
      ev.fast = ev.par - (1.0 + options.object_depth_margin) * bound;
      ev.sys_fast = 0.1 * bound;
      ev.has_fast = true;
      ev.z = std::max(ev.z, ev.fast / ev.s_par);
    }
  }

  // A track on its first vector with some evidence, and that evidence (log-odds, nats).
  struct NewTrack {
    size_t index;
    double log_odds;
  };
  std::vector<NewTrack> new_tracks;  // this frame's (Classify)
  std::vector<Eigen::Vector2d> new_track_ends;
  std::vector<size_t> new_track_near, new_track_joined;

  // Joint evidence of new tracks (options.new_track_min_group): the new tracks whose coherent
  // new neighbours' log-odds, with their own, reach new_track_min_sum are labelled moving.
  void JoinNewTracks(const std::vector<FlowVector>& vectors, const std::vector<Eigen::Vector2d>& d,
                     std::vector<VectorLabel>* labels, std::vector<double>* p_moving) {
    if (static_cast<int>(new_tracks.size()) < options.new_track_min_group) return;
    new_track_ends.resize(new_tracks.size());
    for (size_t k = 0; k < new_tracks.size(); ++k) {
      new_track_ends[k] = vectors[new_tracks[k].index].p1;
    }
    const NeighborGrid grid(new_track_ends, options.support_radius_px);
    // Decided on the labels before any of them changes: the result does not depend on the order.
    new_track_joined.clear();
    for (size_t k = 0; k < new_tracks.size(); ++k) {
      const size_t a = new_tracks[k].index;
      if ((*labels)[a] == VectorLabel::kMoving) continue;  // a neighbour only
      const double tolerance =
          options.cluster_flow_tolerance_px + options.cluster_flow_tolerance_rel * d[a].norm();
      grid.Neighbors(k, &new_track_near);
      double sum = new_tracks[k].log_odds;
      int count = 1;
      for (size_t b : new_track_near) {
        if ((d[new_tracks[b].index] - d[a]).norm() > tolerance) continue;
        sum += new_tracks[b].log_odds;
        ++count;
      }
      if (count >= options.new_track_min_group && sum >= options.new_track_min_sum) {
        new_track_joined.push_back(a);
      }
    }
    const double p_on = Sigmoid(options.evidence.on);
    for (size_t a : new_track_joined) {
      (*labels)[a] = VectorLabel::kMoving;
      (*p_moving)[a] = std::max((*p_moving)[a], p_on);
    }
  }

  // JoinObjects' buffers.
  struct JoinScratch {
    std::vector<size_t> movers, queue, near;
    std::vector<Eigen::Vector2d> mp, mf;
    std::vector<double> mr, ps, bs;
    std::vector<int> tested;
  } join_scratch;

  // Object extent. The tests above decide a point by its own flow; where that flow is what a
  // static point could have, they cannot call it moving. The top of a car ahead that keeps our
  // speed is such a point: above the horizon nothing bounds a static point's depth, and its flow
  // is near zero, as the far background's is. What does tell is the object it belongs to: the
  // car's lower body is moving by the ground bound, and a rigid object's de-rotated flow is, to
  // first order, one translation plus one expansion about a point (all its points at about one
  // depth: d(p) = a + b (p - p_mean)). A static-labelled track that sits on the group (near its
  // tracks, between its lowest track and join_max_height_m above the road there, within its
  // columns) and fits that flow field this frame and over its recent frames joins the group.
  // The summed residual is what keeps the background out: behind a car pulling away the
  // background expands while the car contracts, and behind a car at our speed, background at
  // 150 m flows a quarter of a pixel per frame more, which adds up. Background at which the
  // difference stays below noise (the far horizon behind a car at exactly our speed) joins:
  // flow cannot tell the two apart; the height cap bounds how much.
  void JoinObjects(const std::vector<Eigen::Vector2d>& p0, const std::vector<Eigen::Vector2d>& d,
                   const std::vector<FlowVector>& vectors, const std::vector<Evidence>& evidences,
                   const GroundPlane& plane, double height_m, int frame,
                   std::vector<VectorLabel>* labels, std::vector<double>* p_moving) {
    const size_t n = p0.size();
    // Buffers kept across frames (every element is written before it is read).
    JoinScratch& js = join_scratch;
    std::vector<size_t>& movers = js.movers;
    movers.clear();
    for (size_t i = 0; i < n; ++i) {
      if ((*labels)[i] == VectorLabel::kMoving) movers.push_back(i);
    }
    if (static_cast<int>(movers.size()) < options.mask_min_tracks) return;
    std::vector<Eigen::Vector2d>& mp = js.mp;
    std::vector<Eigen::Vector2d>& mf = js.mf;
    std::vector<double>& mr = js.mr;
    mp.resize(movers.size());
    mf.resize(movers.size());
    mr.resize(movers.size());
    for (size_t a = 0; a < movers.size(); ++a) {
      mp[a] = p0[movers[a]];
      mf[a] = d[movers[a]];
      mr[a] = LinkRadius(evidences[movers[a]]);
    }
    const TrackGroups groups = GroupByFlow(mp, mf, mr, options.cluster_flow_tolerance_px,
                                           options.cluster_flow_tolerance_rel, &frame_pool);
    const NeighborGrid grid(p0, options.cluster_radius_px);
    std::vector<size_t>& queue = js.queue;
    std::vector<size_t>& near = js.near;
    std::vector<double>& ps = js.ps;
    std::vector<double>& bs = js.bs;
    const double k = kAccumulatorDecay, k2 = k * k;
    const double gate2 = options.join_gate * options.join_gate;
    std::vector<int>& tested = js.tested;
    tested.assign(n, -1);
    const double margin = options.mask_radius_px;
    int group_index = -1;
    for (const auto& [root, group] : groups) {
      ++group_index;
      const size_t m = group.size();
      if (static_cast<int>(m) < options.mask_min_tracks) continue;
      // Flow field: a = mean flow, b = expansion about the mean position (least squares).
      Eigen::Vector2d pm = Eigen::Vector2d::Zero(), a = Eigen::Vector2d::Zero();
      double x_lo = 1e18, x_hi = -1e18;
      bs.clear();
      for (size_t g : group) {
        const size_t i = movers[g];
        pm += p0[i];
        a += d[i];
        x_lo = std::min(x_lo, p0[i].x());
        x_hi = std::max(x_hi, p0[i].x());
        bs.push_back(plane.BelowHorizonPx(camera, p0[i]));
      }
      // The foot: the third-lowest track, not the lowest: one or two road tracks labelled
      // moving next to the object would put it metres nearer and raise the height cap
      // (measured on the crossing scene, mask F 0.451 -> 0.462).
      const size_t foot_rank = std::min<size_t>(bs.size() - 1, 2);
      std::nth_element(bs.begin(), bs.begin() + foot_rank, bs.end(), std::greater<double>());
      const double b_foot = bs[foot_rank];
      // The foot fixes the height scale; a group without one below the horizon has none.
      if (!(b_foot > options.ground_min_below_horizon_px)) continue;
      pm /= static_cast<double>(m);
      a /= static_cast<double>(m);
      double sxx = 0.0, sxd = 0.0;
      for (size_t g : group) {
        const size_t i = movers[g];
        sxx += (p0[i] - pm).squaredNorm();
        sxd += (p0[i] - pm).dot(d[i] - a);
      }
      const double b = sxx > 0.0 ? sxd / sxx : 0.0;
      double res2 = 0.0, noise2 = 0.0;
      ps.clear();
      for (size_t g : group) {
        const size_t i = movers[g];
        res2 += (d[i] - a - b * (p0[i] - pm)).squaredNorm();
        noise2 += FlowNoiseVariance(d[i].norm());
        ps.push_back((*p_moving)[i]);
      }
      // Per-component residual variance (2m equations, 3 unknowns), and the part of it that is
      // model error rather than the members' own noise (it applies to a joining track too).
      const double s2_fit = m > 2 ? res2 / (2.0 * m - 3.0) : 0.0;
      const double misfit2 = std::max(0.0, s2_fit - noise2 / m);
      const double p_group = MedianInPlace(&ps);
      // Highest a joining track may be: join_max_height_m above the road at the foot's depth
      // (flat road: height = h (b_foot - b) / b_foot).
      const double b_min = b_foot * (1.0 - options.join_max_height_m / height_m);
      queue.clear();
      for (size_t g : group) queue.push_back(movers[g]);
      for (size_t q = 0; q < queue.size(); ++q) {
        grid.Neighbors(queue[q], &near);
        for (size_t j : near) {
          // Candidates: static tracks, and the outliers that are outliers only for lying too
          // close to the FOE to have a direction (the field decides them as well as any).
          // Movers, joined ones included, are not.
          const bool near_foe = (*labels)[j] == VectorLabel::kOutlier && evidences[j].near_foe;
          const bool candidate =
              ((*labels)[j] == VectorLabel::kStatic && evidences[j].usable) || near_foe;
          if (!candidate) continue;
          // Positively road (along the radial line, as fast as the road at its pixel, and that
          // flow above noise): decided, not ambiguous. Beside an oncoming car the road some rows
          // above its foot lies deeper and flows as the car's field predicts there; it is the
          // road all the same. Near the horizon the road's flow is within noise of zero and
          // "road-like" says nothing (a car ahead at our speed is road-like there too).
          if (RoadLike(evidences[j]) && RoadFlowAboveNoise(evidences[j])) continue;
          // Within the group's columns (plus the mask's disc radius: its outermost tracks are
          // not quite its outline): beside the object is what it does not occlude.
          if (p0[j].x() < x_lo - margin || p0[j].x() > x_hi + margin) continue;
          // Each track is tested once per group and frame: its sums take one residual.
          if (tested[j] == group_index) continue;
          tested[j] = group_index;
          const double bj = plane.BelowHorizonPx(camera, p0[j]);
          if (bj > b_foot || bj < b_min) continue;
          const Eigen::Vector2d res = d[j] - a - b * (p0[j] - pm);
          const double s2 = FlowNoiseVariance(d[j].norm()) + misfit2 +
                            s2_fit * (1.0 / m + (sxx > 0.0 ? (p0[j] - pm).squaredNorm() / sxx : 0));
          Accumulator& acc = accumulators[vectors[j].track_id];
          const int gap = frame - acc.last_join_frame;
          if (acc.last_join_frame < 0 || gap > AccumulatorMaxGap()) {
            acc.join.setZero();
            acc.v_join = 0.0;
          } else {
            acc.join *= std::pow(k, gap);
            acc.v_join *= std::pow(k2, gap);
          }
          acc.join += res;
          acc.v_join += s2;
          acc.last_join_frame = frame;
          // 2 components: |res|^2 / s2 is chi-square with 2 degrees of freedom.
          if (res.squaredNorm() > gate2 * s2) continue;
          if (acc.join.squaredNorm() > gate2 * acc.v_join) continue;
          (*labels)[j] = VectorLabel::kMoving;
          (*p_moving)[j] = std::max((*p_moving)[j], p_group);
          queue.push_back(j);
        }
      }
    }
  }

  FrameResult Classify(int frame_index, const std::vector<FlowVector>& vectors,
                       const cv::Mat& prev_gray, const cv::Mat& gray, GeometricReport* report,
                       const cv::Mat& image, const std::function<void()>& await_prepared) {
    // A PrepareDense running on another thread is waited for before the dense stage reads its
    // work, and in any case before returning (nothing writes this classifier after that).
    bool awaited = !await_prepared;
    auto await = [&] {
      if (awaited) return;
      awaited = true;
      await_prepared();
    };
    Stopwatch watch;
    FrameResult r;
    r.frame_index = frame_index;
    r.vectors = vectors;
    const size_t n = vectors.size();
    r.labels.assign(n, VectorLabel::kStatic);
    r.p_moving.assign(n, 0.0);
    r.mask = cv::Mat::zeros(size, CV_8UC1);
    GeometricReport local;
    GeometricReport& rep = report ? *report : local;
    rep.z.assign(n, 0.0);
    rep.timings = ClassifierTimings();
    rep.timings.classification_ms = watch.LapMs();  // result set-up

    std::vector<Eigen::Vector2d> p0(n), p1(n);
    for (size_t i = 0; i < n; ++i) {
      p0[i] = vectors[i].p0;
      p1[i] = vectors[i].p1;
    }
    p0 = camera.UndistortPixels(p0);
    p1 = camera.UndistortPixels(p1);
    rep.ego = EstimateEgoMotion(K, p0, p1, options.ego, last_foe);
    last_foe = rep.ego.success && rep.ego.foe ? rep.ego.foe : std::nullopt;
    // Translation that the flow does not determine (max_foe_sigma_px): what the vectors show is
    // the rotation, and everything that follows runs with the static-camera logic as for a
    // camera that does not translate (on the background model below), except that the speed is
    // unknown rather than zero.
    const double sigma_foe_raw = std::sqrt(0.5 * std::max(0.0, rep.ego.foe_covariance.trace()));
    const bool unobservable = rep.ego.success && !rep.ego.stationary && rep.ego.rotation_only_R &&
                              rep.ego.foe && sigma_foe_raw > options.max_foe_sigma_px;
    EgoMotion rotation_only;
    if (unobservable) {
      rotation_only = rep.ego;
      rotation_only.R = *rep.ego.rotation_only_R;
      rotation_only.stationary = true;
      rotation_only.foe.reset();
      rotation_only.reversing = false;
      last_foe.reset();
    }
    const EgoMotion& ego = unobservable ? rotation_only : rep.ego;

    // The background's image motion, frame t -> t-1: the de-rotation K R^T K^-1; when the
    // translation is not observable, the homography of the dominant plane if one fits (a
    // camera that barely translates sees the road or a facade move by one homography, and a
    // rotation alone leaves that plane's parallax; on the DAVIS clip mask F 0.444 with the
    // rotation, 0.450 with the homography: a small share of the fallback's gain, most of which
    // is the noise scale and the dense support below). Its residual d is what the tests score.
    Eigen::Matrix3d background_H = K * ego.R.transpose() * K_inv;
    bool homography = false;
    if (unobservable) {
      const HomographyEstimate h = EstimateHomography(p1, p0, options.unobservable_homography);
      if (h.success) background_H = h.H;
      homography = h.success;
    }
    std::vector<Eigen::Vector2d> d(n);
    for (size_t i = 0; i < n; ++i) {
      d[i] =
          (homography ? ApplyHomography(background_H, p1[i]) : Derotate(K, K_inv, ego.R, p1[i])) -
          p0[i];
    }
    std::vector<Evidence> evidences(n);
    rep.timings.ego_motion_ms = watch.LapMs();

    std::optional<GroundPlane> plane;
    double step = 0.0;  // camera displacement per frame in units of the camera height
    double sigma_foe = options.foe_sigma_floor_px;
    // Flow noise of this frame's static-camera logic (>= flow_noise_px; see below), pixels.
    double flow_noise = options.flow_noise_px;
    bool scored = false;
    if (!ego.success) {
      r.note = "no ego-motion: " + ego.failure_reason;
    } else if (ego.stationary) {
      if (unobservable) {
        char buf[160];
        std::snprintf(buf, sizeof(buf),
                      "translation not observable (FOE sigma %.0f px): rotation-only, "
                      "static-camera logic",
                      std::min(sigma_foe_raw, 1e9));
        r.note = buf;
      } else {
        r.stationary = true;
        r.note = "vehicle not translating: static-camera logic";
        scale_init = true;
        q = 0.0;
        q_var = 0.0;
      }
      // The background model leaves the static points' residual flow at the tracking noise,
      // plus whatever parallax a small translation gives off the model (a hand-held camera)
      // and the model error of approximate intrinsics: the noise is the residuals' own scale
      // when that is larger. Their 75th percentile: a 2D Gaussian residual of sigma s per axis
      // has length quantile s sqrt(-2 ln(1 - p)), 1.67 s at p = 0.75, and moving objects
      // rarely carry a quarter of the vectors (the stationary test needs 80 % to fit), while
      // the parallax spreads the static residuals beyond a Gaussian's core. On the DAVIS clip
      // mask F 0.39 with the median (p = 0.5), 0.46 with it; the synthetic stop-and-go scene
      // is at the noise floor either way.
      std::vector<double> lengths(n);
      for (size_t i = 0; i < n; ++i) lengths[i] = d[i].norm();
      if (n > 0) {
        const size_t k = (3 * n) / 4;
        std::nth_element(lengths.begin(), lengths.begin() + k, lengths.end());
        flow_noise = std::max(flow_noise, lengths[k] / kRayleighQuantile75);
      }
      const double noise = flow_noise;
      for (size_t i = 0; i < n; ++i) {
        // Static camera: any flow is motion. Both components accumulate as signed sums.
        Evidence& ev = evidences[i];
        ev.perp = d[i].x();
        ev.s_perp = noise;
        ev.back = 0.0;
        ev.s_par = noise;
        ev.ground = std::abs(d[i].y());
        ev.has_ground = true;
        ev.z = d[i].norm() / noise;
        rep.z[i] = ev.z;
      }
      scored = true;
    } else if (!ego.foe) {
      r.note = "translation parallel to the image plane: no FOE";
    } else {
      const Eigen::Vector2d foe = *ego.foe;
      r.foe_ideal = foe;
      r.contracting = ego.reversing;
      sigma_foe = std::max(options.foe_sigma_floor_px,
                           std::sqrt(0.5 * std::max(0.0, ego.foe_covariance.trace())));
      plane = GroundPlane::FromFoe(camera, foe, 1.0, ego.reversing);
      if (plane) last_plane = plane;
      // First pass without the ground bound: direction evidence, and the road vectors.
      const std::vector<char> still = StaysPut(vectors, frame_index);
      std::vector<double> q_samples;
      const double h_nominal = height.value_or(Height().value_or(kNominalHeightM));
      const Eigen::Vector3d lateral_axis =
          plane ? plane->direction.cross(plane->normal).normalized() : Eigen::Vector3d::UnitX();
      for (size_t i = 0; i < n; ++i) {
        const Evidence ev = Score(p0[i], d[i], foe, ego.reversing, sigma_foe, options.flow_noise_px,
                                  nullptr, 0.0, 1e9, vectors[i].aperture);
        rep.z[i] = ev.z;
        if (!ev.usable) {
          r.labels[i] = VectorLabel::kOutlier;
          evidences[i] = ev;  // why it is unusable (JoinObjects reads near_foe)
          continue;
        }
        if (!plane || ev.z > 2.0) continue;
        if (still[i]) continue;  // fixed to the camera (still_min_frames)
        if (plane->BelowHorizonPx(camera, p0[i]) <= options.ground_min_below_horizon_px) continue;
        const std::optional<Eigen::Vector3d> X = plane->Intersect(camera, p0[i]);
        if (!X) continue;
        // Distance along the road (positive whichever way the vehicle moves).
        const double forward = std::abs(X->dot(plane->direction)) * h_nominal;
        const double lateral = std::abs(X->dot(lateral_axis)) * h_nominal;
        if (lateral > options.road_max_lateral_m || forward < options.road_min_distance_m ||
            forward > options.road_max_distance_m) {
          continue;
        }
        // Exact displacement from the radial flow of a road point at camera depth Z:
        // rho1 / rho0 = Z / (Z - q t_z)  =>  q = Z (rho1 - rho0) / (rho1 t_z).
        const double rho0 = (p0[i] - foe).norm();
        const double rho1 = (p0[i] + d[i] - foe).norm();
        const double qi = X->z() * (rho1 - rho0) / (rho1 * plane->direction.z());
        if (std::isfinite(qi) && qi > 0.0) q_samples.push_back(qi);
      }
      rep.num_road_vectors = static_cast<int>(q_samples.size());
      std::optional<double> measured;
      double measured_sigma = 0.0;
      if (static_cast<int>(q_samples.size()) >= options.road_min_vectors) {
        measured = Median(q_samples);
        std::vector<double> dev(q_samples.size());
        for (size_t k = 0; k < q_samples.size(); ++k) dev[k] = std::abs(q_samples[k] - *measured);
        measured_sigma =
            std::max(0.02 * *measured,
                     1.4826 * Median(dev) / std::sqrt(static_cast<double>(q_samples.size())));
        rep.measured_step_per_height = measured;
      }
      const std::optional<double> h_now = Height();
      if (options.known_speed_kmh && fps) {
        const double step_m = *options.known_speed_kmh / 3.6 / *fps;
        if (!height && measured && *measured > 0.0) height_samples.push_back(step_m / *measured);
        const std::optional<double> h_use = Height();
        if (h_use) {
          q = step_m / *h_use;
          scale_init = true;
          q_var = 0.0;
        } else if (measured) {
          UpdateScale(*measured, measured_sigma);
        }
      } else if (measured) {
        UpdateScale(*measured, measured_sigma);
      } else if (scale_init && q > 0.0) {
        const double process = options.speed_process_noise * q;
        q_var += process * process;  // prediction only
      }
      (void)h_now;
      step = scale_init ? q : 0.0;
      // Second pass with the ground bound.
      for (size_t i = 0; i < n; ++i) {
        if (r.labels[i] == VectorLabel::kOutlier) continue;
        evidences[i] = Score(p0[i], d[i], foe, ego.reversing, sigma_foe, options.flow_noise_px,
                             plane ? &*plane : nullptr, step, 1e9, vectors[i].aperture);
        rep.z[i] = evidences[i].z;
        if (!evidences[i].usable) r.labels[i] = VectorLabel::kOutlier;
      }
      if (plane && step > 0.0 && options.object_depth_band_px > 0.0) {
        ObjectDepthTest(p0, foe, *plane, height.value_or(Height().value_or(kNominalHeightM)),
                        r.labels, &evidences);
        for (size_t i = 0; i < n; ++i) rep.z[i] = std::max(rep.z[i], evidences[i].z);
      }
      scored = true;
    }

    // Speed.
    const std::optional<double> h_use = Height();
    if (!height && h_use) r.estimated_camera_height_m = h_use;
    if (scale_init && fps && h_use && ego.success && !unobservable && (ego.stationary || ego.foe)) {
      r.speed_kmh = q * *h_use * *fps * 3.6;
      r.speed_sigma_kmh = std::sqrt(std::max(0.0, q_var)) * *h_use * *fps * 3.6;
      r.flow_scale = q;
    } else if (r.note.empty() && scored) {
      r.note = !h_use ? "no camera height: speed unknown"
                      : (!fps ? "no fps: speed unknown" : "no road scale yet: speed unknown");
    }

    // Temporal evidence per track.
    std::vector<char> saturated(n, 0);  // log-odds at their clamp (support_exempts_saturated)
    new_tracks.clear();                 // first vectors with some evidence (new_track_min_group)
    for (size_t i = 0; i < n; ++i) {
      if (r.labels[i] == VectorLabel::kOutlier) continue;
      if (scored) {
        const double za = Accumulate(vectors[i].track_id, frame_index, evidences[i], d[i]);
        rep.z[i] = std::max(rep.z[i], za);
      }
      const double l = scored ? FrameLogOdds(rep.z[i], options.neutral_z) : 0.0;
      const TrackEvidence::State& st = evidence.Update(vectors[i].track_id, frame_index, l);
      r.labels[i] = st.moving ? VectorLabel::kMoving : VectorLabel::kStatic;
      r.p_moving[i] = Sigmoid(st.log_odds);
      // ... and that moves in the image: a track that stays put is fixed to the camera (a
      // reflection, dirt on the lens) as often as it is on a vehicle keeping our speed.
      // Not in the unobservable-translation fallback, whose residuals hold a hand-held camera's
      // parallax, persistent on the near background (DAVIS mask F 0.450 -> 0.445 with it).
      saturated[i] = !unobservable && st.log_odds >= options.evidence.max_log_odds &&
                     d[i].norm() > 3.0 * options.flow_noise_px;
      if (st.updates == 1 && st.log_odds >= options.new_track_min_log_odds) {
        new_tracks.push_back({i, st.log_odds});
      }
    }
    evidence.Prune(frame_index);
    PruneAccumulators(frame_index);
    if (options.new_track_min_group > 0 && scored && !unobservable) {
      JoinNewTracks(vectors, d, &r.labels, &r.p_moving);
    }
    // A moving object shows on more than one feature; a lone "moving" track is far more often
    // a bad LK match (lane-marking aperture, occlusion edge). Lone movers are reported static,
    // unless their evidence is saturated (support_exempts_saturated).
    if (options.min_support_tracks > 0) {
      std::vector<size_t> movers;
      for (size_t i = 0; i < n; ++i) {
        if (r.labels[i] == VectorLabel::kMoving) movers.push_back(i);
      }
      std::vector<Eigen::Vector2d> ends(movers.size());
      std::vector<double> radii(movers.size(), options.support_radius_px);
      for (size_t k = 0; k < movers.size(); ++k) {
        ends[k] = vectors[movers[k]].p1;
        // Near movers' tracks lie far apart: the support radius grows as the link radius of
        // the mask's groups does (cluster_radius_flow_fraction), and not in the fallback.
        if (!unobservable) {
          radii[k] = std::max(options.support_radius_px, LinkRadius(evidences[movers[k]], false));
        }
      }
      const double max_radius =
          radii.empty() ? options.support_radius_px : *std::max_element(radii.begin(), radii.end());
      const NeighborGrid grid(ends, max_radius);
      std::vector<size_t> near;
      for (size_t k = 0; k < movers.size(); ++k) {
        const size_t a = movers[k];
        grid.Neighbors(k, &near);
        int support = 0;
        for (size_t b : near) {
          const double rr = std::max(radii[k], radii[b]);
          support += (ends[b] - ends[k]).squaredNorm() <= rr * rr;
        }
        if (support < options.min_support_tracks &&
            !(options.support_exempts_saturated && saturated[a])) {
          r.labels[a] = VectorLabel::kStatic;
          r.p_moving[a] = std::min(r.p_moving[a], 0.5);
        }
      }
    }

    // The object extent's height cap is in metres: without a camera height (given, or estimated
    // from a known speed) it has no scale, and the footage may not be from a road vehicle at
    // all (uncalibrated fallback). Measured on the DAVIS clip with a nominal 1.5 m, `run` +
    // `eval`: F 0.169 -> 0.157, the false groups of a hand-held camera grown.
    const std::optional<double> h_join = Height();
    if (options.join_gate > 0.0 && scored && plane && step > 0.0 && !ego.stationary && h_join) {
      JoinObjects(p0, d, vectors, evidences, *plane, *h_join, frame_index, &r.labels, &r.p_moving);
    }

    if (r.foe_ideal) {
      const Eigen::Vector2d fd = camera.DistortPixel(*r.foe_ideal);
      r.foe = (fd.allFinite() && (camera.UndistortPixel(fd) - *r.foe_ideal).norm() < 0.5)
                  ? fd
                  : *r.foe_ideal;
    }

    rep.timings.classification_ms += watch.LapMs();

    // Masks and objects.
    sparse.create(size, CV_8UC1);
    sparse.setTo(0);
    sparse_bounds = cv::Rect();
    wide_support.clear();
    wide_points.clear();
    std::vector<cv::Point> moving_points;
    std::vector<bool> grows;  // per moving point: whether a dense region grows from it
    for (size_t i = 0; i < n; ++i) {
      if (r.labels[i] != VectorLabel::kMoving) continue;
      moving_points.emplace_back(cvRound(vectors[i].p1.x()), cvRound(vectors[i].p1.y()));
      grows.push_back(evidences[i].z >= options.dense_grow_seed_min_z);
    }
    // The wide dense support is used only where the dense support is (below), and only when the
    // translation is observable; the shapes are not collected otherwise.
    const bool collect_wide = options.dense && options.dense_support_px > 0 && !ego.stationary &&
                              !unobservable && options.dense_support_flow_fraction > 0.0;
    // The colour cut's seeds (used only with dense masks and the refinement) need the labels and
    // the images alone: found while the helper may still be making the dense flow.
    const bool may_refine = options.dense && options.refine_masks && scored && !gray.empty() &&
                            gray.size() == size && prev_gray.size() == size;
    if (may_refine) {
      refine_background.clear();
      outline_candidates.clear();
      outline_background.clear();
      for (size_t i = 0; i < n; ++i) {
        if (r.labels[i] == VectorLabel::kMoving) outline_candidates.push_back(i);
        if (r.labels[i] != VectorLabel::kStatic) continue;
        outline_background.push_back(i);
        refine_background.emplace_back(cvRound(vectors[i].p1.x()), cvRound(vectors[i].p1.y()));
      }
      // The moving tracks the cut fixes as foreground: not the outline tracks, which sit on
      // the background beside an object (options.outline).
      FindOutlineTracks(prev_gray, gray, vectors, outline_candidates, outline_background,
                        options.outline, &outline_scratch, &outline);
      refine_seeds.clear();
      for (size_t i : outline_candidates) {
        if (outline[i]) continue;
        refine_seeds.emplace_back(cvRound(vectors[i].p1.x()), cvRound(vectors[i].p1.y()));
      }
    }
    rep.timings.masks_ms = watch.LapMs();
    // Dense first: the groups' bridges (cluster_bridge_factor) look at its texture map.
    await();
    rep.timings.masks_ms += watch.LapMs();  // the wait, if any
    const bool have_dense = options.dense && !gray.empty() && scored &&
                            Dense(prev_gray, gray, ego, background_H, flow_noise,
                                  plane ? &*plane : nullptr, step, sigma_foe);
    rep.timings.dense_ms = watch.LapMs();
    if (have_dense) {
      // Made here (inside dense_ms) or by PrepareDense on another thread.
      rep.timings.dense_flow_ms = dense_flow_ms;
      if (dense_flow_inline) rep.timings.dense_ms -= dense_flow_ms;
    }
    auto clusters = [&] {
      FillTrackClusters(vectors, d, evidences, r.labels, !unobservable, collect_wide, p0,
                        scored && !ego.stationary ? ego.foe : std::nullopt, have_dense,
                        &rep.track_groups);
    };
    if (have_dense) {
      // The tracks' discs and hulls (FillTrackClusters: `sparse`, the groups, the wide support)
      // and the dense regions (FuseDense: `moving_small`) read the same inputs and write
      // buffers of their own: made on two threads at once. No exception may leave a parallel
      // body: each task keeps its own, rethrown below.
      std::exception_ptr errors[2];
      cv::parallel_for_(
          cv::Range(0, 2),
          [&](const cv::Range& range) {
            for (int k = range.start; k < range.end; ++k) {
              try {
                if (k == 0) {
                  clusters();
                } else {
                  FuseDense(moving_points, grows);
                }
              } catch (...) {
                errors[k] = std::current_exception();
              }
            }
          },
          2);
      for (const std::exception_ptr& e : errors) {
        if (e) std::rethrow_exception(e);
      }
    } else {
      clusters();
    }
    rep.timings.masks_ms += watch.LapMs();
    if (have_dense) {
      // A camera that truly stands still has reliable dense flow (the stop-and-go scene loses
      // mask F 0.540 -> 0.495 with the support); one whose translation is unobservable still
      // has parallax, and DIS spreads it (DAVIS: 0.34 -> 0.46 with the support).
      if (options.dense_support_px > 0 && (!ego.stationary || unobservable)) {
        // Dense pixels only near the objects the tracks found: DIS spreads an object's flow into
        // the sky and the road around it, and a thin pole's tracks would otherwise seed a
        // region the size of the sky behind it. At the dense resolution, where the dense mask
        // is: a dense pixel is kept if its block is within reach of the track-based mask, that
        // mask reduced to the dense grid (a block is set where most of its pixels are) and
        // dilated by the reach at that scale. The kept area differs from a full-resolution
        // dilation's by less than a block, at a small fraction of its cost (a 25 px ellipse over
        // up to 1280x720 was 3.3 of the masks stage's 15 ms). Mask F as with the full-resolution
        // dilation (mean over the 9 synthetic scenes 0.787 vs 0.786, DAVIS 0.588 vs 0.589); a
        // block set by any of its pixels (max-pooling) lost 0.013 on DAVIS.
        mask_resizer.Resize(sparse, sparse_bounds, small_size, &sparse_small);
        cv::threshold(sparse_small, sparse_small, 127, 255, cv::THRESH_BINARY);
        const int reach =
            std::max(1, static_cast<int>(std::lround(options.dense_support_px * small_size.width /
                                                     static_cast<double>(size.width))));
        const cv::Mat k =
            cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * reach + 1, 2 * reach + 1});
        DilateNearSetPixels(sparse_small, k, &support);
        AddWideSupport(small_size);
        cv::bitwise_and(moving_small, support, moving_small);
      }
      cv::resize(moving_small, r.mask, size, 0, 0, cv::INTER_NEAREST);
    }
    cv::bitwise_or(r.mask, sparse, r.mask);
    const bool carries = have_dense && options.refine_masks && options.carry_masks;
    // A vehicle standing still carries too (carry_still_max_rotation_deg), a panning camera
    // that the translation test also calls stationary does not.
    if (carries && carry_frame == frame_index - 1 && !unobservable &&
        (!ego.stationary || RotationDeg(ego.R) < options.carry_still_max_rotation_deg)) {
      CarryMasks(vectors, d, r.labels, &r.mask);
    }
    if (have_dense && options.refine_masks) {
      const std::vector<cv::Point>& static_points = refine_background;
      const bool colour = image.type() == CV_8UC3 && image.size() == gray.size();
      // Where the translation is unobservable, the regions come from a background homography's
      // residual, which parallax produces too, and are no evidence to hold pixels against their
      // colour: no region prior there (DAVIS mask F 0.592 with it, 0.633 without). A vehicle
      // that stands still keeps it (`stop-and-go` 0.934; without it in its stationary frames
      // 0.920), although DAVIS's frames of a panning camera, also "stationary", lose with it
      // (0.639 without the prior at all).
      MaskRefineOptions refine = options.refine;
      if (unobservable) refine.region_prior = 0.0;
      RefineMaskByAppearance(colour ? image : gray, refine_seeds, static_points, refine,
                             &refine_scratch, &r.mask);
    }
    if (options.fill_holes) FillHoles(&r.mask, &fill_scratch);
    Objects(&r);
    // Objects() labelled the final mask: kept for the next frame.
    if (carries) std::swap(carry_components, components);
    carry_frame = carries ? frame_index : -2;
    rep.timings.masks_ms += watch.LapMs();
    await();
    return r;
  }

  // carry_masks: adds to `mask` (frame t, before the colour cut) each region of frame t-1's
  // final mask (carry_components), moved to frame t by the motion of its moving tracks.
  // `d` are the vectors' de-rotated flows (ideal pixels).
  void CarryMasks(const std::vector<FlowVector>& vectors, const std::vector<Eigen::Vector2d>& d,
                  const std::vector<VectorLabel>& labels, cv::Mat* mask) {
    const BoxedComponents& cc = carry_components;
    if (cc.count <= 1) return;
    // The region a track was in at t-1: its t-1 end, in the input image's pixels as the mask.
    carry_members.resize(cc.count);
    for (std::vector<size_t>& m : carry_members) m.clear();
    for (size_t i = 0; i < vectors.size(); ++i) {
      if (labels[i] != VectorLabel::kMoving) continue;
      const int c = cc.LabelAt(cv::Point(cvRound(vectors[i].p0.x()), cvRound(vectors[i].p0.y())));
      if (c > 0) carry_members[c].push_back(i);
    }
    ScaleTranslationOptions fit_options;
    fit_options.min_points = options.carry_min_tracks;
    const double focal = 0.5 * (K(0, 0) + K(1, 1));
    for (int c = 1; c < cc.count; ++c) {
      const std::vector<size_t>& m = carry_members[c];
      if (static_cast<int>(m.size()) < options.carry_min_tracks) continue;
      carry_from.clear();
      carry_to.clear();
      for (size_t i : m) {
        carry_from.push_back(vectors[i].p0);
        carry_to.push_back(vectors[i].p1);
      }
      const ScaleTranslationReport fit = FitScaleTranslation(carry_from, carry_to, fit_options);
      if (!fit.success ||
          !(fit.scale >= 1.0 / options.carry_max_scale && fit.scale <= options.carry_max_scale)) {
        continue;
      }
      carry_flow.clear();
      for (size_t k : fit.inliers) carry_flow.push_back(d[m[k]].norm());
      if (Median(carry_flow) < options.carry_min_flow_rad * focal) continue;
      // The region's box moved, and each of its pixels taken from where the inverse motion puts
      // it (nearest pixel).
      const double s = fit.scale;
      const Eigen::Vector2d& t = fit.translation;
      const cv::Rect b = cc.Bounds(c);
      const cv::Rect moved =
          cv::Rect(cv::Point(static_cast<int>(std::floor(s * b.x + t.x())),
                             static_cast<int>(std::floor(s * b.y + t.y()))),
                   cv::Point(static_cast<int>(std::ceil(s * (b.x + b.width) + t.x())) + 1,
                             static_cast<int>(std::ceil(s * (b.y + b.height) + t.y())) + 1)) &
          cv::Rect(0, 0, mask->cols, mask->rows);
      if (moved.empty()) continue;
      carried_scratch.create(mask->size(), CV_8UC1);  // a no-op after the first region
      cv::Mat carried = carried_scratch(moved);
      for (int y = moved.y; y < moved.y + moved.height; ++y) {
        unsigned char* row = carried.ptr<unsigned char>(y - moved.y);
        const int sy = cvRound((y - t.y()) / s);
        for (int x = moved.x; x < moved.x + moved.width; ++x) {
          row[x - moved.x] = cc.LabelAt(cv::Point(cvRound((x - t.x()) / s), sy)) == c ? 255 : 0;
        }
      }
      // Not where a static track of the region moved otherwise (carry_veto_radius_px): there
      // the region held background at t - 1, which the motion would carry along.
      if (options.carry_veto_radius_px > 0) {
        const int radius = cvRound(options.carry_veto_radius_px * s);
        for (size_t i = 0; i < vectors.size(); ++i) {
          if (labels[i] != VectorLabel::kStatic) continue;
          const Eigen::Vector2d& p0 = vectors[i].p0;
          if (cc.LabelAt(cv::Point(cvRound(p0.x()), cvRound(p0.y()))) != c) continue;
          const Eigen::Vector2d to = s * p0 + t;
          const double tolerance = options.cluster_flow_tolerance_px +
                                   options.cluster_flow_tolerance_rel * (to - p0).norm();
          if ((vectors[i].p1 - to).norm() <= tolerance) continue;
          cv::circle(carried, cv::Point(cvRound(to.x()) - moved.x, cvRound(to.y()) - moved.y),
                     radius, 0, cv::FILLED);
        }
      }
      cv::Mat target = (*mask)(moved);
      cv::bitwise_or(target, carried, target);
    }
  }

  // The support of the groups in wide_support, at the dense resolution (`small`), OR-ed into
  // `support`: a hulled group's hull grown by its reach (a closed polyline of that half-width,
  // whose round ends make it the hull's Minkowski sum with a disc), a group of discs its discs
  // grown by its reach. The hull is the full-resolution one, scaled (scaling keeps it convex
  // up to the rounding of its corners).
  void AddWideSupport(cv::Size small) {
    const double sx = small.width / static_cast<double>(size.width);
    const double sy = small.height / static_cast<double>(size.height);
    for (const WideSupport& w : wide_support) {
      const int reach = std::max(1, static_cast<int>(std::lround(w.reach_px * sx)));
      wide_scaled.clear();
      for (size_t k = w.begin; k < w.end; ++k) {
        wide_scaled.emplace_back(cvRound(wide_points[k].x * sx), cvRound(wide_points[k].y * sy));
      }
      if (w.hulled) {
        cv::fillConvexPoly(support, wide_scaled, 255);
        const cv::Point* pts = wide_scaled.data();
        const int npts = static_cast<int>(wide_scaled.size());
        cv::polylines(support, &pts, &npts, 1, true, 255, 2 * reach + 1);
      } else {
        const int r = reach + static_cast<int>(std::lround(w.disc_px * sx));
        for (const cv::Point& p : wide_scaled) cv::circle(support, p, r, 255, cv::FILLED);
      }
    }
  }

  // Link radius of one moving track for GroupByFlow, pixels: grows with how far its flow is
  // from a static point's (see cluster_radius_flow_fraction).
  double LinkRadius(const Evidence& ev, bool metric = true) const {
    double residual = std::max(std::abs(ev.perp), ev.back);
    if (ev.has_ground) residual = std::max(residual, ev.ground);
    if (ev.has_fast) residual = std::max(residual, ev.fast);
    double r = options.cluster_radius_flow_fraction * residual;
    // ... and with the track's size scale (cluster_radius_metric_m): at b pixels below the
    // horizon the road lies f h / b ahead, where S metres span S b / h pixels. A point above
    // the road is nearer than the road seen at its pixel, so this is the smaller of the spans:
    // two tracks of one object that far apart are within S of each other.
    if (metric && options.cluster_radius_metric_m > 0.0 &&
        ev.below > options.ground_min_below_horizon_px) {
      const std::optional<double> h = Height();
      if (h) r = std::max(r, options.cluster_radius_metric_m * ev.below / *h);
    }
    return std::clamp(r, options.cluster_radius_px,
                      std::max(options.cluster_radius_px, options.cluster_max_radius_px));
  }

  // Radius of the discs around a group's tracks, pixels. A hulled group's hull already covers
  // what lies between its tracks; its discs add what lies beyond them, and how much of an
  // object does scales with its size in the image, for which its de-rotated flow (pixels per
  // frame) stands in: a car far ahead near the FOE or keeping our speed flows a fraction of a
  // pixel, and its outline tracks' discs are mostly background (a halo); a near car, oncoming
  // or passing, flows many pixels and its textureless panels reach well beyond its tracks. A
  // group without a hull keeps at least mask_radius_px: its discs are all of its region.
  int DiscRadius(bool hulled, double derotated_flow_px) const {
    if (options.mask_radius_flow_fraction <= 0.0) return options.mask_radius_px;
    const int scaled = cvRound(std::min<double>(
        options.mask_max_radius_px, options.mask_radius_flow_fraction * derotated_flow_px));
    return hulled ? scaled : std::max(options.mask_radius_px, scaled);
  }

  // FillTrackClusters' buffers.
  struct ClusterScratch {
    std::vector<size_t> movers;
    std::vector<Eigen::Vector2d> ends, flows;
    std::vector<double> radii, fx, fy, dx, dy;
    std::vector<cv::Point> points, hull;
    Expansion expansion;
  } cluster_scratch;

  // Sparse tracks sit on an object's corners and edges, not on its (often textureless) body:
  // discs around them cover a fraction of it. Moving tracks are grouped into objects (single
  // linkage: closer than cluster_radius_px and with similar flow, since one rigid object moves
  // coherently and two neighbouring ones rarely alike) and each group of at least
  // hull_min_tracks is filled by its convex hull. Cars, buses, cyclists and pedestrians are close
  // to convex in the image; the hull never reaches beyond the outermost moving tracks.
  // The discs around a hulled group's tracks scale with its de-rotated flow (see
  // mask_radius_flow_fraction): `derotated` is each vector's de-rotated flow. With
  // `collect_wide`, the groups whose dense support reaches farther are kept in wide_support.
  // With a FOE (`foe`, undistorted, as `ideal_p0`, the vectors' undistorted starts) and
  // cluster_expansion, tracks also link as parts of one object that comes closer or draws away
  // (see GroupByFlow).
  void FillTrackClusters(const std::vector<FlowVector>& vectors,
                         const std::vector<Eigen::Vector2d>& derotated,
                         const std::vector<Evidence>& evidences,
                         const std::vector<VectorLabel>& labels, bool scale_links,
                         bool collect_wide, const std::vector<Eigen::Vector2d>& ideal_p0,
                         const std::optional<Eigen::Vector2d>& foe, bool bridge,
                         std::vector<TrackGroup>* track_groups) {
    // Buffers kept across frames (every element is written before it is read).
    ClusterScratch& cs = cluster_scratch;
    std::vector<size_t>& movers = cs.movers;
    movers.clear();
    for (size_t i = 0; i < vectors.size(); ++i) {
      if (labels[i] == VectorLabel::kMoving) movers.push_back(i);
    }
    std::vector<Eigen::Vector2d>& ends = cs.ends;
    std::vector<Eigen::Vector2d>& flows = cs.flows;
    std::vector<double>& radii = cs.radii;
    ends.resize(movers.size());
    flows.resize(movers.size());
    radii.resize(movers.size());
    for (size_t a = 0; a < movers.size(); ++a) {
      ends[a] = vectors[movers[a]].p1;
      flows[a] = vectors[movers[a]].p1 - vectors[movers[a]].p0;
      radii[a] = scale_links ? LinkRadius(evidences[movers[a]]) : options.cluster_radius_px;
    }
    Expansion& expansion = cs.expansion;
    expansion.positions.clear();
    expansion.flows.clear();
    expansion.tau.clear();
    expansion.min_flow_px = 0.0;
    const bool expand = options.cluster_expansion && foe && scale_links;
    if (expand) {
      expansion.min_flow_px = options.cluster_expansion_min_flow_px;
      for (size_t i : movers) {
        const Eigen::Vector2d r = ideal_p0[i] - *foe;
        expansion.positions.push_back(ideal_p0[i]);
        expansion.flows.push_back(derotated[i]);
        expansion.tau.push_back(r.squaredNorm() > 1.0 ? derotated[i].dot(r) / r.squaredNorm()
                                                      : 0.0);
      }
    }
    TrackGroups groups =
        GroupByFlow(ends, flows, radii, options.cluster_flow_tolerance_px,
                    options.cluster_flow_tolerance_rel, &frame_pool, expand ? &expansion : nullptr);
    // The tracker's attention follows the groups before any bridge: the same with and without
    // dense masks.
    std::vector<cv::Point>& points = cs.points;
    std::vector<cv::Point>& hull = cs.hull;
    std::vector<double>& fx = cs.fx;
    std::vector<double>& fy = cs.fy;
    std::vector<double>& dx = cs.dx;
    std::vector<double>& dy = cs.dy;
    for (const auto& [root, members] : groups) {
      if (static_cast<int>(members.size()) < options.mask_min_tracks) continue;
      points.clear();
      fx.clear();
      fy.clear();
      for (size_t k : members) {
        points.emplace_back(cvRound(ends[k].x()), cvRound(ends[k].y()));
        fx.push_back(flows[k].x());
        fy.push_back(flows[k].y());
      }
      TrackGroup group;
      group.box = cv::boundingRect(points);
      group.num_tracks = static_cast<int>(members.size());
      group.median_flow = {MedianInPlace(&fx), MedianInPlace(&fy)};
      track_groups->push_back(group);
    }
    if (bridge && scale_links && options.cluster_bridge_factor > 1.0 && !groups.empty()) {
      BridgeGroups(vectors, labels, movers, ends, flows, radii, expand ? &expansion : nullptr,
                   &groups);
    }
    for (auto& [root, members] : groups) {
      for (size_t& k : members) k = movers[k];  // -> vector indices
    }
    for (const auto& [root, members] : groups) {
      const int size = static_cast<int>(members.size());
      if (size < options.mask_min_tracks) continue;
      points.clear();
      dx.clear();
      dy.clear();
      for (size_t i : members) {
        points.emplace_back(cvRound(vectors[i].p1.x()), cvRound(vectors[i].p1.y()));
        dx.push_back(derotated[i].x());
        dy.push_back(derotated[i].y());
      }
      const bool hulled = options.hull_min_tracks > 0 && size >= options.hull_min_tracks;
      const double derotated_flow = std::hypot(MedianInPlace(&dx), MedianInPlace(&dy));
      const int radius = DiscRadius(hulled, derotated_flow);
      if (hulled) cv::convexHull(points, hull);
      if (collect_wide) {
        const double reach = std::min<double>(options.dense_support_max_px,
                                              options.dense_support_flow_fraction * derotated_flow);
        if (reach > options.dense_support_px) {
          // A hulled group's support grows from its hull, a group of discs' from its tracks.
          const std::vector<cv::Point>& shape = hulled ? hull : points;
          WideSupport w;
          w.begin = wide_points.size();
          wide_points.insert(wide_points.end(), shape.begin(), shape.end());
          w.end = wide_points.size();
          w.hulled = hulled;
          w.disc_px = radius;
          w.reach_px = reach;
          wide_support.push_back(w);
        }
      }
      if (radius > 0) {
        for (const cv::Point& p : points) cv::circle(sparse, p, radius, 255, cv::FILLED);
      }
      if (hulled) cv::fillConvexPoly(sparse, hull, 255);
      // The discs' and the hull's pixels, with a pixel to spare for the rasterisation.
      const cv::Rect box = cv::boundingRect(points);
      const int pad = std::max(radius, 0) + 1;
      sparse_bounds |= cv::Rect(box.tl() - cv::Point(pad, pad), box.br() + cv::Point(pad, pad));
    }
  }

  // cluster_bridge_factor: merges the groups (root -> entries of ends, flows and radii,
  // GroupByFlow's inputs; `movers` each entry's vector index) that two of their tracks
  // bridge: farther apart than their link radius, up to the factor x it, their flows fitting as
  // GroupByFlow's do, the line between them clear of static tracks (frame t), no static track in
  // the box between their columns from the lower of the two groups' tops to the lower of their
  // bottoms, and the line mostly without texture for the dense flow (frame t - 1; this frame's
  // Dense() made `texture`). O(pairs within the bridge radius x static tracks in their columns).
  void BridgeGroups(const std::vector<FlowVector>& vectors, const std::vector<VectorLabel>& labels,
                    const std::vector<size_t>& movers, const std::vector<Eigen::Vector2d>& ends,
                    const std::vector<Eigen::Vector2d>& flows, const std::vector<double>& radii,
                    const Expansion* expansion, TrackGroups* groups) {
    // Each entry's group, by index into the groups, and a union-find over the groups.
    bridge_group.assign(ends.size(), 0);
    bridge_parent.clear();
    for (const auto& [root, members] : *groups) {
      for (size_t k : members) bridge_group[k] = static_cast<int>(bridge_parent.size());
      bridge_parent.push_back(static_cast<int>(bridge_parent.size()));
    }
    auto find = [&](int g) {
      while (bridge_parent[g] != g) g = bridge_parent[g] = bridge_parent[bridge_parent[g]];
      return g;
    };
    bridge_static.clear();
    for (size_t i = 0; i < vectors.size(); ++i) {
      if (labels[i] == VectorLabel::kStatic) bridge_static.push_back(vectors[i].p1);
    }
    // ... and by x, for the region between a bridge's groups.
    bridge_static_x.assign(bridge_static.begin(), bridge_static.end());
    std::sort(bridge_static_x.begin(), bridge_static_x.end(),
              [](const Eigen::Vector2d& p, const Eigen::Vector2d& q) { return p.x() < q.x(); });
    // Each group's highest and lowest track end (the smallest and the largest y).
    bridge_bottom.assign(bridge_parent.size(), -std::numeric_limits<double>::infinity());
    bridge_top.assign(bridge_parent.size(), std::numeric_limits<double>::infinity());
    for (size_t k = 0; k < ends.size(); ++k) {
      bridge_bottom[bridge_group[k]] = std::max(bridge_bottom[bridge_group[k]], ends[k].y());
      bridge_top[bridge_group[k]] = std::min(bridge_top[bridge_group[k]], ends[k].y());
    }
    const double clear = options.cluster_bridge_clear_px;
    const std::optional<NeighborGrid> static_grid =
        clear > 0.0 && !bridge_static.empty()
            ? std::optional<NeighborGrid>(std::in_place, bridge_static, clear)
            : std::nullopt;
    const double max_radius =
        options.cluster_bridge_factor * *std::max_element(radii.begin(), radii.end());
    const NeighborGrid grid(ends, max_radius);
    const double sx = static_cast<double>(small_size.width) / size.width;
    const double sy = static_cast<double>(small_size.height) / size.height;
    const double spacing = std::max(1.0, clear);  // between the line's sample points, pixels
    bool merged = false;
    for (size_t a = 0; a < ends.size(); ++a) {
      grid.Neighbors(a, &bridge_near);
      for (size_t b : bridge_near) {
        if (b <= a || find(bridge_group[a]) == find(bridge_group[b])) continue;
        const Eigen::Vector2d ab = ends[b] - ends[a];
        const double length = ab.norm();
        if (length > options.cluster_bridge_factor * std::max(radii[a], radii[b])) continue;
        if (!FlowsFit(flows, a, b, options.cluster_flow_tolerance_px,
                      options.cluster_flow_tolerance_rel, expansion)) {
          continue;
        }
        const int steps = std::max(1, static_cast<int>(std::ceil(length / spacing)));
        bool blocked = false;
        for (int k = 0; static_grid && k <= steps && !blocked; ++k) {
          const Eigen::Vector2d q = ends[a] + ab * (static_cast<double>(k) / steps);
          static_grid->Nearest(q, 1, &bridge_nearest);
          blocked =
              !bridge_nearest.empty() && (bridge_static[bridge_nearest[0]] - q).norm() <= clear;
        }
        if (blocked) continue;
        // Nor anywhere between the two tracks' columns from the lower of the groups' tops to
        // the lower of their bottoms: between two cars side by side the road and what lies
        // beyond show there, between a car's two halves its body does. On the Udacity clip the
        // two cars ahead, a smooth road between them, were one object in 3 of its 38 frames
        // with the line's test alone, in 2 with the region below the line.
        const double x_lo = std::min(ends[a].x(), ends[b].x());
        const double x_hi = std::max(ends[a].x(), ends[b].x());
        const double y_top = std::max(bridge_top[bridge_group[a]], bridge_top[bridge_group[b]]);
        const double y_bottom =
            std::max(bridge_bottom[bridge_group[a]], bridge_bottom[bridge_group[b]]);
        auto it = std::lower_bound(bridge_static_x.begin(), bridge_static_x.end(), x_lo,
                                   [](const Eigen::Vector2d& p, double x) { return p.x() < x; });
        for (; it != bridge_static_x.end() && it->x() <= x_hi && !blocked; ++it) {
          blocked = it->y() > y_top && it->y() < y_bottom;
        }
        if (blocked) continue;
        // The texture at frame t - 1, where the dense flow's texture map is: the tracks' t - 1
        // ends, the line's inner points.
        const Eigen::Vector2d q0 = vectors[movers[a]].p0, q1 = vectors[movers[b]].p0;
        int flat = 0;
        for (int k = 1; k < steps; ++k) {
          const Eigen::Vector2d q = q0 + (q1 - q0) * (static_cast<double>(k) / steps);
          const int x = std::clamp(static_cast<int>(q.x() * sx), 0, small_size.width - 1);
          const int y = std::clamp(static_cast<int>(q.y() * sy), 0, small_size.height - 1);
          flat += texture.at<float>(y, x) < options.dense_min_texture;
        }
        if (steps > 1 && flat < options.cluster_bridge_flat_fraction * (steps - 1)) continue;
        bridge_parent[find(bridge_group[a])] = find(bridge_group[b]);
        merged = true;
      }
    }
    if (!merged) return;
    TrackGroups bridged(&frame_pool);  // swapped with *groups: the same resource
    for (auto& [root, members] : *groups) {
      std::pmr::vector<size_t>& into = bridged[find(bridge_group[members[0]])];
      into.insert(into.end(), members.begin(), members.end());
    }
    groups->swap(bridged);
  }

  // Turns the per-pixel candidates (moving_small) into object regions, at the dense resolution:
  //  * a candidate region is kept only if at least `dense_min_tracks` moving tracks end in it
  //    (dense flow alone is too noisy on weak texture to declare an object);
  //  * from every moving track the region grows over connected pixels whose dense flow matches
  //    the track's own (a distant rigid object moves coherently, and its flow jumps at its
  //    outline), within dense_grow_radius_px of the track. This fills the parts of an object that
  //    no test can decide by itself (the top of a car ahead at the horizon, a crossing pedestrian's
  //    radial parts). Only tracks with `grows` set seed a region (dense_grow_seed_min_z).
  void FuseDense(const std::vector<cv::Point>& moving_points, const std::vector<bool>& grows) {
    const double sx = static_cast<double>(small_size.width) / size.width;
    const double sy = static_cast<double>(small_size.height) / size.height;
    cv::Mat cc;
    const int num = cv::connectedComponents(moving_small, cc, 8, CV_32S);
    std::vector<int> seeds_in(num, 0);
    std::vector<cv::Point> seeds;
    for (const cv::Point& p : moving_points) {
      const cv::Point q(std::clamp(static_cast<int>(p.x * sx), 0, small_size.width - 1),
                        std::clamp(static_cast<int>(p.y * sy), 0, small_size.height - 1));
      seeds.push_back(q);
      ++seeds_in[cc.at<int>(q)];
    }
    grown.create(small_size, CV_8UC1);
    grown.setTo(0);
    for (int y = 0; y < small_size.height; ++y) {
      const int* c = cc.ptr<int>(y);
      unsigned char* g = grown.ptr<unsigned char>(y);
      for (int x = 0; x < small_size.width; ++x) {
        if (c[x] > 0 && seeds_in[c[x]] >= options.dense_min_tracks) g[x] = 255;
      }
    }
    const int radius = std::max(1, static_cast<int>(options.dense_grow_radius_px * sx));
    std::vector<cv::Point> stack;
    for (size_t k = 0; k < seeds.size(); ++k) {
      // A seed whose flow is within a few sigmas of a static point's there has neighbours whose
      // static flow matches it as well as the object's: its region would grow into the
      // background (the car ahead at our speed, the building beside it).
      if (!grows[k]) continue;
      const cv::Point seed = seeds[k];
      stack.assign(1, seed);
      grown.at<unsigned char>(seed) = 255;
      // Similarity to the seed's own flow, not the neighbour's: a smooth flow field (the road)
      // would otherwise let the region creep anywhere.
      const cv::Vec2f fp = flow.at<cv::Vec2f>(seed);
      const float tol =
          static_cast<float>(options.dense_grow_flow_tolerance_px +
                             options.dense_grow_flow_tolerance_rel * std::hypot(fp[0], fp[1]));
      const int seed_intensity = prev_small.at<unsigned char>(seed);
      while (!stack.empty()) {
        const cv::Point p = stack.back();
        stack.pop_back();
        static const cv::Point kN[4] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
        for (const cv::Point& dn : kN) {
          const cv::Point q = p + dn;
          if (q.x < 0 || q.y < 0 || q.x >= small_size.width || q.y >= small_size.height) continue;
          if (std::abs(q.x - seed.x) > radius || std::abs(q.y - seed.y) > radius) continue;
          unsigned char& g = grown.at<unsigned char>(q);
          if (g) continue;
          const cv::Vec2f fq = flow.at<cv::Vec2f>(q);
          if (std::abs(fq[0] - fp[0]) > tol || std::abs(fq[1] - fp[1]) > tol) continue;
          // Near the FOE everything static has near-zero flow too, so growth needs some
          // evidence, except in textureless pixels, where DIS's flow is the one propagated from
          // the object's own edges and the evidence test cannot run.
          // Textureless pixels join only when they look like the seed: DIS also propagates an
          // object's flow into the sky or the road beside it, whose brightness differs.
          if (zmap.at<float>(q) < options.dense_grow_min_z &&
              (!options.dense_grow_textureless ||
               texture.at<float>(q) >= options.dense_min_texture ||
               std::abs(prev_small.at<unsigned char>(q) - seed_intensity) >
                   options.dense_grow_intensity_tolerance)) {
            continue;
          }
          g = 255;
          stack.push_back(q);
        }
      }
    }
    const cv::Mat k3 = cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3});
    cv::morphologyEx(grown, moving_small, cv::MORPH_CLOSE, k3);
  }

  // Dense per-pixel evidence into moving_small (the dense resolution). `H` is the
  // background's motion t -> t-1 and `flow_noise_px` the sparse vectors' noise, both of this
  // frame (see Classify). Returns false when it could not run (no previous frame).
  bool Dense(const cv::Mat& prev_gray, const cv::Mat& gray, const EgoMotion& ego,
             const Eigen::Matrix3d& H, double flow_noise_px, const GroundPlane* plane, double step,
             double sigma_foe) {
    if (prev_gray.empty() || prev_gray.size() != size || gray.size() != size) return false;
    dense_flow_inline = !(dense_next_ready && dense_next.prev_data == prev_gray.data &&
                          dense_next.cur_data == gray.data);
    if (dense_flow_inline) PrepareDense(prev_gray, gray);
    dense_next_ready = false;
    std::swap(dense_in, dense_next);
    dense_flow_ms = dense_in.ms;
    zmap.create(small_size, CV_32F);
    const double sx = static_cast<double>(size.width) / small_size.width;
    const double sy = static_cast<double>(size.height) / small_size.height;
    // Dense flow at reduced resolution is noisier than LK: its noise in full-resolution pixels
    // is about one small-image pixel's worth of the LK noise.
    const double noise = flow_noise_px * std::max(1.0, 0.5 * (sx + sy));
    for (int y = 0; y < small_size.height; ++y) {
      const cv::Vec2f* f = flow.ptr<cv::Vec2f>(y);
      const float* tex = texture.ptr<float>(y);
      float* z = zmap.ptr<float>(y);
      for (int x = 0; x < small_size.width; ++x) {
        z[x] = 0.0f;
        if (tex[x] < options.dense_min_texture) continue;
        const int i = y * small_size.width + x;
        const Eigen::Vector2d fd(f[x][0] * sx, f[x][1] * sy);
        const Eigen::Vector4d& J = grid_jacobian[i];
        const Eigen::Vector2d p0 = grid_ideal[i];
        const Eigen::Vector2d p1 =
            p0 + Eigen::Vector2d(J(0) * fd.x() + J(1) * fd.y(), J(2) * fd.x() + J(3) * fd.y());
        const Eigen::Vector3d q1 = H * p1.homogeneous();
        const Eigen::Vector2d dd = q1.head<2>() / q1.z() - p0;
        double score = 0.0;
        if (ego.stationary) {
          score = dd.norm() / noise;
        } else if (ego.foe) {
          score = Score(p0, dd, *ego.foe, ego.reversing, sigma_foe, noise, plane, step,
                        options.dense_max_road_flow_px)
                      .z;
        }
        z[x] = static_cast<float>(score);
      }
    }
    cv::compare(zmap, options.dense_z, moving_small, cv::CMP_GT);
    const cv::Mat k3 = cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3});
    cv::morphologyEx(moving_small, moving_small, cv::MORPH_OPEN, k3);
    cv::morphologyEx(moving_small, moving_small, cv::MORPH_CLOSE, k3);
    return true;
  }

  // The image-only half of Dense() into dense_next. Reads only the images, the options and
  // dense_in.flow (DIS starts from the last flow Dense() used, as it did when Dense() ran DIS
  // itself), so it may run on another thread while Classify runs up to its dense stage.
  void PrepareDense(const cv::Mat& prev_gray, const cv::Mat& gray, bool prev_is_last = false) {
    dense_next_ready = false;
    // Taken now: a call that fails below leaves nothing to reuse.
    const bool reuse = prev_is_last && last_cur_data == prev_gray.data &&
                       last_cur_small.size() == small_size && prev_gray.size() == size;
    last_cur_data = nullptr;
    if (!options.dense || prev_gray.size() != size || gray.size() != size) return;
    const Stopwatch watch;
    DenseInputs& d = dense_next;
    if (reuse) {
      last_cur_small.copyTo(d.prev_small);
    } else {
      dense_resizer.Resize(prev_gray, small_size, &d.prev_small);
    }
    dense_resizer.Resize(gray, small_size, &d.cur_small);
    // DIS refines a flow given to it of the right size and type: the last one used, copied so
    // that a pair prepared and then not used leaves the sequence of flows unchanged.
    dense_in.flow.copyTo(d.flow);
    // Forward, t - 1 -> t: the per-pixel test sits at frame t - 1's pixels (its regions grow
    // from the tracks' frame-t ends), while the tracks' groups sit at frame t's; a near car
    // flowing 50 px per frame is 50 px apart in the two. Computed backward (t -> t - 1, at frame
    // t's pixels, texture and intensities from frame t) the masks measured worse: 27 synthetic
    // scenes 0.7876 -> 0.7803, bumpy seed 3 -0.037, overtake -0.012 to -0.022. The support
    // rule and the colour cut, both at frame t, redraw the outline.
    dis->calc(d.prev_small, d.cur_small, d.flow);
    // A copy: the header CornerMinEigenVal returns is on the scratch that both share.
    CornerMinEigenVal(d.prev_small, cv::Rect(cv::Point(), small_size), 5, &texture_scratch)
        .copyTo(d.texture);
    d.prev_data = prev_gray.data;
    d.cur_data = gray.data;
    d.cur_small.copyTo(last_cur_small);
    last_cur_data = gray.data;
    d.ms = watch.ElapsedMs();
    dense_next_ready = true;
  }

  // Where a box touches the road, its bottom centre, in camera coordinates (m); nullopt without
  // a camera height or a road plane, or above the horizon.
  std::optional<Eigen::Vector3d> Foot(const cv::Rect& box, const std::optional<double>& h) const {
    if (!h || !last_plane) return std::nullopt;
    const Eigen::Vector2d foot =
        camera.UndistortPixel(Eigen::Vector2d(box.x + 0.5 * box.width, box.y + box.height - 1.0));
    const std::optional<Eigen::Vector3d> X = last_plane->Intersect(camera, foot);
    if (!X) return std::nullopt;
    return *X * *h;
  }

  // Boxes of one object in consecutive frames overlap by more than this (IoU).
  static constexpr double kObjectMatchIoU = 0.2;

  void Objects(FrameResult* r) {
    // Components of the mask's bounding box only (the rest is background), the same as over
    // the whole frame: most of the 1.5 ms that a 1280x720 frame took is saved.
    LabelComponentsInBox(r->mask, &components);
    const int num = components.count;
    std::vector<int> count(num, 0);
    for (size_t i = 0; i < r->vectors.size(); ++i) {
      if (r->labels[i] != VectorLabel::kMoving) continue;
      ++count[components.LabelAt(
          cv::Point(cvRound(r->vectors[i].p1.x()), cvRound(r->vectors[i].p1.y())))];
    }
    std::vector<DetectedObject> objects;
    const std::optional<double> h = Height();
    drop_label.assign(num, 0);
    bool dropped = false;
    for (int c = 1; c < num; ++c) {
      DetectedObject o;
      o.box = components.Bounds(c);
      const std::optional<Eigen::Vector3d> foot = Foot(o.box, h);
      // Along the road, ahead of the camera whichever way it travels: reversing, the direction
      // of travel points back and the plain projection was negative (until session 35, when
      // that also exempted every far blob of `reverse` from the metric size rule below: 2 x 2
      // px objects "800 m away").
      if (foot) o.distance_m = std::abs(foot->dot(last_plane->direction));
      const int area = components.Area(c);
      // The region's size as a fraction of what a new object needs (>= 1: big enough).
      double size = options.min_object_area_px == 0
                        ? std::numeric_limits<double>::infinity()
                        : area / static_cast<double>(options.min_object_area_px);
      if (options.min_object_area_m2 > 0.0 && o.distance_m &&
          *o.distance_m <= options.object_metric_max_distance_m) {
        // The foot's depth along the optical axis sizes the region.
        const double metres_per_px = foot->z() / (0.5 * (K(0, 0) + K(1, 1)));
        size = area * metres_per_px * metres_per_px / options.min_object_area_m2;
      }
      // A region that no moving vector ends in is no object, whatever its size
      // (min_object_moving_vectors); a continuing object needs less size than a new one
      // (object_keep_area_fraction).
      bool keep = false;
      if (count[c] >= options.min_object_moving_vectors) {
        keep = size >= 1.0;
        if (!keep && size >= options.object_keep_area_fraction) {
          for (const DetectedObject& p : prev_objects) {
            keep = keep || IoU(o.box, p.box) > kObjectMatchIoU;
          }
        }
      }
      if (!keep) {
        dropped = true;
        drop_label[c] = 1;
        continue;
      }
      o.num_vectors = count[c];
      objects.push_back(o);
    }
    // Stable ids: greedy IoU matching with the previous frame's objects.
    std::vector<bool> used(prev_objects.size(), false);
    for (DetectedObject& o : objects) {
      double best = kObjectMatchIoU;
      int best_j = -1;
      for (size_t j = 0; j < prev_objects.size(); ++j) {
        if (used[j]) continue;
        const double iou = IoU(o.box, prev_objects[j].box);
        if (iou > best) {
          best = iou;
          best_j = static_cast<int>(j);
        }
      }
      if (best_j >= 0) {
        used[best_j] = true;
        o.id = prev_objects[best_j].id;
      } else {
        o.id = next_object_id++;
      }
    }
    prev_objects = objects;
    r->objects = std::move(objects);
    // options.mask_objects_only: the regions that are no object leave the published mask. The
    // labels stay as they are: the next frame carries the whole final mask.
    if (options.mask_objects_only && dropped) {
      const cv::Rect& b = components.box;
      for (int y = 0; y < b.height; ++y) {
        const int* label = components.labels.ptr<int>(y);
        unsigned char* m = r->mask.ptr<unsigned char>(b.y + y) + b.x;
        for (int x = 0; x < b.width; ++x) {
          if (drop_label[label[x]]) m[x] = 0;
        }
      }
    }
  }
};

GeometricClassifier::GeometricClassifier(const Camera& camera,
                                         std::optional<double> camera_height_m,
                                         std::optional<double> fps, cv::Size image_size,
                                         const GeometricClassifierOptions& options)
    : impl_(std::make_unique<Impl>(camera, camera_height_m, fps, image_size, options)) {}

GeometricClassifier::~GeometricClassifier() = default;

FrameResult GeometricClassifier::Classify(int frame_index, const std::vector<FlowVector>& vectors,
                                          const cv::Mat& prev_gray, const cv::Mat& gray,
                                          GeometricReport* report, const cv::Mat& image,
                                          const std::function<void()>& await_prepared) {
  return impl_->Classify(frame_index, vectors, prev_gray, gray, report, image, await_prepared);
}

void GeometricClassifier::PrepareDense(const cv::Mat& prev_gray, const cv::Mat& gray,
                                       bool prev_is_last) {
  impl_->PrepareDense(prev_gray, gray, prev_is_last);
}

void GeometricClassifier::Reset() { impl_->Reset(); }

std::optional<double> GeometricClassifier::camera_height_m() const { return impl_->Height(); }

}  // namespace foeground
