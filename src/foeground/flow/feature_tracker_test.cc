#include "foeground/flow/feature_tracker.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "foeground/core/test_textures.h"

namespace foeground {
namespace {

// Smooth random texture: white noise blurred so LK's brightness-constancy model holds.
cv::Mat Texture(int w, int h, unsigned seed) {
  return test_textures::StretchedTexture(cv::Size(w, h), 2.0, seed);
}

cv::Mat Shift(const cv::Mat& img, double dx, double dy) {
  cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  cv::Mat out;
  cv::warpAffine(img, out, m, img.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);
  return out;
}

TEST(FeatureTracker, RecoversSubpixelTranslation) {
  const cv::Mat a = Texture(640, 360, 1);
  FeatureTracker tracker{FeatureTrackerOptions()};
  EXPECT_TRUE(tracker.Track(a).empty());
  EXPECT_GT(tracker.num_live_tracks(), 300);
  const std::vector<FlowVector> v = tracker.Track(Shift(a, 2.3, -1.4));
  ASSERT_GT(v.size(), 300u);
  // Away from the image border (reflected there), LK on a smooth texture is accurate to a few
  // hundredths of a pixel; 0.1 px is 4x the typical error.
  int near = 0;
  for (const FlowVector& f : v) {
    near += ((f.p1 - f.p0) - Eigen::Vector2d(2.3, -1.4)).norm() < 0.1;
  }
  EXPECT_GT(near, 0.95 * v.size());
}

TEST(FeatureTracker, TrackIdsPersistAndGridCoversImage) {
  const cv::Mat a = Texture(640, 360, 2);
  FeatureTrackerOptions o;
  o.grid_cols = 8;
  o.grid_rows = 4;
  o.max_features = 320;
  FeatureTracker tracker(o);
  tracker.Track(a);
  const auto v1 = tracker.Track(Shift(a, 1.0, 0.5));
  std::map<std::int64_t, Eigen::Vector2d> end1;
  for (const auto& f : v1) end1[f.track_id] = f.p1;
  const auto v2 = tracker.Track(Shift(a, 2.0, 1.0));
  int continued = 0;
  for (const auto& f : v2) {
    auto it = end1.find(f.track_id);
    if (it != end1.end()) {
      ++continued;
      EXPECT_NEAR((it->second - f.p0).norm(), 0.0, 1e-4);  // same feature, same place
    }
  }
  EXPECT_GT(continued, 0.8 * v2.size());
  // Every grid cell has features.
  std::vector<int> cells(32, 0);
  for (const auto& f : v2) {
    ++cells[std::min(3, static_cast<int>(f.p1.y()) / 90) * 8 +
            std::min(7, static_cast<int>(f.p1.x()) / 80)];
  }
  for (int c : cells) EXPECT_GT(c, 0);
}

TEST(FeatureTracker, UniformFramesGiveNoFeatures) {
  FeatureTracker tracker{FeatureTrackerOptions()};
  const cv::Mat black = cv::Mat::zeros(360, 640, CV_8U);
  EXPECT_TRUE(tracker.Track(black).empty());
  EXPECT_EQ(tracker.num_live_tracks(), 0);
  const cv::Mat grey(360, 640, CV_8U, cv::Scalar(128));
  EXPECT_TRUE(tracker.Track(grey).empty());
  EXPECT_EQ(tracker.num_live_tracks(), 0);
}

// A cell whose search found nothing is searched again barren_retry_frames later: texture that
// appears in the uniform right half at frame 3 gets its first features at the first search at or
// after it (searches at 0, r, 2r, ...: frame 3 for r = 1 and 3, frame 4 for r = 2). Counted from
// x = 360 on: the cells at 320-360 hold corners on the half's edge, so are not barren.
TEST(FeatureTracker, BarrenCellsAreSearchedAgainAfterBarrenRetryFrames) {
  const cv::Mat full = Texture(640, 360, 11);
  cv::Mat half = full.clone();
  half.colRange(320, 640).setTo(128);  // the 16 x 9 grid's cells are 40 x 40 px: no cell straddles
  for (const int retry : {1, 2, 3}) {
    FeatureTrackerOptions options;
    options.barren_retry_frames = retry;
    FeatureTracker tracker(options);
    // far[f]: live tracks at x >= 360 after frame f, from the vectors of frame f + 1.
    std::vector<int> far;
    for (int f = 0; f < 7; ++f) {
      const std::vector<FlowVector>& vectors = tracker.Track(f < 3 ? half : full);
      if (f == 0) continue;
      int n = 0;
      for (const FlowVector& v : vectors) n += v.p0.x() >= 360.0;
      far.push_back(n);
    }
    const int expected = retry == 2 ? 4 : 3;
    for (int f = 0; f < expected; ++f) EXPECT_EQ(far[f], 0) << "retry " << retry << " frame " << f;
    // Then topped up: 7 x 9 cells at a share of 10 (1500 / 144) each, up to 630.
    EXPECT_GE(far[expected], 400) << "retry " << retry;
  }
  FeatureTrackerOptions bad;
  bad.barren_retry_frames = 0;
  EXPECT_THROW(bad.Check(), std::invalid_argument);
}

TEST(FeatureTracker, IgnoreMaskIsRespected) {
  const cv::Mat a = Texture(640, 360, 3);
  cv::Mat ignore = cv::Mat::zeros(360, 640, CV_8U);
  ignore(cv::Rect(0, 270, 640, 90)).setTo(255);  // a "hood"
  FeatureTracker tracker(FeatureTrackerOptions(), ignore);
  tracker.Track(a);
  const auto v = tracker.Track(Shift(a, 0.0, 3.0));
  ASSERT_FALSE(v.empty());
  for (const auto& f : v) {
    EXPECT_LT(f.p0.y(), 270.0);
    EXPECT_LT(f.p1.y(), 270.0);
  }
}

TEST(FeatureTracker, ForwardBackwardRejectsUntrackable) {
  // The second frame is unrelated texture: nearly every track must be dropped.
  FeatureTracker tracker{FeatureTrackerOptions()};
  tracker.Track(Texture(640, 360, 4));
  const auto v = tracker.Track(Texture(640, 360, 5));
  EXPECT_LT(v.size(), 30u);
}

// The backward pass at level 0 alone (paper mode's, inside a Pipeline, there within 0.5 px): a
// consistent track comes back without a search, so on a known shift the same tracks pass with the
// same vectors as through the whole pyramid, and unrelated frames are still rejected. Within
// 0.5 px a few more of them fail (LK's error on this texture), none is added.
TEST(FeatureTracker, BackwardCheckAtLevelZeroKeepsConsistentTracks) {
  const cv::Mat a = Texture(640, 360, 12);
  FeatureTrackerOptions level0_options, tight_options;
  level0_options.backward_lk_levels = 0;
  tight_options.backward_lk_levels = 0;
  tight_options.max_forward_backward_px = 0.5;
  FeatureTracker pyramid{FeatureTrackerOptions()}, level0(level0_options), tight(tight_options);
  pyramid.Track(a);
  level0.Track(a);
  tight.Track(a);
  for (int f = 1; f <= 3; ++f) {
    const cv::Mat shifted = Shift(a, 2.0 * f, -1.0 * f);
    const std::vector<FlowVector> expected = pyramid.Track(shifted);
    const std::vector<FlowVector>& got = level0.Track(shifted);
    ASSERT_GT(expected.size(), 1000u);
    ASSERT_EQ(got.size(), expected.size()) << "frame " << f;
    for (size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].track_id, expected[i].track_id);
      EXPECT_EQ(got[i].p1, expected[i].p1);
    }
    if (f == 1) {  // later frames' new tracks differ with the tracks lost here
      std::map<std::int64_t, Eigen::Vector2d> by_id;
      for (const FlowVector& v : expected) by_id[v.track_id] = v.p1;
      const std::vector<FlowVector>& kept = tight.Track(shifted);
      EXPECT_GE(kept.size(), expected.size() * 99 / 100);
      for (const FlowVector& v : kept) {
        ASSERT_EQ(by_id.count(v.track_id), 1u) << v.track_id;
        EXPECT_EQ(v.p1, by_id[v.track_id]);
      }
    }
  }
  FeatureTracker unrelated(tight_options);
  unrelated.Track(Texture(640, 360, 4));
  EXPECT_LT(unrelated.Track(Texture(640, 360, 5)).size(), 30u);

