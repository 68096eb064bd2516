#include "foeground/synth/render.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/LU>
#include <opencv2/imgproc.hpp>

namespace foeground::synth {
namespace {

constexpr int kTile = 16;               // screen tile edge for box culling, pixels
constexpr double kNearZ = 0.01;         // near plane for culling, m
constexpr double kFogDistance = 350.0;  // e-folding distance of the haze, m
constexpr double kMinT = 1e-6;
// Texture band-limit for a pixel shaded once: octaves fade out between 1.5 and 3 pixels of
// wavelength (Fbm fades between 2 and 4 sample spacings).
constexpr double kUniformSpacingPx = 0.75;
constexpr int kMaxGroundSamples = 8;  // cap on the anisotropic ground samples per pixel

// Road layout in road coordinates (m); matches scene.cc.
constexpr double kLaneEdgeD = 3.5;
constexpr double kKerbD = 5.7;
constexpr double kSidewalkD = 5.9;
constexpr double kVergeD = 9.0;

const Eigen::Vector3f kSkyHorizon(0.82f, 0.86f, 0.90f);
const Eigen::Vector3f kSkyZenith(0.38f, 0.55f, 0.82f);

std::uint32_t HashU32(std::uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

// Lattice hash: the odd multipliers decorrelate x and y, one avalanche round mixes them
// (value noise is the renderer's hot spot, so one round instead of three).
std::uint32_t Hash3(std::uint32_t seed, std::int32_t x, std::int32_t y) {
  return HashU32(seed ^ (static_cast<std::uint32_t>(x) * 0x8DA6B343U) ^
                 (static_cast<std::uint32_t>(y) * 0xD8163841U));
}

float Unit(std::uint32_t h) { return static_cast<float>(h >> 8) * (1.0f / 16777216.0f); }

// Value noise on the unit lattice, smoothstep-interpolated, in [0, 1].
float ValueNoise(std::uint32_t seed, double x, double y) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int32_t>(fx), iy = static_cast<std::int32_t>(fy);
  const double tx = x - fx, ty = y - fy;
  const double sx = tx * tx * (3.0 - 2.0 * tx), sy = ty * ty * (3.0 - 2.0 * ty);
  const float a = Unit(Hash3(seed, ix, iy)), b = Unit(Hash3(seed, ix + 1, iy));
  const float c = Unit(Hash3(seed, ix, iy + 1)), d = Unit(Hash3(seed, ix + 1, iy + 1));
  const double ab = a + (b - a) * sx, cd = c + (d - c) * sx;
  return static_cast<float>(ab + (cd - ab) * sy);
}

// Band-limited fractal noise, zero mean, roughly in [-0.5, 0.5]. Octaves whose wavelength is
// below ~4 sample footprints fade to their mean so distant texture blurs instead of aliasing
// (which would make it flicker and give the tracker false features).
float Fbm(std::uint32_t seed, double x, double y, double wavelength, int octaves, double gain,
          double footprint) {
  double sum = 0.0, norm = 0.0, amp = 1.0, lambda = wavelength;
  for (int o = 0; o < octaves; ++o) {
    norm += amp;
    const double w = std::clamp((lambda / footprint - 2.0) * 0.5, 0.0, 1.0);
    if (w <= 0.0) break;  // every finer octave is faded as well
    sum += amp * w * (ValueNoise(seed + 0x1000193U * o, x / lambda + 0.37 * o, y / lambda) - 0.5);
    amp *= gain;
    lambda *= 0.5;
  }
  return static_cast<float>(sum / norm);
}

// Fraction of a box filter of width `fp` centred at x that overlaps the interval [lo, hi].
float Coverage(double x, double lo, double hi, double fp) {
  const double overlap = std::min(hi, x + 0.5 * fp) - std::max(lo, x - 0.5 * fp);
  return static_cast<float>(std::clamp(overlap / fp, 0.0, 1.0));
}

// Coverage of a periodic pattern: [lo, hi] repeated every `period`; blends to the duty cycle
// once the footprint approaches the period (no moire on distant facades).
float PeriodicCoverage(double x, double period, double lo, double hi, double fp) {
  const double xm = x - period * std::floor(x / period);
  float c = std::max({Coverage(xm, lo, hi, fp), Coverage(xm - period, lo, hi, fp),
                      Coverage(xm + period, lo, hi, fp)});
  const double w = std::clamp((fp - 0.25 * period) / (0.25 * period), 0.0, 1.0);
  return static_cast<float>((1.0 - w) * c + w * (hi - lo) / period);
}

Eigen::Vector3f Mix(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float w) {
  return a + (b - a) * w;
}

bool InRanges(double s, const std::vector<std::pair<double, double>>& ranges) {
  for (const auto& r : ranges) {
    if (s >= r.first && s <= r.second) return true;
  }
  return false;
}

Eigen::Vector3f ShadeGround(const Scene& scene, const Eigen::Vector3d& p, double fp) {
  double s = 0.0, d = 0.0;
  scene.road.ToRoad(p.head<2>(), &s, &d);
  const double ad = std::abs(d);
  const std::uint32_t seed = scene.ground_seed;
  // The noise lives in world x/y so it moves exactly with the geometry.
  const double x = p.x(), y = p.y();
  const bool side_street = InRanges(s, scene.side_streets);
  if (ad < kKerbD || side_street) {
    // Asphalt: large stains plus fine grain; gain 0.75 keeps centimetre-scale grain strong
    // enough for corner detectors near the car.
    const float grain = Fbm(seed, x, y, 2.0, 5, 0.75, fp);
    const float fine = Fbm(seed + 31U, x, y, 0.1, 3, 0.8, fp);
    const float stain = Fbm(seed + 99U, x, y, 12.0, 2, 0.5, fp);
    Eigen::Vector3f c =
        Eigen::Vector3f(0.25f, 0.25f, 0.26f) * (1.0f + 1.4f * grain + 1.5f * fine + 0.5f * stain);
    float paint = 0.0f;
    // Dashed centre line: 3 m dash every 9 m.
    paint = std::max(paint, Coverage(d, -0.06, 0.06, fp) * PeriodicCoverage(s, 9.0, 0.0, 3.0, fp));
    if (!side_street) {
      paint = std::max(paint, Coverage(ad, kLaneEdgeD - 0.075, kLaneEdgeD + 0.075, fp));
    }
    for (const auto& cw : scene.crosswalks) {
      const float along = Coverage(s, cw.first, cw.second, fp);
      if (along > 0.0f && ad < kKerbD) {
        paint = std::max(paint, along * PeriodicCoverage(d + 0.25, 1.0, 0.0, 0.5, fp));
      }
    }
    if (paint > 0.0f) {
      const float wear = Fbm(seed + 7U, x, y, 0.5, 4, 0.6, fp);
      c = Mix(c, Eigen::Vector3f::Constant(0.82f + 0.25f * wear), 0.92f * paint);
    }
    return c;
  }
  if (ad < kSidewalkD) {
    return Eigen::Vector3f(0.62f, 0.62f, 0.60f) *
           (1.0f + 0.5f * Fbm(seed + 3U, x, y, 0.5, 6, 0.7, fp));
  }
  if (ad < kVergeD) {
    // Concrete slabs, 1.5 m along the road, each with its own shade so the joint pattern is
    // not periodic (a periodic pattern lets the tracker lock onto the wrong period).
    const auto slab = static_cast<std::int32_t>(std::floor(s / 1.5));
    const float shade = 0.85f + 0.3f * Unit(Hash3(seed + 17U, slab, ad < 7.45 ? 0 : 1));
    const float n = Fbm(seed + 5U, x, y, 1.0, 7, 0.7, fp);
    Eigen::Vector3f c = Eigen::Vector3f(0.55f, 0.54f, 0.52f) * shade * (1.0f + 0.6f * n);
    const float joint =
        std::max(PeriodicCoverage(s, 1.5, 0.0, 0.03, fp), Coverage(ad, 7.43, 7.47, fp));
    return Mix(c, c * 0.6f, joint);
  }
  // Verge: patchy grass and dirt.
  const float n = Fbm(seed + 11U, x, y, 3.0, 8, 0.7, fp);
  return Mix(Eigen::Vector3f(0.22f, 0.30f, 0.12f), Eigen::Vector3f(0.35f, 0.30f, 0.22f),
             std::clamp(0.5f + 2.0f * n, 0.0f, 1.0f));
}

// Local coordinates of a face point: u across the face, v upwards from the box bottom (side
// faces) or across the second axis (top/bottom), both in metres from the face corner.
void FaceCoords(const Eigen::Vector3d& local, const Eigen::Vector3d& half, int axis, double* u,
                double* v) {
  if (axis == 0) {
    *u = local.y() + half.y();
    *v = local.z() + half.z();
  } else if (axis == 1) {
    *u = local.x() + half.x();
    *v = local.z() + half.z();
  } else {
    *u = local.x() + half.x();
    *v = local.y() + half.y();
  }
}

Eigen::Vector3f ShadeBox(const Box& box, const Eigen::Vector3d& local, int axis, int sign,
                         double world_z, double fp) {
  double u = 0.0, v = 0.0;
  FaceCoords(local, box.half_size, axis, &u, &v);
  const std::uint32_t seed = box.texture_seed + static_cast<std::uint32_t>(axis * 2 + (sign > 0));
  const Eigen::Vector3f base = box.color;
  const Eigen::Vector3f glass(0.10f, 0.12f, 0.15f);
  switch (box.material) {
    case Material::kBuilding: {
      if (axis == 2)
        return Eigen::Vector3f(0.35f, 0.34f, 0.33f) *
               (1.0f + 0.6f * Fbm(seed, u, v, 2.0, 6, 0.6, fp));
      Eigen::Vector3f wall = base * (1.0f + 0.55f * Fbm(seed, u, v, 1.5, 7, 0.65, fp));
      // Floors every 3.2 m, window bays every 3 m; the ground floor has shop windows.
      const bool ground_floor = v < 3.2;
      const float win = ground_floor
                            ? PeriodicCoverage(u, 3.0, 0.3, 2.7, fp) * Coverage(v, 0.3, 2.6, fp)
                            : PeriodicCoverage(u, 3.0, 0.6, 2.4, fp) *
                                  PeriodicCoverage(v, 3.2, 0.8, 2.4, fp) *
                                  Coverage(v, 3.2, 2.0 * box.half_size.z() - 0.6, fp);
      const float cornice = PeriodicCoverage(v, 3.2, 0.0, 0.18, fp);
      wall = Mix(wall, wall * 0.6f, cornice);
      if (win > 0.0f) {
        // Reflections vary per window so every pane is a distinct feature.
        const auto cell = static_cast<std::int32_t>(std::floor(u / 3.0));
        const auto floor = static_cast<std::int32_t>(std::floor(v / 3.2));
        const float lit = Unit(Hash3(seed, cell, floor));
        const Eigen::Vector3f pane =
            glass * (1.0f + 2.5f * lit) +
            Eigen::Vector3f::Constant(0.4f * Fbm(seed + 1U, u, v, 0.8, 4, 0.6, fp));
        wall = Mix(wall, pane, win);
      }
      return wall;
    }
    case Material::kCarBody: {
      Eigen::Vector3f c = base * (1.0f + 0.35f * Fbm(seed, u, v, 0.6, 6, 0.65, fp)) +
                          Eigen::Vector3f::Constant(0.04f);
      // Dark bumper / sill band along the bottom.
      c = Mix(c, Eigen::Vector3f(0.06f, 0.06f, 0.06f), Coverage(v, -1.0, 0.14, fp));
      if (axis == 1) {
        // Wheel arches: dark discs centred on the sill.
        for (double wu : {0.85, 2.0 * box.half_size.x() - 0.85}) {
          const double r = std::hypot(u - wu, v + 0.05);
          c = Mix(c, Eigen::Vector3f(0.03f, 0.03f, 0.03f), Coverage(r, -1.0, 0.36, fp));
        }
        // Door seam.
        c = Mix(c, c * 0.5f,
                Coverage(u, 2.0 * box.half_size.x() * 0.5 - 0.01,
                         2.0 * box.half_size.x() * 0.5 + 0.01, fp));
      } else if (axis == 0) {
        // Lamps near the outer edges, number plate in the middle.
        const Eigen::Vector3f lamp =
            sign > 0 ? Eigen::Vector3f(0.92f, 0.92f, 0.85f) : Eigen::Vector3f(0.75f, 0.08f, 0.06f);
        const double w = 2.0 * box.half_size.y();
        const float lamps = (Coverage(u, 0.12, 0.42, fp) + Coverage(u, w - 0.42, w - 0.12, fp)) *
                            Coverage(v, 0.42, 0.58, fp);
        c = Mix(c, lamp, lamps);
        const float plate =
            Coverage(u, 0.5 * w - 0.26, 0.5 * w + 0.26, fp) * Coverage(v, 0.2, 0.32, fp);
        c = Mix(c, Eigen::Vector3f(0.9f, 0.9f, 0.88f), plate);
      }
      return c;
    }
    case Material::kCarCabin: {
      Eigen::Vector3f c = base * (1.0f + 0.3f * Fbm(seed, u, v, 0.6, 6, 0.65, fp));
      if (axis == 2) return c;
      const Eigen::Vector3f pane =
          glass + Eigen::Vector3f::Constant(0.35f * (0.5f + Fbm(seed + 3U, u, v, 0.7, 5, 0.6, fp)));
      float win = 0.0f;
      if (axis == 1) {
        const double len = 2.0 * box.half_size.x();
        win = Coverage(u, 0.12, len - 0.12, fp) * Coverage(v, 0.06, 0.44, fp) *
              (1.0f - Coverage(u, 0.5 * len - 0.06, 0.5 * len + 0.06, fp));
      } else {
        const double w = 2.0 * box.half_size.y();
        win = Coverage(u, 0.1, w - 0.1, fp) * Coverage(v, 0.06, 0.44, fp);
      }
      return Mix(c, pane, win);
    }
    case Material::kPole:
      return base * (1.0f + 0.4f * Fbm(seed, u, v, 0.4, 5, 0.6, fp));
    case Material::kPerson: {
      const double top = box.center.z() + box.half_size.z();
      Eigen::Vector3f c = base;
      if (world_z > top - 0.25) {
        c = Eigen::Vector3f(0.78f, 0.58f, 0.45f);  // head
        c = Mix(c, Eigen::Vector3f(0.15f, 0.1f, 0.07f),
                Coverage(world_z, top - 0.08, top + 1.0, fp));
      } else if (world_z < 0.85) {
        c = box.object_id >= 0 ? Eigen::Vector3f(0.12f, 0.14f, 0.30f) : base * 0.5f;
      }
      return c * (1.0f + 0.45f * Fbm(seed, u, v, 0.25, 5, 0.6, fp));
    }
    case Material::kBike: {
      Eigen::Vector3f c = base * (1.0f + 0.4f * Fbm(seed, u, v, 0.3, 5, 0.6, fp));
      if (axis == 1) {
        const double len = 2.0 * box.half_size.x();
        for (double wu : {0.35, len - 0.35}) {
          const double r = std::hypot(u - wu, v - 0.35);
          c = Mix(c, Eigen::Vector3f(0.02f, 0.02f, 0.02f), Coverage(r, 0.25, 0.35, fp));
        }
      }
      return c;
    }
  }
  return base;
}

}  // namespace

void RenderOptions::Check() const {
  if (supersample < 1 || supersample > 8) {
    throw std::invalid_argument("supersample: must be in [1, 8], got " +
                                std::to_string(supersample));
  }
  if (!std::isfinite(noise_sigma) || noise_sigma < 0.0 || noise_sigma > 50.0) {
    throw std::invalid_argument("noise_sigma: must be in [0, 50] grey levels");
  }
}

FrameRenderer::FrameRenderer(const Scene& scene, const Camera& camera, double t,
                             const RenderOptions& options)
    : scene_(scene), camera_(camera), options_(options), time_(t) {
  options_.Check();
  camera_.Check();
  if (camera_.width <= 0 || camera_.height <= 0) {
    throw std::invalid_argument("camera: width and height must be set");
  }
  if (camera_.HasDistortion()) throw std::invalid_argument("camera: must be distortion-free");
  pose_ = scene.CameraPose(t);
  ray_from_pixel_ = pose_.R_wc * camera_.K.inverse();
  boxes_ = scene.static_boxes;
  const std::vector<Box> moving = scene.MovingBoxes(t);
  boxes_.insert(boxes_.end(), moving.begin(), moving.end());
  cache_.resize(boxes_.size());
  for (size_t i = 0; i < boxes_.size(); ++i) {
    cache_[i].c = std::cos(boxes_[i].yaw);
    cache_[i].s = std::sin(boxes_[i].yaw);
  }
  BuildTiles();
}

void FrameRenderer::BuildTiles() {
  tiles_x_ = (camera_.width + kTile - 1) / kTile;
  tiles_y_ = (camera_.height + kTile - 1) / kTile;
  tiles_.assign(static_cast<size_t>(tiles_x_) * tiles_y_, {});
  tile_has_moving_.assign(tiles_.size(), 0);
  for (size_t i = 0; i < boxes_.size(); ++i) {
    const Box& b = boxes_[i];
    // The box's 8 corners in the camera frame.
    std::array<Eigen::Vector3d, 8> corner;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d l((k & 1 ? 1 : -1) * b.half_size.x(),
                              (k & 2 ? 1 : -1) * b.half_size.y(),
                              (k & 4 ? 1 : -1) * b.half_size.z());
      const Eigen::Vector3d w(b.center.x() + cache_[i].c * l.x() - cache_[i].s * l.y(),
                              b.center.y() + cache_[i].s * l.x() + cache_[i].c * l.y(),
                              b.center.z() + l.z());
      corner[k] = pose_.ToCamera(w);
    }
    // Project the part in front of the near plane: corners in front plus the near-plane
    // crossings of the 12 edges. Their bounding rectangle bounds the box's image.
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300, z_min = 1e300;
    bool any = false;
    auto add = [&](const Eigen::Vector3d& p) {
      const Eigen::Vector2d q = camera_.Project(p);
      z_min = std::min(z_min, p.z());
      x0 = std::min(x0, q.x());
      y0 = std::min(y0, q.y());
      x1 = std::max(x1, q.x());
      y1 = std::max(y1, q.y());
      any = true;
    };
    for (int k = 0; k < 8; ++k) {
      if (corner[k].z() > kNearZ) add(corner[k]);
    }
    for (int a = 0; a < 8; ++a) {
      for (int bit : {1, 2, 4}) {
        const int c = a | bit;
        if (c == a) continue;
        const Eigen::Vector3d& p = corner[a];
        const Eigen::Vector3d& q = corner[c];
        if ((p.z() > kNearZ) != (q.z() > kNearZ)) {
          const double f = (kNearZ - p.z()) / (q.z() - p.z());
          add(p + f * (q - p));
        }
      }
    }
    if (!any) continue;
    // The rectangle keeps half a pixel of margin against rounding; the minimum depth is exact
    // for a convex box (its nearest point in depth is a vertex or a near-plane crossing).
    cache_[i].x0 = x0 - 0.5;
    cache_[i].y0 = y0 - 0.5;
    cache_[i].x1 = x1 + 0.5;
    cache_[i].y1 = y1 + 0.5;
    cache_[i].z_min = z_min;
    // One pixel of margin covers the sub-sample offsets.
    const int px0 = static_cast<int>(std::floor(std::max(x0 - 1.0, -1.0)));
    const int py0 = static_cast<int>(std::floor(std::max(y0 - 1.0, -1.0)));
    const int px1 = static_cast<int>(std::ceil(std::min(x1 + 1.0, camera_.width + 1.0)));
    const int py1 = static_cast<int>(std::ceil(std::min(y1 + 1.0, camera_.height + 1.0)));
    if (px1 < 0 || py1 < 0 || px0 >= camera_.width || py0 >= camera_.height) continue;
    const int tx0 = std::max(0, px0 / kTile), tx1 = std::min(tiles_x_ - 1, px1 / kTile);
    const int ty0 = std::max(0, py0 / kTile), ty1 = std::min(tiles_y_ - 1, py1 / kTile);
    for (int ty = ty0; ty <= ty1; ++ty) {
      for (int tx = tx0; tx <= tx1; ++tx) {
        const size_t ti = static_cast<size_t>(ty) * tiles_x_ + tx;
        tiles_[ti].push_back(static_cast<int>(i));
        if (b.object_id >= 0) tile_has_moving_[ti] = 1;
      }
    }
  }
  // Nearest first, so a ray can stop as soon as its hit is nearer than the next box. Ties
  // broken by index: the order (and so the output) is deterministic.
  for (auto& tile : tiles_) {
    std::sort(tile.begin(), tile.end(), [this](int a, int b) {
      return cache_[a].z_min != cache_[b].z_min ? cache_[a].z_min < cache_[b].z_min : a < b;
    });
  }
}

