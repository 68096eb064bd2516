#include "foeground/flow/outline_tracks.h"

#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "foeground/core/test_textures.h"

namespace foeground {
namespace {

// Smooth random texture, 8-bit.
cv::Mat Texture(int w, int h, unsigned seed) {
  return test_textures::StretchedTexture(cv::Size(w, h), 1.5, seed);
}

// Two frames: a textured background moving by kBackground px a frame (an integer shift, so
// that sampling it is exact), a differently textured 40x40 object at kObject0 in frame t-1
// moving by kObjectFlow, and a flat patch (no texture) of the background.
constexpr int kW = 320, kH = 200;
const cv::Rect kObject0(150, 70, 40, 40);
const cv::Point kBackground(1, 0), kObjectFlow(-3, 0);
const cv::Rect kFlat(20, 20, 40, 40);

struct Frames {
  cv::Mat prev, cur;
};

Frames MakeFrames() {
  // Low contrast (a road's), so that the object's outline dominates an LK window that holds it.
  cv::Mat background;
  Texture(kW + 8, kH, 1).convertTo(background, CV_8U, 0.25, 96.0);
  cv::Mat object = Texture(kObject0.width, kObject0.height, 2);
  cv::bitwise_not(object, object);  // unlike the background's
  Frames f;
  f.prev = background(cv::Rect(4, 0, kW, kH)).clone();
  f.cur = background(cv::Rect(4 - kBackground.x, 0, kW, kH)).clone();
  f.prev(kFlat).setTo(120);
  f.cur(kFlat + kBackground).setTo(120);
  object.copyTo(f.prev(kObject0));
  object.copyTo(f.cur(kObject0 + kObjectFlow));
  return f;
}

FlowVector Vector(double x, double y, cv::Point flow) {
  FlowVector v;
  v.p0 = Eigen::Vector2d(x, y);
  v.p1 = v.p0 + Eigen::Vector2d(flow.x, flow.y);
  return v;
}

// Background tracks on a 16 px lattice, away from the object and the flat patch, with the
// background's flow; their indices into *background.
void AddBackgroundTracks(std::vector<FlowVector>* v, std::vector<size_t>* background) {
  for (int y = 8; y < kH - 8; y += 16) {
    for (int x = 8; x < kW - 8; x += 16) {
      const cv::Point p(x, y);
      cv::Rect near_object = kObject0;
      near_object.x -= 12;
      near_object.y -= 12;
      near_object.width += 24;
      near_object.height += 24;
      if (near_object.contains(p) || kFlat.contains(p)) continue;
      background->push_back(v->size());
      v->push_back(Vector(x, y, kBackground));
    }
  }
}

// Exact frames: the object's own points are explained by its flow only; background points
// beside its outline that report the object's flow (as a straddling LK window does) by the
// background's; a flat patch by both, equally, so it is not called an outline track.
TEST(OutlineTracks, SeparatesObjectPointsFromPointsBesideIt) {
  const Frames f = MakeFrames();
  std::vector<FlowVector> v;
  std::vector<size_t> background, candidates;
  AddBackgroundTracks(&v, &background);
  const size_t first_inside = v.size();
  for (int y = kObject0.y + 5; y < kObject0.br().y - 5; y += 6) {
    for (int x = kObject0.x + 5; x < kObject0.br().x - 5; x += 6) {
      v.push_back(Vector(x, y, kObjectFlow));
    }
  }
  const size_t first_outside = v.size();
  // Trailing side (right: the object moves left) 4 px out, the patch (radius 3) all background
  // in both frames; leading side (left) 8 px out, which the object does not reach in frame t;
  // above and below 4 px out.
  for (int y = kObject0.y + 4; y < kObject0.br().y - 4; y += 8) {
    v.push_back(Vector(kObject0.br().x + 3, y, kObjectFlow));
    v.push_back(Vector(kObject0.x - 8, y, kObjectFlow));
  }
  for (int x = kObject0.x + 4; x < kObject0.br().x - 4; x += 8) {
    v.push_back(Vector(x, kObject0.y - 4, kObjectFlow));
    v.push_back(Vector(x, kObject0.br().y + 3, kObjectFlow));
  }
  const size_t flat = v.size();
  v.push_back(Vector(kFlat.x + 20, kFlat.y + 20, kObjectFlow));
  for (size_t i = first_inside; i < v.size(); ++i) candidates.push_back(i);

  OutlineTrackScratch scratch;
  std::vector<bool> outline;
  FindOutlineTracks(f.prev, f.cur, v, candidates, background, OutlineTrackOptions(), &scratch,
                    &outline);
  ASSERT_EQ(outline.size(), v.size());
  for (size_t i = 0; i < first_inside; ++i) EXPECT_FALSE(outline[i]) << "not a candidate " << i;
  for (size_t i = first_inside; i < first_outside; ++i) {
    EXPECT_FALSE(outline[i]) << "object point " << v[i].p0.transpose();
  }
  for (size_t i = first_outside; i < flat; ++i) {
    EXPECT_TRUE(outline[i]) << "beside the object " << v[i].p0.transpose();
  }
  EXPECT_FALSE(outline[flat]);

  // Off, or too few background tracks for the neighbourhood: nothing is an outline track.
  OutlineTrackOptions off;
  off.patch_radius_px = 0;
  FindOutlineTracks(f.prev, f.cur, v, candidates, background, off, &scratch, &outline);
  EXPECT_EQ(std::count(outline.begin(), outline.end(), true), 0);
  OutlineTrackOptions many;
  many.num_neighbors = static_cast<int>(background.size()) + 1;
  FindOutlineTracks(f.prev, f.cur, v, candidates, background, many, &scratch, &outline);
  EXPECT_EQ(std::count(outline.begin(), outline.end(), true), 0);
}

// What it is for: pyramidal LK (21 px window) started beside the trailing outline follows the
// object. Every such track that reports the object's flow is an outline track; the object's
// own tracks are not.
TEST(OutlineTracks, FlagsLucasKanadeTracksThatFollowTheOutline) {
  const Frames f = MakeFrames();
  std::vector<cv::Point2f> starts;
  for (int y = kObject0.y + 2; y < kObject0.br().y - 2; y += 2) {
    for (int d = 1; d <= 6; ++d) starts.emplace_back(kObject0.br().x - 1 + d, y);  // beside
    for (int d = 6; d <= 12; d += 3) starts.emplace_back(kObject0.br().x - d, y);  // inside
  }
  std::vector<cv::Point2f> ends;
  std::vector<unsigned char> ok;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(f.prev, f.cur, starts, ends, ok, err, cv::Size(21, 21), 2);
  std::vector<FlowVector> v;
  std::vector<size_t> background, candidates;
  AddBackgroundTracks(&v, &background);
  std::vector<bool> follows;
  for (size_t i = 0; i < starts.size(); ++i) {
    if (!ok[i]) continue;
    FlowVector t;
    t.p0 = Eigen::Vector2d(starts[i].x, starts[i].y);
    t.p1 = Eigen::Vector2d(ends[i].x, ends[i].y);
    const Eigen::Vector2d flow = t.p1 - t.p0;
    if ((flow - Eigen::Vector2d(kObjectFlow.x, kObjectFlow.y)).norm() > 0.5) continue;
    candidates.push_back(v.size());
    follows.push_back(kObject0.contains(cv::Point(cvRound(t.p0.x()), cvRound(t.p0.y()))));
    v.push_back(t);
  }
  int beside = 0, inside = 0;
  for (bool in : follows) (in ? inside : beside) += 1;
  ASSERT_GT(beside, 40);  // LK did follow the outline from beside it
  ASSERT_GT(inside, 20);
  OutlineTrackScratch scratch;
  std::vector<bool> outline;
  FindOutlineTracks(f.prev, f.cur, v, candidates, background, OutlineTrackOptions(), &scratch,
                    &outline);
  int checked_beside = 0;
  for (size_t k = 0; k < candidates.size(); ++k) {
    const FlowVector& t = v[candidates[k]];
    // Within the patch radius of the outline the patch holds the object's texture as well, and
    // either explanation may win.
    if (!follows[k] && t.p0.x() < kObject0.br().x + OutlineTrackOptions().patch_radius_px) {
      continue;
    }
    checked_beside += !follows[k];
    EXPECT_EQ(outline[candidates[k]], !follows[k]) << t.p0.transpose();
  }
  EXPECT_GT(checked_beside, 20);
}

TEST(OutlineTracks, RejectsBadOptionsAndImages) {
  const Frames f = MakeFrames();
  std::vector<FlowVector> v{Vector(10, 10, kBackground)};
  OutlineTrackScratch scratch;
  std::vector<bool> outline;
  OutlineTrackOptions o;
  o.patch_radius_px = -1;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = OutlineTrackOptions();
  o.num_neighbors = 0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  o = OutlineTrackOptions();
  o.ratio = 0.0;
  EXPECT_THROW(o.Check(), std::invalid_argument);
  cv::Mat colour;
  cv::cvtColor(f.cur, colour, cv::COLOR_GRAY2BGR);
  EXPECT_THROW(
      FindOutlineTracks(f.prev, colour, v, {0}, {0}, OutlineTrackOptions(), &scratch, &outline),
      std::invalid_argument);
}

}  // namespace
}  // namespace foeground