  FeatureTrackerOptions o;
  for (const int levels : {-1, 0, 1, o.lk_levels}) {
    o.backward_lk_levels = levels;
    EXPECT_NO_THROW(o.Check()) << levels;
  }
  for (const int levels : {-2, o.lk_levels + 1}) {
    o.backward_lk_levels = levels;
    EXPECT_THROW(o.Check(), std::invalid_argument) << levels;
  }
  o = FeatureTrackerOptions();
  o.max_forward_backward_px = -0.5;
  EXPECT_THROW(o.Check(), std::invalid_argument);
}

TEST(FeatureTracker, PriorityRegionIsFilledDenselyOnce) {
  const cv::Mat a = Texture(640, 360, 6);
  const cv::Rect box(300, 150, 60, 50);
  auto inside = [&](const std::vector<FlowVector>& v, std::vector<Eigen::Vector2d>* pts) {
    int n = 0;
    for (const FlowVector& f : v) {
      if (box.contains(cv::Point(static_cast<int>(f.p1.x()), static_cast<int>(f.p1.y())))) {
        ++n;
        if (pts) pts->push_back(f.p1);
      }
    }
    return n;
  };
  FeatureTrackerOptions o;
  FeatureTracker plain(o), focused(o);
  plain.Track(a);
  focused.Track(a);
  const int before = inside(plain.Track(Shift(a, 1.0, 0.0)), nullptr);
  focused.Track(Shift(a, 1.0, 0.0));
  focused.SetPriorityRegions({PriorityRegion{box}});
  focused.Track(Shift(a, 2.0, 0.0));  // detects in the box
  std::vector<Eigen::Vector2d> pts;
  const int after = inside(focused.Track(Shift(a, 3.0, 0.0)), &pts);
  // The grid gives a 60x50 box about 19 features (1500 over 640x360, 10 px apart); the
  // priority pass tops it up to priority_max_features (a smooth texture has corners enough),
  // minus those the 1 px shifts carried out of the box.
  EXPECT_LE(before, 25);
  EXPECT_GE(after, o.priority_max_features - 8);
  EXPECT_LE(after, o.priority_max_features + 2);
  for (size_t i = 0; i < pts.size(); ++i) {
    for (size_t j = i + 1; j < pts.size(); ++j) {
      EXPECT_GE((pts[i] - pts[j]).norm(), o.priority_min_distance_px - 0.5);
    }
  }
  // Regions are one-shot: without a new call nothing more is added (but the grid's own top-up).
  const int later = inside(focused.Track(Shift(a, 3.0, 0.0)), nullptr);
  EXPECT_LE(later, after + 3);
  // A region larger than priority_max_area_fraction of the image is ignored.
  FeatureTracker huge(o);
  huge.Track(a);
  huge.SetPriorityRegions({PriorityRegion{cv::Rect(0, 0, 640, 360)}});
  huge.Track(Shift(a, 1.0, 0.0));
  EXPECT_LE(huge.num_live_tracks(), o.max_features + 50);
}