Eigen::Vector3d FrameRenderer::WorldRay(double u, double v) const {
  return ray_from_pixel_ * Eigen::Vector3d(u, v, 1.0);
}

bool FrameRenderer::IntersectBox(int index, const Eigen::Vector3d& dir, RayHit* hit) const {
  const Box& b = boxes_[index];
  const double c = cache_[index].c, s = cache_[index].s;
  const Eigen::Vector3d o = pose_.t_wc - b.center;
  const double ol[3] = {c * o.x() + s * o.y(), -s * o.x() + c * o.y(), o.z()};
  const double dl[3] = {c * dir.x() + s * dir.y(), -s * dir.x() + c * dir.y(), dir.z()};
  double t_near = -1e300, t_far = 1e300;
  int axis = -1, sign = 0;
  for (int a = 0; a < 3; ++a) {
    const double h = b.half_size[a];
    if (std::abs(dl[a]) < 1e-15) {
      if (std::abs(ol[a]) > h) return false;
      continue;
    }
    double t1 = (-h - ol[a]) / dl[a], t2 = (h - ol[a]) / dl[a];
    // Entering through the face whose outward normal opposes the ray.
    int entry_sign = dl[a] > 0 ? -1 : 1;
    if (t1 > t2) std::swap(t1, t2);
    if (t1 > t_near) {
      t_near = t1;
      axis = a;
      sign = entry_sign;
    }
    t_far = std::min(t_far, t2);
    if (t_near > t_far) return false;
  }
  if (t_near < kMinT || t_near >= hit->t) return false;  // behind, inside, or occluded
  hit->kind = HitKind::kBox;
  hit->t = t_near;
  hit->box = index;
  hit->object_id = b.object_id;
  hit->axis = axis;
  hit->sign = sign;
  return true;
}

