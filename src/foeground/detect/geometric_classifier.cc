#include "foeground/detect/geometric_classifier.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

#include "foeground/core/stopwatch.h"
#include "foeground/estimators/statistics.h"

namespace foeground {
namespace {

constexpr double kNominalHeightM = 1.5;  // only for the road-region bounds when unknown

double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

double IoU(const cv::Rect& a, const cv::Rect& b) {
  const double inter = (a & b).area();
  const double uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0.0;
}

}  // namespace

void GeometricClassifierOptions::Check() const {
  auto fail = [](const char* f, const char* why) {
    throw std::invalid_argument(std::string("GeometricClassifierOptions.") + f + " " + why);
  };
  ego.Check();
  evidence.Check();
  if (!(flow_noise_px > 0.0)) fail("flow_noise_px", "must be > 0");
  if (!(foe_sigma_floor_px >= 0.0)) fail("foe_sigma_floor_px", "must be >= 0");
  if (!(min_foe_distance_px >= 0.0)) fail("min_foe_distance_px", "must be >= 0");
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
  if (min_object_area_px < 0) fail("min_object_area_px", "must be >= 0");
  if (!(dense_only_area_factor >= 1.0)) fail("dense_only_area_factor", "must be >= 1");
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

  // Objects of the previous frame, for stable ids.
  std::vector<DetectedObject> prev_objects;
  int next_object_id = 0;

  // Dense flow.
  cv::Ptr<cv::DISOpticalFlow> dis;
  cv::Size small_size;
  cv::Mat prev_small, cur_small, flow, texture, zmap, moving_small, dense_full;
  // Per dense-grid pixel: its ideal (undistorted) full-resolution coordinate and the 2x2
  // Jacobian of the undistortion there (distorted flow -> ideal flow), row-major [a b c d].
  std::vector<Eigen::Vector2d> grid_ideal;
  std::vector<Eigen::Vector4d> grid_jacobian;
  // Full-resolution scratch images reused across frames: a fresh multi-megabyte cv::Mat per
  // frame costs page faults and zeroing (the label image alone is 4 bytes per pixel).
  cv::Mat sparse, cc_labels, cc_stats, cc_centroids;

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
    scale_init = false;
    q = q_var = 0.0;
    scale_updates = scale_rejections = 0;
    prev_objects.clear();
    prev_small.release();
    last_plane.reset();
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
  struct Evidence {
    double z = 0.0;
    bool usable = true;
  };

  Evidence Score(const Eigen::Vector2d& p0, const Eigen::Vector2d& d, const Eigen::Vector2d& foe,
                 bool reversing, double sigma_foe, double noise, const GroundPlane* plane,
                 double step) const {
    Evidence ev;
    const Eigen::Vector2d radial = p0 - foe;
    const double rho = radial.norm();
    if (!(rho >= options.min_foe_distance_px) || !d.allFinite()) {
      ev.usable = false;
      return ev;
    }
    const Eigen::Vector2d e = (reversing ? -radial : radial) / rho;
    const double d_par = d.dot(e);
    const double d_perp = Cross(e, d);
    const double s_perp = std::sqrt(noise * noise + std::pow(d.norm() * sigma_foe / rho, 2));
    double z = std::abs(d_perp) / s_perp;            // direction
    z = std::max(z, std::max(0.0, -d_par) / noise);  // backwards along the radial line
    if (plane && step > 0.0 &&
        plane->BelowHorizonPx(camera, p0) > options.ground_min_below_horizon_px) {
      const std::optional<Eigen::Vector2d> g = plane->ExactFlow(camera, p0, step);
      if (g) {
        const double bound = (1.0 - options.ground_margin) * g->norm();
        z = std::max(z, (bound - d_par) / noise);  // slower than the road: farther
      }
    }
    ev.z = z;
    return ev;
  }

  FrameResult Classify(int frame_index, const std::vector<FlowVector>& vectors,
                       const cv::Mat& prev_gray, const cv::Mat& gray, GeometricReport* report) {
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
    rep.ego = EstimateEgoMotion(K, p0, p1, options.ego);
    const EgoMotion& ego = rep.ego;

    std::vector<Eigen::Vector2d> d(n);
    for (size_t i = 0; i < n; ++i) d[i] = Derotate(K, K_inv, ego.R, p1[i]) - p0[i];
    rep.timings.ego_motion_ms = watch.LapMs();

    std::optional<GroundPlane> plane;
    double step = 0.0;  // camera displacement per frame in units of the camera height
    double sigma_foe = options.foe_sigma_floor_px;
    bool scored = false;
    if (!ego.success) {
      r.note = "no ego-motion: " + ego.failure_reason;
    } else if (ego.stationary) {
      r.stationary = true;
      r.note = "vehicle not translating: static-camera logic";
      scale_init = true;
      q = 0.0;
      q_var = 0.0;
      for (size_t i = 0; i < n; ++i) rep.z[i] = d[i].norm() / options.flow_noise_px;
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
      std::vector<double> q_samples;
      const double h_nominal = height.value_or(Height().value_or(kNominalHeightM));
      const Eigen::Vector3d lateral_axis =
          plane ? plane->direction.cross(plane->normal).normalized() : Eigen::Vector3d::UnitX();
      for (size_t i = 0; i < n; ++i) {
        const Evidence ev =
            Score(p0[i], d[i], foe, ego.reversing, sigma_foe, options.flow_noise_px, nullptr, 0.0);
        rep.z[i] = ev.z;
        if (!ev.usable) {
          r.labels[i] = VectorLabel::kOutlier;
          continue;
        }
        if (!plane || ev.z > 2.0) continue;
        if (plane->BelowHorizonPx(camera, p0[i]) <= options.ground_min_below_horizon_px) continue;
        const std::optional<Eigen::Vector3d> X = plane->Intersect(camera, p0[i]);
        if (!X) continue;
        const double forward = X->dot(plane->direction) * h_nominal;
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
        rep.z[i] = Score(p0[i], d[i], foe, ego.reversing, sigma_foe, options.flow_noise_px,
                         plane ? &*plane : nullptr, step)
                       .z;
      }
      scored = true;
    }

    // Speed.
    const std::optional<double> h_use = Height();
    if (!height && h_use) r.estimated_camera_height_m = h_use;
    if (scale_init && fps && h_use && ego.success && (ego.stationary || ego.foe)) {
      r.speed_kmh = q * *h_use * *fps * 3.6;
      r.speed_sigma_kmh = std::sqrt(std::max(0.0, q_var)) * *h_use * *fps * 3.6;
      r.flow_scale = q;
    } else if (r.note.empty() && scored) {
      r.note = !h_use ? "no camera height: speed unknown"
                      : (!fps ? "no fps: speed unknown" : "no road scale yet: speed unknown");
    }

    // Temporal evidence per track.
    for (size_t i = 0; i < n; ++i) {
      if (r.labels[i] == VectorLabel::kOutlier) continue;
      const double l = scored ? FrameLogOdds(rep.z[i], options.neutral_z) : 0.0;
      const TrackEvidence::State& st = evidence.Update(vectors[i].track_id, frame_index, l);
      r.labels[i] = st.moving ? VectorLabel::kMoving : VectorLabel::kStatic;
      r.p_moving[i] = Sigmoid(st.log_odds);
    }
    evidence.Prune(frame_index);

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
    std::vector<cv::Point> moving_points;
    for (size_t i = 0; i < n; ++i) {
      if (r.labels[i] != VectorLabel::kMoving) continue;
      const cv::Point p(cvRound(vectors[i].p1.x()), cvRound(vectors[i].p1.y()));
      cv::circle(sparse, p, options.mask_radius_px, 255, cv::FILLED);
      moving_points.push_back(p);
    }
    rep.timings.masks_ms = watch.LapMs();
    const bool have_dense = options.dense && !gray.empty() && scored &&
                            Dense(prev_gray, gray, ego, plane ? &*plane : nullptr, step, sigma_foe);
    rep.timings.dense_ms = watch.LapMs();
    if (have_dense) {
      cv::Mat& labels = cc_labels;
      const cv::Mat& stats = cc_stats;
      const int num = cv::connectedComponentsWithStats(dense_full, cc_labels, cc_stats,
                                                       cc_centroids, 8, CV_32S);
      std::vector<bool> keep(num, false);
      for (const cv::Point& p : moving_points) {
        if (p.x >= 0 && p.y >= 0 && p.x < size.width && p.y < size.height) {
          keep[labels.at<int>(p)] = true;
        }
      }
      const double big = options.dense_only_area_factor * options.min_object_area_px;
      for (int c = 1; c < num; ++c) {
        if (stats.at<int>(c, cv::CC_STAT_AREA) >= big) keep[c] = true;
      }
      keep[0] = false;
      for (int y = 0; y < size.height; ++y) {
        const int* lab = labels.ptr<int>(y);
        unsigned char* out = r.mask.ptr<unsigned char>(y);
        for (int x = 0; x < size.width; ++x) out[x] = keep[lab[x]] ? 255 : 0;
      }
    }
    cv::bitwise_or(r.mask, sparse, r.mask);
    Objects(&r);
    rep.timings.masks_ms += watch.LapMs();
    return r;
  }

  // Dense per-pixel evidence into dense_full (full-resolution 8-bit mask). Returns false when
  // it could not run (no previous frame).
  bool Dense(const cv::Mat& prev_gray, const cv::Mat& gray, const EgoMotion& ego,
             const GroundPlane* plane, double step, double sigma_foe) {
    if (prev_gray.empty() || prev_gray.size() != size || gray.size() != size) return false;
    cv::resize(prev_gray, prev_small, small_size, 0, 0, cv::INTER_AREA);
    cv::resize(gray, cur_small, small_size, 0, 0, cv::INTER_AREA);
    dis->calc(prev_small, cur_small, flow);
    cv::cornerMinEigenVal(prev_small, texture, 5, 3);
    zmap.create(small_size, CV_32F);
    const double sx = static_cast<double>(size.width) / small_size.width;
    const double sy = static_cast<double>(size.height) / small_size.height;
    // Dense flow at reduced resolution is noisier than LK: its noise in full-resolution pixels
    // is about one small-image pixel's worth of the LK noise.
    const double noise = options.flow_noise_px * std::max(1.0, 0.5 * (sx + sy));
    const Eigen::Matrix3d H = K * ego.R.transpose() * K_inv;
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
          score = Score(p0, dd, *ego.foe, ego.reversing, sigma_foe, noise, plane, step).z;
        }
        z[x] = static_cast<float>(score);
      }
    }
    cv::compare(zmap, options.dense_z, moving_small, cv::CMP_GT);
    const cv::Mat k3 = cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3});
    const cv::Mat k5 = cv::getStructuringElement(cv::MORPH_ELLIPSE, {5, 5});
    cv::morphologyEx(moving_small, moving_small, cv::MORPH_OPEN, k3);
    cv::morphologyEx(moving_small, moving_small, cv::MORPH_CLOSE, k5);
    cv::resize(moving_small, dense_full, size, 0, 0, cv::INTER_NEAREST);
    return true;
  }

  void Objects(FrameResult* r) {
    cv::Mat& labels = cc_labels;
    const cv::Mat& stats = cc_stats;
    const int num =
        cv::connectedComponentsWithStats(r->mask, cc_labels, cc_stats, cc_centroids, 8, CV_32S);
    std::vector<int> count(num, 0);
    for (size_t i = 0; i < r->vectors.size(); ++i) {
      if (r->labels[i] != VectorLabel::kMoving) continue;
      const cv::Point p(cvRound(r->vectors[i].p1.x()), cvRound(r->vectors[i].p1.y()));
      if (p.x >= 0 && p.y >= 0 && p.x < size.width && p.y < size.height) {
        ++count[labels.at<int>(p)];
      }
    }
    std::vector<DetectedObject> objects;
    for (int c = 1; c < num; ++c) {
      if (stats.at<int>(c, cv::CC_STAT_AREA) < options.min_object_area_px) continue;
      DetectedObject o;
      o.box = cv::Rect(stats.at<int>(c, cv::CC_STAT_LEFT), stats.at<int>(c, cv::CC_STAT_TOP),
                       stats.at<int>(c, cv::CC_STAT_WIDTH), stats.at<int>(c, cv::CC_STAT_HEIGHT));
      o.num_vectors = count[c];
      objects.push_back(o);
    }
    // Stable ids: greedy IoU matching with the previous frame's objects.
    std::vector<bool> used(prev_objects.size(), false);
    for (DetectedObject& o : objects) {
      double best = 0.2;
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
      // Distance where it touches the road: bottom centre of the box.
      const std::optional<double> h = Height();
      if (h && last_plane) {
        const Eigen::Vector2d foot = camera.UndistortPixel(
            Eigen::Vector2d(o.box.x + 0.5 * o.box.width, o.box.y + o.box.height - 1.0));
        const std::optional<Eigen::Vector3d> X = last_plane->Intersect(camera, foot);
        if (X) o.distance_m = X->dot(last_plane->direction) * *h;
      }
    }
    prev_objects = objects;
    r->objects = std::move(objects);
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
                                          GeometricReport* report) {
  return impl_->Classify(frame_index, vectors, prev_gray, gray, report);
}

void GeometricClassifier::Reset() { impl_->Reset(); }

std::optional<double> GeometricClassifier::camera_height_m() const { return impl_->Height(); }

}  // namespace foeground