// A new feature in a priority region starts LK from the region's velocity: an object that
// moves 14 px per frame over a background that moves 0 is tracked from its first frame on,
// where a start at the background's velocity (zero) would have to find 14 px alone.
TEST(FeatureTracker, PriorityRegionVelocitySeedsNewFeatures) {
  const cv::Mat bg = Texture(640, 360, 7);
  const cv::Mat obj = Texture(80, 80, 8);
  auto frame = [&](int x) {
    cv::Mat f = bg.clone();
    obj.copyTo(f(cv::Rect(x, 140, 80, 80)));
    return f;
  };
  FeatureTrackerOptions o;
  o.max_features = 150;  // about one grid feature per cell: the object's come from the region
  o.lk_levels = 0;       // no pyramid: LK alone converges only within about its window's reach
  o.lk_window_px = 9;
  for (const bool seed : {false, true}) {
    FeatureTracker tracker(o);
    tracker.Track(frame(100));
    PriorityRegion region{cv::Rect(100, 140, 80, 80)};
    region.has_velocity = seed;
    region.velocity = {14.0f, 0.0f};
    tracker.SetPriorityRegions({region});
    tracker.Track(frame(100));  // detects in the object (no motion in this pair)
    int on_object = 0, right = 0;
    for (const FlowVector& f : tracker.Track(frame(114))) {
      if (f.p0.x() < 110 || f.p0.x() > 170 || f.p0.y() < 150 || f.p0.y() > 210) continue;
      ++on_object;
      right += std::abs(f.p1.x() - f.p0.x() - 14.0) < 0.2;
    }
    if (seed) {
      EXPECT_GE(right, 20) << "of " << on_object;
    } else {
      EXPECT_LE(right, 10) << "of " << on_object;
    }
  }
}