RayHit FrameRenderer::CastAgainst(double u, double v, const Eigen::Vector3d& dir,
                                  const std::vector<int>& candidates) const {
  RayHit hit;
  if (dir.z() < 0.0) {
    const double t = -pose_.t_wc.z() / dir.z();
    if (t > kMinT) {
      hit.kind = HitKind::kGround;
      hit.t = t;
    }
  }
  for (int i : candidates) {
    const BoxCache& bc = cache_[i];
    if (bc.z_min >= hit.t) break;  // this and all later boxes are behind the current hit
    if (u < bc.x0 || u > bc.x1 || v < bc.y0 || v > bc.y1) continue;
    IntersectBox(i, dir, &hit);
  }
  if (hit.kind != HitKind::kSky) hit.point = pose_.t_wc + hit.t * dir;
  if (hit.kind == HitKind::kGround) hit.point.z() = 0.0;  // exact plane, no rounding drift
  return hit;
}

RayHit FrameRenderer::Cast(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector3d dir = WorldRay(pixel.x(), pixel.y());
  RayHit hit;
  if (dir.z() < 0.0) {
    const double t = -pose_.t_wc.z() / dir.z();
    if (t > kMinT) {
      hit.kind = HitKind::kGround;
      hit.t = t;
    }
  }
  for (size_t i = 0; i < boxes_.size(); ++i) IntersectBox(static_cast<int>(i), dir, &hit);
  if (hit.kind != HitKind::kSky) hit.point = pose_.t_wc + hit.t * dir;
  if (hit.kind == HitKind::kGround) hit.point.z() = 0.0;
  return hit;
}

