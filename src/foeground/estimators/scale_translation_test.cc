#include "foeground/estimators/scale_translation.h"

#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace foeground {
namespace {

// Points of an object 200 px across seen twice: b = s a + t exactly, then with noise.
struct Pairs {
  std::vector<Eigen::Vector2d> a, b;
};

Pairs MakePairs(int n, double s, const Eigen::Vector2d& t, double noise_px, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(300.0, 500.0);
  std::normal_distribution<double> g(0.0, noise_px);
  Pairs p;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d a(u(rng), u(rng));
    p.a.push_back(a);
    p.b.push_back(s * a + t + Eigen::Vector2d(g(rng), g(rng)));
  }
  return p;
}

// Every `every`-th pair's b moved 30-80 px right and up: gross mismatches, all off the same way.
void AddMismatches(int every, Pairs* p) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> off(30.0, 80.0);
  for (size_t i = 0; i < p->b.size(); i += every) p->b[i] += Eigen::Vector2d(off(rng), -off(rng));
}

TEST(ScaleTranslation, RecoversAnExactMotion) {
  const Pairs p = MakePairs(12, 1.08, {-31.0, 12.5}, 0.0, 1);
  const ScaleTranslationReport r = FitScaleTranslation(p.a, p.b);
  ASSERT_TRUE(r.success);
  EXPECT_NEAR(r.scale, 1.08, 1e-12);
  EXPECT_NEAR(r.translation.x(), -31.0, 1e-9);
  EXPECT_NEAR(r.translation.y(), 12.5, 1e-9);
  EXPECT_EQ(r.inliers.size(), 12u);
  EXPECT_NEAR(r.median_residual_px, 0.0, 1e-9);
}

// With noise sigma on both coordinates of 36 points spread over about 200 / sqrt(12) = 58 px
// (standard deviation of a uniform spread per axis), the scale's standard error is about
// sigma / (58 sqrt(2 x 30)) = 0.0022 for sigma = 1 px: 5 standard errors are allowed. One pair in
// six is a gross mismatch (30-80 px off), which the median-based trim removes.
TEST(ScaleTranslation, TrimsGrossMismatches) {
  Pairs p = MakePairs(36, 0.93, {20.0, -8.0}, 1.0, 2);
  AddMismatches(6, &p);
  const ScaleTranslationReport r = FitScaleTranslation(p.a, p.b);
  ASSERT_TRUE(r.success);
  EXPECT_NEAR(r.scale, 0.93, 5 * 0.0022);
  // The translation's error is the scale's times the centroid's distance (~560 px) plus the
  // centroid's own (1 px / sqrt(30)).
  EXPECT_NEAR(r.translation.x(), 20.0, 5 * 0.0022 * 560 + 1.0);
  EXPECT_NEAR(r.translation.y(), -8.0, 5 * 0.0022 * 560 + 1.0);
  for (size_t i : r.inliers) EXPECT_NE(i % 6, 0u) << "mismatch " << i << " kept";
  EXPECT_GE(r.inliers.size(), 28u);  // of the 30 good pairs
  // Without the trim the mismatches pull the fit away.
  ScaleTranslationOptions plain;
  plain.rounds = 1;
  const ScaleTranslationReport q = FitScaleTranslation(p.a, p.b, plain);
  EXPECT_GT(std::abs(q.translation.y() - r.translation.y()), 5.0);
}

// The first round is a plain least-squares fit, so the trim removes a minority of mismatches:
// a third of them, all off the same way, pull the first fit far enough that the trim keeps
// them (a limit of this estimator, which fits one object's tracks, not a RANSAC).
TEST(ScaleTranslation, ACoherentThirdOfMismatchesIsNotTrimmed) {
  Pairs p = MakePairs(36, 0.93, {20.0, -8.0}, 1.0, 2);
  AddMismatches(3, &p);
  const ScaleTranslationReport r = FitScaleTranslation(p.a, p.b);
  ASSERT_TRUE(r.success);
  EXPECT_GT(std::abs(r.scale - 0.93), 5 * 0.0022);
}

TEST(ScaleTranslation, CoincidentPointsGiveTheMeanDisplacement) {
  const std::vector<Eigen::Vector2d> a(4, Eigen::Vector2d(10, 20));
  const std::vector<Eigen::Vector2d> b = {{13, 21}, {14, 22}, {12, 20}, {13, 21}};
  const ScaleTranslationReport r = FitScaleTranslation(a, b);
  ASSERT_TRUE(r.success);
  EXPECT_EQ(r.scale, 1.0);
  EXPECT_NEAR(r.translation.x(), 3.0, 1e-12);
  EXPECT_NEAR(r.translation.y(), 1.0, 1e-12);
}

TEST(ScaleTranslation, TooFewPairsFailAndATrimThatLeavesTooFewIsNotTaken) {
  const Pairs two = MakePairs(2, 1.0, {1.0, 1.0}, 0.0, 3);
  EXPECT_FALSE(FitScaleTranslation(two.a, two.b).success);
  // Three pairs, one far off: the trim would leave two, fewer than min_points, so the fit to
  // all three stands and all three are reported.
  Pairs three = MakePairs(3, 1.0, {0.0, 0.0}, 0.0, 4);
  three.b[0] += Eigen::Vector2d(50.0, 0.0);
  const ScaleTranslationReport r = FitScaleTranslation(three.a, three.b);
  ASSERT_TRUE(r.success);
  EXPECT_EQ(r.inliers.size(), 3u);
}

TEST(ScaleTranslation, RejectsBadInput) {
  const std::vector<Eigen::Vector2d> a(3, Eigen::Vector2d::Zero()), b(4, Eigen::Vector2d::Zero());
  EXPECT_THROW(FitScaleTranslation(a, b), std::invalid_argument);
  for (int k = 0; k < 4; ++k) {
    ScaleTranslationOptions o;
    if (k == 0) o.min_points = 1;
    if (k == 1) o.rounds = 0;
    if (k == 2) o.trim_factor = 0.0;
    if (k == 3) o.trim_floor_px = -1.0;
    EXPECT_THROW(o.Check(), std::invalid_argument) << k;
  }
}

}  // namespace
}  // namespace foeground