// Priority regions are given in input pixels also when tracking runs on a smaller image.
TEST(FeatureTracker, PriorityRegionsAreInInputPixelsWhenDownscaled) {
  const cv::Mat a = Texture(1280, 720, 10);
  FeatureTrackerOptions o;
  o.max_tracking_pixels = 640 * 360;  // tracked at half size
  const cv::Rect box(800, 400, 120, 100);
  FeatureTracker tracker(o);
  tracker.Track(a);
  tracker.SetPriorityRegions({PriorityRegion{box}});
  tracker.Track(a);
  int inside = 0;
  for (const FlowVector& f : tracker.Track(a)) {
    inside += box.contains(cv::Point(static_cast<int>(f.p1.x()), static_cast<int>(f.p1.y())));
  }
  // 40 features in the box (its 60x50 tracked pixels hold ~19 grid features at 10 px).
  EXPECT_GE(inside, o.priority_max_features - 2);
  EXPECT_LE(inside, o.priority_max_features + 2);
}

// Left half: a vertical step edge (x = 160) with a faint texture; right half: texture.
cv::Mat EdgeAndTexture() {
  cv::Mat a = Texture(640, 360, 9);
  cv::Mat faint;
  a(cv::Rect(0, 0, 320, 360)).convertTo(faint, CV_8U, 0.04);
  cv::Mat left = a(cv::Rect(0, 0, 320, 360));
  left.setTo(40);
  left(cv::Rect(160, 0, 160, 360)).setTo(200);
  cv::GaussianBlur(left, left, cv::Size(0, 0), 1.5);
  left += faint;
  return a;
}

// An edge-like window is dropped when min_corner_ratio asks for it; corners stay.
TEST(FeatureTracker, MinCornerRatioDropsEdgeTracks) {
  const cv::Mat a = EdgeAndTexture();
  FeatureTrackerOptions o;
  o.min_eigenvalue = 0.0;  // let the detector pick points on the edge
  o.quality_level = 1e-4;
  auto count_edge = [&](double ratio) {
    FeatureTrackerOptions oo = o;
    oo.min_corner_ratio = ratio;
    FeatureTracker tracker(oo);
    tracker.Track(a);
    int edge = 0, texture = 0;
    for (const FlowVector& f : tracker.Track(Shift(a, 0.0, 2.0))) {
      if (std::abs(f.p1.x() - 160.0) <= 3.0) ++edge;
      if (f.p1.x() > 340) ++texture;
    }
    return std::make_pair(edge, texture);
  };
  const auto [edge_off, texture_off] = count_edge(0.0);
  const auto [edge_on, texture_on] = count_edge(0.05);
  EXPECT_GT(edge_off, 5);
  EXPECT_EQ(edge_on, 0);
  EXPECT_GT(texture_on, 0.95 * texture_off);
}

// Every vector carries its window's aperture: elongated along a straight edge (the vertical
// step edge: large along y, about 1 across it), close to the identity on texture; symmetric,
// eigenvalues >= 1.
TEST(FeatureTracker, ApertureIsElongatedAlongAnEdgeAndRoundOnTexture) {
  const cv::Mat a = EdgeAndTexture();
  FeatureTrackerOptions o;
  o.min_eigenvalue = 0.0;
  o.quality_level = 1e-4;
  FeatureTracker tracker(o);
  tracker.Track(a);
  int edge = 0, texture = 0;
  for (const FlowVector& f : tracker.Track(Shift(a, 0.0, 2.0))) {
    const Eigen::Matrix2d& m = f.aperture;
    ASSERT_TRUE(m.allFinite());
    EXPECT_EQ(m(0, 1), m(1, 0));
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(m);
    EXPECT_GE(eig.eigenvalues()(0), 1.0 - 1e-9);
    if (std::abs(f.p1.x() - 160.0) <= 3.0 && f.p1.y() > 20 && f.p1.y() < 340) {
      ++edge;
      // Along the edge (y) at least 20 times the corner's variance, across it about 1.
      EXPECT_GT(m(1, 1), 20.0) << f.p1.transpose();
      EXPECT_LT(m(0, 0), 1.5) << f.p1.transpose();
    } else if (f.p1.x() > 340) {
      ++texture;
      EXPECT_LT(eig.eigenvalues()(1), 10.0) << f.p1.transpose();
    }
  }
  EXPECT_GT(edge, 5);
  EXPECT_GT(texture, 50);
}