Eigen::Vector3f FrameRenderer::Shade(const RayHit& hit, const Eigen::Vector3d& dir,
                                     double spacing_px, double stretch) const {
  const double len = dir.norm();
  if (hit.kind == HitKind::kSky) {
    const float e = static_cast<float>(std::clamp(2.5 * dir.z() / len, 0.0, 1.0));
    return Mix(kSkyHorizon, kSkyZenith, e);
  }
  Eigen::Vector3d normal(0, 0, 1);
  Eigen::Vector3f albedo;
  double cos_incidence = 1.0;
  if (hit.kind == HitKind::kGround) {
    cos_incidence = std::abs(dir.z()) / len;
  } else {
    const BoxCache& bc = cache_[hit.box];
    Eigen::Vector3d nl = Eigen::Vector3d::Zero();
    nl[hit.axis] = hit.sign;
    normal = {bc.c * nl.x() - bc.s * nl.y(), bc.s * nl.x() + bc.c * nl.y(), nl.z()};
    cos_incidence = std::abs(normal.dot(dir)) / len;
  }
  // Footprint of one sample on the surface, m: the sample spacing at this distance, stretched
  // by the slant (geometric mean of the along- and across-ray footprints).
  if (stretch <= 0.0) stretch = 1.0 / std::sqrt(std::max(cos_incidence, 0.02));
  const double fp = hit.t * len * spacing_px / camera_.fx() * stretch;
  if (hit.kind == HitKind::kGround) {
    albedo = ShadeGround(scene_, hit.point, fp);
  } else {
    const Box& b = boxes_[hit.box];
    const BoxCache& bc = cache_[hit.box];
    const Eigen::Vector3d o = hit.point - b.center;
    const Eigen::Vector3d local(bc.c * o.x() + bc.s * o.y(), -bc.s * o.x() + bc.c * o.y(), o.z());
    albedo = ShadeBox(b, local, hit.axis, hit.sign, hit.point.z(), fp);
  }
  static const Eigen::Vector3d kSun = Eigen::Vector3d(0.35, -0.45, 0.82).normalized();
  const float light = static_cast<float>(0.55 + 0.5 * std::max(0.0, normal.dot(kSun)));
  const float haze = static_cast<float>(1.0 - std::exp(-hit.t * len / kFogDistance));
  return Mix(albedo * light, kSkyHorizon, haze);
}

