#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "foeground/core/camera.h"
#include "foeground/synth/scene.h"

namespace foeground::synth {

struct RenderOptions {
  // Samples per pixel along each axis (2 = 2x2 supersampling). Anti-aliases geometric edges so
  // they do not crawl between frames; textures are additionally band-limited by distance.
  int supersample = 2;
  // Standard deviation of the additive sensor noise, 8-bit grey levels; 0 disables it. The
  // noise is a deterministic function of (seed, frame, pixel).
  double noise_sigma = 1.0;

  // Throws std::invalid_argument naming the field.
  void Check() const;
};

enum class HitKind : std::uint8_t { kSky = 0, kGround = 1, kBox = 2 };

// The first surface a ray meets.
struct RayHit {
  HitKind kind = HitKind::kSky;
  double t = std::numeric_limits<double>::infinity();  // ray parameter; the ray direction has
                                                       // unit z in the camera frame, so t is
                                                       // the depth of the hit, m
  Eigen::Vector3d point = Eigen::Vector3d::Zero();     // world, m (kGround / kBox only)
  int box = -1;        // index into FrameRenderer::boxes() (kBox only)
  int object_id = -1;  // moving object id, -1 = static or sky
  int axis = -1;       // box face hit: local axis 0/1/2 ...
  int sign = 0;        // ... and side (+1 / -1)
};

// Ray-casts one instant of a scene. Holds the camera pose and the box list it used, so tests
// and the truth writer see exactly the geometry that was rendered.
class FrameRenderer {
 public:
  // `camera` must be distortion-free and have width/height set.
  FrameRenderer(const Scene& scene, const Camera& camera, double t,
                const RenderOptions& options = RenderOptions());

  const Pose& pose() const { return pose_; }
  const Camera& camera() const { return camera_; }
  // Static boxes followed by the moving boxes at time t.
  const std::vector<Box>& boxes() const { return boxes_; }

  // Casts the ray through an ideal pixel against every box (no screen-space culling: tests use
  // it as the reference for the culled renderer).
  RayHit Cast(const Eigen::Vector2d& pixel) const;

  // 8-bit BGR image (CV_8UC3). `noise_seed` selects the sensor noise pattern.
  cv::Mat RenderImage(std::uint64_t noise_seed) const;
  // Per pixel (CV_32S) the id of the moving object the pixel-centre ray hits first, 0 where
  // it hits static structure, ground or sky.
  cv::Mat RenderObjectIds() const;

 private:
  struct BoxCache {
    double c = 1.0, s = 0.0;  // cos / sin of yaw
    // Conservative image rectangle (pixels) and smallest camera depth of the box's part in
    // front of the camera: lets a ray skip boxes it cannot hit or that lie behind its hit.
    double x0 = 0.0, y0 = 0.0, x1 = -1.0, y1 = -1.0;
    double z_min = 0.0;
  };
  // Casts the ray through pixel (u, v) (direction `dir`, world) against a tile's candidates,
  // which are sorted by z_min.
  RayHit CastAgainst(double u, double v, const Eigen::Vector3d& dir,
                     const std::vector<int>& candidates) const;
  bool IntersectBox(int index, const Eigen::Vector3d& dir, RayHit* hit) const;
  // Colour of a hit; `spacing_px` is the distance between shading samples in pixels, which
  // sets the texture band-limit, and `stretch` the footprint's elongation (<= 0: derived from
  // the incidence angle).
  Eigen::Vector3f Shade(const RayHit& hit, const Eigen::Vector3d& dir, double spacing_px,
                        double stretch = -1.0) const;
  // A pixel known to see only ground, shaded with anisotropic filtering.
  Eigen::Vector3f ShadeGroundPixel(int x, int y) const;
  Eigen::Vector3d WorldRay(double u, double v) const;
  void BuildTiles();

  const Scene& scene_;
  Camera camera_;
  RenderOptions options_;
  double time_ = 0.0;
  Pose pose_;
  Eigen::Matrix3d ray_from_pixel_;  // R_wc * K^-1
  std::vector<Box> boxes_;
  std::vector<BoxCache> cache_;
  // Screen tiles: candidate boxes per kTile x kTile pixel block.
  int tiles_x_ = 0, tiles_y_ = 0;
  std::vector<std::vector<int>> tiles_;
  std::vector<char> tile_has_moving_;
};

// CDnet-style ground truth from an object-id image: 255 where an object is hit, 170 on the
// 1-pixel ring (8-neighbourhood) just outside any object region, 0 elsewhere. The 255 region
// is exactly the set of pixels whose centre ray hits a moving object.
cv::Mat GroundTruthMask(const cv::Mat& object_ids);

}  // namespace foeground::synth