// MaskedMaximum is cv::minMaxLoc's maximum: negative, zero and positive values, ties, masks
// that keep nothing, one pixel or a scattered part, regions of a larger image (row strides).
TEST(MaskedMaximum, EqualsMinMaxLoc) {
  cv::RNG rng(7);
  int compared = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int rows = rng.uniform(1, 40), cols = rng.uniform(1, 90);
    cv::Mat big(rows + 4, cols + 7, CV_32F);
    const int kind = trial % 4;
    for (int y = 0; y < big.rows; ++y) {
      for (int x = 0; x < big.cols; ++x) {
        float v = static_cast<float>(rng.gaussian(1.0)) * std::pow(10.0f, rng.uniform(-6, 4));
        if (kind == 1) v = -std::abs(v);                            // all negative
        if (kind == 2) v = static_cast<float>(rng.uniform(-2, 3));  // ties, zeros
        if (kind == 3 && rng.uniform(0, 4) == 0) v = 0.0f;          // many zeros
        big.at<float>(y, x) = v;
      }
    }
    const cv::Mat eig = big(cv::Rect(3, 2, cols, rows));
    cv::Mat mask_big(big.size(), CV_8U);
    rng.fill(mask_big, cv::RNG::UNIFORM, 0, 2);
    mask_big *= 255;
    cv::Mat none = cv::Mat::zeros(rows, cols, CV_8U);
    cv::Mat one = none.clone();
    one.at<unsigned char>(rng.uniform(0, rows), rng.uniform(0, cols)) = 7;
    for (const cv::Mat& m : {cv::Mat(), cv::Mat(mask_big(cv::Rect(3, 2, cols, rows))), none, one}) {
      double expected = 0.0;
      cv::minMaxLoc(eig, nullptr, &expected, nullptr, nullptr, m);
      ASSERT_EQ(MaskedMaximum(eig, m), expected) << "trial " << trial;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 1600);
}

// The selection on a precomputed eigenvalue image is goodFeaturesToTrack's, corner for corner
// and in the same order: on textures with ties (flat patches, clipped noise), with and without
// masks, with minimum distances below 1, fractional and integer, and with corner limits.
TEST(SelectGoodFeatures, EqualsGoodFeaturesToTrack) {
  GoodFeaturesScratch scratch;
  int compared = 0;
  for (unsigned seed : {11u, 12u, 13u}) {
    cv::Mat image = Texture(173, 131, seed);
    // Flat and saturated patches: many equal eigenvalues (zeros and exact ties).
    image(cv::Rect(10, 10, 40, 30)).setTo(0);
    image(cv::Rect(100, 60, 30, 50)).setTo(255);
    cv::Mat checker(20, 20, CV_8U);
    for (int y = 0; y < 20; ++y) {
      for (int x = 0; x < 20; ++x) checker.at<unsigned char>(y, x) = ((x / 4 + y / 4) % 2) * 200;
    }
    checker.copyTo(image(cv::Rect(60, 90, 20, 20)));
    cv::Mat mask(image.size(), CV_8U, cv::Scalar(255));
    cv::RNG rng(seed);
    for (int i = 0; i < 15; ++i) {
      cv::circle(mask, cv::Point(rng.uniform(0, image.cols), rng.uniform(0, image.rows)),
                 rng.uniform(3, 15), 0, -1);
    }
    for (int block : {3, 5}) {
      cv::Mat eig;
      cv::cornerMinEigenVal(image, eig, block, 3);
      for (const cv::Mat& m : {cv::Mat(), mask}) {
        for (double quality : {0.01, 0.2}) {
          for (double distance : {0.0, 0.5, 1.0, 4.4, 6.6, 10.0}) {
            for (int max_corners : {0, 7, 60, 5000}) {
              std::vector<cv::Point2f> expected, got;
              cv::goodFeaturesToTrack(image, expected, max_corners, quality, distance, m, block);
              SelectGoodFeatures(eig, m, max_corners, quality, distance, &scratch, &got);
              ASSERT_EQ(got.size(), expected.size())
                  << "seed " << seed << " block " << block << " quality " << quality << " distance "
                  << distance << " max " << max_corners;
              for (size_t i = 0; i < got.size(); ++i) {
                ASSERT_EQ(got[i], expected[i]) << i;
              }
              compared += static_cast<int>(got.size());
            }
          }
        }
      }
    }
  }
  EXPECT_GT(compared, 10000);
}