Eigen::Vector3f FrameRenderer::ShadeGroundPixel(int x, int y) const {
  // Anisotropic filtering: the ground is foreshortened vertically by 1/cos(incidence), so an
  // isotropic band-limit would blur it horizontally far more than needed and leave stripy
  // texture that constrains horizontal flow poorly. Several samples spread over the pixel's
  // height each only need the band-limit of their share of the footprint.
  const Eigen::Vector3d centre = WorldRay(x, y);
  const double ratio = centre.norm() / std::max(std::abs(centre.z()), 1e-9);
  const int n = std::clamp(static_cast<int>(std::ceil(ratio / 1.5)), 1, kMaxGroundSamples);
  const double stretch = std::sqrt(std::max(1.0, ratio / n));
  Eigen::Vector3f acc = Eigen::Vector3f::Zero();
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d dir = WorldRay(x, y + (k + 0.5) / n - 0.5);
    RayHit hit;
    if (dir.z() < 0.0) {
      hit.kind = HitKind::kGround;
      hit.t = -pose_.t_wc.z() / dir.z();
      hit.point = pose_.t_wc + hit.t * dir;
      hit.point.z() = 0.0;
    }
    acc += Shade(hit, dir, kUniformSpacingPx, stretch);
  }
  return acc / static_cast<float>(n);
}