// Grid cells are topped up in parallel: the features, their order and ids do not depend on the
// number of OpenCV threads, for either detector, with an ignore mask and tracks dying off.
TEST(FeatureTracker, DetectionIndependentOfThreadCount) {
  const cv::Mat a = Texture(640, 360, 7);
  std::vector<cv::Mat> frames = {a, Shift(a, 1.5, 0.5), Texture(640, 360, 8), Shift(a, 3.0, 1.0)};
  cv::Mat ignore = cv::Mat::zeros(a.size(), CV_8U);
  ignore(cv::Rect(0, 300, 640, 60)).setTo(255);
  const int threads = cv::getNumThreads();
  for (auto detector :
       {FeatureTrackerOptions::Detector::kShiTomasi, FeatureTrackerOptions::Detector::kFast}) {
    std::vector<std::vector<FlowVector>> runs[2];
    for (int t = 0; t < 2; ++t) {
      cv::setNumThreads(t == 0 ? 1 : 4);
      FeatureTrackerOptions o;
      o.detector = detector;
      FeatureTracker tracker(o, ignore);
      for (const cv::Mat& f : frames) runs[t].push_back(tracker.Track(f));
    }
    cv::setNumThreads(threads);
    size_t total = 0;
    for (size_t i = 0; i < frames.size(); ++i) {
      ASSERT_EQ(runs[0][i].size(), runs[1][i].size()) << "frame " << i;
      for (size_t k = 0; k < runs[0][i].size(); ++k) {
        EXPECT_EQ(runs[0][i][k].track_id, runs[1][i][k].track_id);
        EXPECT_EQ(runs[0][i][k].p0, runs[1][i][k].p0);
        EXPECT_EQ(runs[0][i][k].p1, runs[1][i][k].p1);
      }
      total += runs[0][i].size();
    }
    EXPECT_GT(total, 300u);
  }
}

// Tracking a 1280x720 frame at 960x540 (max_tracking_pixels): vectors come back in the input's
// pixels, accurate to a fraction of an input pixel; an ignore mask in input pixels is respected
// (a tracked pixel that covers any ignored input pixel is ignored).
TEST(FeatureTracker, DownscaledTrackingReportsInputPixels) {
  const cv::Mat a = Texture(1280, 720, 9);
  cv::Mat ignore = cv::Mat::zeros(a.size(), CV_8U);
  ignore(cv::Rect(0, 541, 1280, 179)).setTo(255);
  FeatureTrackerOptions o;
  o.max_tracking_pixels = 960 * 540;
  FeatureTracker tracker(o, ignore);
  EXPECT_TRUE(tracker.Track(a).empty());
  const std::vector<FlowVector> v = tracker.Track(Shift(a, 4.6, -2.8));
  ASSERT_GT(v.size(), 300u);
  int near = 0;
  double max_x = 0.0;
  for (const FlowVector& f : v) {
    near += ((f.p1 - f.p0) - Eigen::Vector2d(4.6, -2.8)).norm() < 0.2;
    EXPECT_LT(f.p0.y(), 541.0);
    EXPECT_LT(f.p1.y(), 541.0);
    max_x = std::max(max_x, f.p1.x());
  }
  EXPECT_GT(near, 0.95 * v.size());
  EXPECT_GT(max_x, 1000.0);  // coordinates span the input, not the 960 px tracked image
  // At or below the limit: tracked at the input size, exactly as without the option.
  FeatureTrackerOptions native;
  native.max_tracking_pixels = 1280 * 720;
  FeatureTracker same(native), plain{FeatureTrackerOptions()};
  same.Track(a);
  plain.Track(a);
  const std::vector<FlowVector> vs = same.Track(Shift(a, 1.0, 0.5));
  const std::vector<FlowVector> vp = plain.Track(Shift(a, 1.0, 0.5));
  ASSERT_EQ(vs.size(), vp.size());
  for (size_t i = 0; i < vs.size(); ++i) EXPECT_EQ(vs[i].p1, vp[i].p1);
  FeatureTrackerOptions bad;
  bad.max_tracking_pixels = -1;
  EXPECT_THROW(bad.Check(), std::invalid_argument);
}

TEST(FeatureTracker, SizeChangeRestarts) {
  FeatureTracker tracker{FeatureTrackerOptions()};
  tracker.Track(Texture(640, 360, 6));
  EXPECT_TRUE(tracker.Track(Texture(320, 180, 6)).empty());
}

bool SameVectors(const std::vector<FlowVector>& a, const std::vector<FlowVector>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].track_id != b[i].track_id || a[i].p0 != b[i].p0 || a[i].p1 != b[i].p1 ||
        a[i].aperture != b[i].aperture) {
      return false;
    }
  }
  return true;
}

// The two halves are Track: a begun frame changes nothing until it is finished (a discarded
// one, even of another size, leaves the tracker as it was), options set in between apply to
// it, and FinishTrack without BeginTrack is a logic error.
TEST(FeatureTracker, BeginFinishIsTrackAndDiscardLeavesNoTrace) {
  const cv::Mat a = Texture(640, 360, 7);
  std::vector<cv::Mat> frames;
  for (int k = 0; k < 5; ++k) frames.push_back(Shift(a, 1.7 * k, -0.6 * k));
  const cv::Mat other = Texture(320, 180, 8);
  FeatureTrackerOptions o;
  o.min_corner_ratio = 0.0;
  FeatureTracker whole(o), halves(o);
  EXPECT_THROW(halves.FinishTrack(), std::logic_error);
  for (int k = 0; k < 5; ++k) {
    const std::vector<FlowVector> expected = whole.Track(frames[k]);
    if (k == 3) whole.set_min_corner_ratio(0.3);
    // Begun and dropped: a wrong frame, and a frame of another size.
    halves.BeginTrack(frames[(k + 2) % 5]);
    halves.DiscardTrack();
    halves.BeginTrack(other);
    halves.BeginTrack(frames[k]);  // begins anew, forgetting `other`
    if (k == 3) halves.set_min_corner_ratio(0.3);
    const std::vector<FlowVector> got = halves.FinishTrack();
    EXPECT_TRUE(SameVectors(expected, got)) << "frame " << k;
    EXPECT_EQ(whole.num_live_tracks(), halves.num_live_tracks()) << "frame " << k;
    if (k > 0) EXPECT_GT(got.size(), 200u) << "frame " << k;
    EXPECT_THROW(halves.FinishTrack(), std::logic_error);
  }
}

// FinishTrack in its two halves, EndTrack then Replenish, is FinishTrack; the next frame cannot
// begin before the ended one is replenished.
TEST(FeatureTracker, EndTrackThenReplenishIsFinishTrack) {
  const cv::Mat a = Texture(640, 360, 9);
  FeatureTrackerOptions o;
  FeatureTracker whole(o), halves(o);
  for (int k = 0; k < 5; ++k) {
    const cv::Mat frame = Shift(a, -1.3 * k, 0.8 * k);
    const std::vector<FlowVector> expected = whole.Track(frame);
    halves.BeginTrack(frame);
    const std::vector<FlowVector> got = halves.EndTrack();
    EXPECT_TRUE(SameVectors(expected, got)) << "frame " << k;
    EXPECT_THROW(halves.BeginTrack(frame), std::logic_error) << "frame " << k;
    halves.Replenish();
    halves.Replenish();  // nothing pending: does nothing
    EXPECT_EQ(whole.num_live_tracks(), halves.num_live_tracks()) << "frame " << k;
    EXPECT_GT(halves.num_live_tracks(), 200) << "frame " << k;
    EXPECT_GT(halves.last_timings().detect_ms, 0.0) << "frame " << k;
  }
}