cv::Mat FrameRenderer::RenderImage(std::uint64_t noise_seed) const {
  const int w = camera_.width, h = camera_.height, ss = options_.supersample;
  cv::Mat image(h, w, CV_8UC3);
  const auto nseed = static_cast<std::uint32_t>(noise_seed ^ (noise_seed >> 32));
  // Triangular noise from two uniforms has standard deviation 1/sqrt(6) per unit.
  const float noise_scale = static_cast<float>(options_.noise_sigma * std::sqrt(6.0));
  const float inv = 1.0f / static_cast<float>(ss * ss);
  std::vector<RayHit> hits(static_cast<size_t>(ss * ss));
  std::vector<Eigen::Vector3d> dirs(hits.size());
  for (int y = 0; y < h; ++y) {
    auto* row = image.ptr<cv::Vec3b>(y);
    const int ty = y / kTile;
    for (int x = 0; x < w; ++x) {
      const std::vector<int>& cand = tiles_[static_cast<size_t>(ty) * tiles_x_ + x / kTile];
      // Geometry is supersampled; shading is done once per pixel unless the sub-samples see
      // different surfaces (edges), since textures are already band-limited.
      int n = 0;
      bool uniform = true;
      for (int sy = 0; sy < ss; ++sy) {
        for (int sx = 0; sx < ss; ++sx, ++n) {
          const double u = x + (sx + 0.5) / ss - 0.5, v = y + (sy + 0.5) / ss - 0.5;
          dirs[n] = WorldRay(u, v);
          hits[n] = CastAgainst(u, v, dirs[n], cand);
          uniform = uniform && hits[n].kind == hits[0].kind && hits[n].box == hits[0].box &&
                    hits[n].axis == hits[0].axis && hits[n].sign == hits[0].sign;
        }
      }
      Eigen::Vector3f acc = Eigen::Vector3f::Zero();
      if (uniform && ss > 1 && hits[0].kind == HitKind::kGround) {
        acc = ShadeGroundPixel(x, y);
      } else if (uniform && ss > 1) {
        const Eigen::Vector3d dir = WorldRay(x, y);
        acc = Shade(CastAgainst(x, y, dir, cand), dir, kUniformSpacingPx);
      } else {
        for (int k = 0; k < n; ++k) acc += Shade(hits[k], dirs[k], 1.0 / ss);
        acc *= inv;
      }
      for (int ch = 0; ch < 3; ++ch) {
        float n = 0.0f;
        if (noise_scale > 0.0f) {
          const std::uint32_t hsh = Hash3(nseed + static_cast<std::uint32_t>(ch), x, y);
          n = (Unit(hsh) + Unit(HashU32(hsh)) - 1.0f) * noise_scale;
        }
        // Albedo is RGB; OpenCV images are BGR.
        const float v = acc[2 - ch] * 255.0f + n;
        row[x][ch] = static_cast<unsigned char>(std::clamp(std::lround(v), 0L, 255L));
      }
    }
  }
  return image;
}

cv::Mat FrameRenderer::RenderObjectIds() const {
  const int w = camera_.width, h = camera_.height;
  cv::Mat ids(h, w, CV_32S, cv::Scalar(0));
  for (int y = 0; y < h; ++y) {
    auto* row = ids.ptr<std::int32_t>(y);
    for (int x = 0; x < w; ++x) {
      const size_t ti = static_cast<size_t>(y / kTile) * tiles_x_ + x / kTile;
      if (!tile_has_moving_[ti]) continue;
      const RayHit hit = CastAgainst(x, y, WorldRay(x, y), tiles_[ti]);
      if (hit.object_id >= 0) row[x] = hit.object_id;
    }
  }
  return ids;
}

cv::Mat GroundTruthMask(const cv::Mat& object_ids) {
  CV_Assert(object_ids.type() == CV_32S);
  cv::Mat moving = object_ids > 0;  // 255 / 0
  cv::Mat grown;
  cv::dilate(moving, grown, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  cv::Mat gt(object_ids.size(), CV_8U, cv::Scalar(0));
  gt.setTo(170, grown);
  gt.setTo(255, moving);
  return gt;
}

}  // namespace foeground::synth