// Reversing, the world contracts toward the focus of contraction: tracks converge on the cells
// around it while the cells they leave are topped up. Without a cap on a cell's tracks their
// number, and the cost of tracking them, grows frame after frame; with it (max_cell_factor) it
// stays within max_cell_factor x max_features, and the youngest are the ones dropped.
TEST(FeatureTracker, ConvergingFlowKeepsTheTrackCountBounded) {
  cv::Mat base(1440, 2560, CV_32F);
  cv::RNG rng(11);
  rng.fill(base, cv::RNG::UNIFORM, 0.0, 255.0);
  cv::GaussianBlur(base, base, cv::Size(0, 0), 4.0);
  cv::normalize(base, base, 0, 255, cv::NORM_MINMAX);
  base.convertTo(base, CV_8U);
  // Frame t: the base's centre seen at scale 0.98^t (a zoom out), 640 x 360; at t = 59 the
  // view spans 2128 x 1197 px of the base.
  auto frame = [&](int t) {
    const double s = std::pow(0.98, t);
    const cv::Mat m = (cv::Mat_<double>(2, 3) << s, 0, 320 - s * 1280, 0, s, 180 - s * 720);
    cv::Mat out;
    cv::warpAffine(base, out, m, cv::Size(640, 360), cv::INTER_LINEAR);
    return out;
  };
  FeatureTrackerOptions capped;
  capped.grid_cols = 8;
  capped.grid_rows = 4;
  capped.max_features = 320;  // a share of 10 per cell
  FeatureTrackerOptions uncapped = capped;
  uncapped.max_cell_factor = 0.0;
  FeatureTracker with_cap(capped), without_cap(uncapped);
  int most_capped = 0, most_uncapped = 0, first_ids = 0;
  std::vector<FlowVector> last, last_uncapped;
  for (int t = 0; t < 60; ++t) {
    const cv::Mat f = frame(t);
    last = with_cap.Track(f);
    last_uncapped = without_cap.Track(f);
    if (t == 0) first_ids = with_cap.num_live_tracks();  // ids 0 .. first_ids - 1
    most_capped = std::max(most_capped, with_cap.num_live_tracks());
    most_uncapped = std::max(most_uncapped, without_cap.num_live_tracks());
  }
  auto from_first_frame = [&](const std::vector<FlowVector>& v) {
    return std::count_if(v.begin(), v.end(),
                         [&](const FlowVector& x) { return x.track_id < first_ids; });
  };
  std::printf(
      "[ converging ] live tracks at most: capped %d, uncapped %d; tracks of frame 0 in the "
      "last frame: %d capped, %d uncapped\n",
      most_capped, most_uncapped, static_cast<int>(from_first_frame(last)),
      static_cast<int>(from_first_frame(last_uncapped)));
  // At most 2 x 10 per cell over 32 cells: the cap applies before the top-up, which fills a
  // cell to its share of 10 only. Measured: 439 capped, 864 uncapped (and still growing).
  EXPECT_LE(most_capped, 2 * 10 * 32);
  EXPECT_GT(most_uncapped, most_capped + 200);
  // The youngest go first: the cells around the centre hold the oldest tracks, and a quarter of
  // the last frame's tracks are still frame 0's (measured 109; 20 when the oldest go first).
  EXPECT_GT(from_first_frame(last), 0.2 * last.size());
  // The flow is still measured: a zoom about the centre, d = (0.98 - 1) (p - c).
  ASSERT_GT(last.size(), 200u);
  int right = 0;
  for (const FlowVector& v : last) {
    const Eigen::Vector2d expected = -0.02 * (v.p0 - Eigen::Vector2d(319.5, 179.5));
    right += ((v.p1 - v.p0) - expected).norm() < 0.2;
  }
  EXPECT_GT(right, 0.9 * last.size());
  FeatureTrackerOptions bad;
  bad.max_cell_factor = 0.5;
  EXPECT_THROW(bad.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace foeground
