#include "foeground/estimators/foe_estimator.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace foeground {
namespace {

struct Flow {
  std::vector<Eigen::Vector2d> p0, p1;
  std::vector<bool> is_outlier;
};

// Radial flow d = k (p - foe) (pure forward translation), endpoint noise sigma on both ends,
// and a fraction of vectors replaced by random directions of similar length.
Flow RadialFlow(const Eigen::Vector2d& foe, int n, double k, double sigma, double outlier_fraction,
                unsigned seed, double sign = 1.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(0, 1280), uy(0, 720), angle(0, 2 * M_PI);
  std::normal_distribution<double> noise(0.0, sigma);
  std::bernoulli_distribution outlier(outlier_fraction);
  Flow f;
  while (static_cast<int>(f.p0.size()) < n) {
    const Eigen::Vector2d p(ux(rng), uy(rng));
    if ((p - foe).norm() < 40.0) continue;  // no usable direction next to the FOE
    Eigen::Vector2d d = sign * k * (p - foe);
    const bool out = outlier(rng);
    if (out) {
      const double a = angle(rng);
      d = d.norm() * Eigen::Vector2d(std::cos(a), std::sin(a));
    }
    f.p0.push_back(p + Eigen::Vector2d(noise(rng), noise(rng)));
    f.p1.push_back(p + d + Eigen::Vector2d(noise(rng), noise(rng)));
    f.is_outlier.push_back(out);
  }
  return f;
}

// Standard deviation (largest axis) of the weighted least-squares FOE from the inlier lines: a
// line through a point at distance D from the FOE with flow k D and endpoint noise sigma misses
// the FOE by sigma sqrt(2) / k (independent of D). With weights w_i the estimate's covariance is
// the sandwich A^-1 B A^-1, A = sum w n n^T, B = sum w^2 s_l^2 n n^T.
double FoeSigma(const Flow& f, const FoeEstimate& e, double k, double sigma,
                FoeEstimatorOptions::Weighting weighting) {
  const double s_l = sigma * std::sqrt(2.0) / k;
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero(), B = Eigen::Matrix2d::Zero();
  for (size_t i = 0; i < f.p0.size(); ++i) {
    if (!e.inlier[i]) continue;
    const Eigen::Vector2d d = f.p1[i] - f.p0[i];
    const Eigen::Vector2d n = Eigen::Vector2d(-d.y(), d.x()).normalized();
    const double w = weighting == FoeEstimatorOptions::Weighting::kUnit ? 1.0 : d.squaredNorm();
    A += w * n * n.transpose();
    B += w * w * s_l * s_l * n * n.transpose();
  }
  const Eigen::Matrix2d Ai = A.inverse();
  const Eigen::Matrix2d cov = Ai * B * Ai;
  return std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvalues().maxCoeff());
}

TEST(FoeEstimator, ExactRadialFlow) {
  const Eigen::Vector2d foe(612.0, 341.0);
  const Flow f = RadialFlow(foe, 200, 0.05, 0.0, 0.0, 1);
  const FoeEstimate e = EstimateFoe(f.p0, f.p1, FoeEstimatorOptions());
  ASSERT_TRUE(e.success) << e.failure_reason;
  EXPECT_NEAR((e.foe - foe).norm(), 0.0, 1e-8);
  EXPECT_FALSE(e.contracting);
  // Paper: one round removes the 10% beyond the 90th percentile.
  EXPECT_NEAR(e.num_inliers, 180, 1);
}

TEST(FoeEstimator, NoisyFlowWithOutliers) {
  const Eigen::Vector2d foe(700.0, 330.0);
  const double k = 0.05, sigma = 0.3;
  for (double fraction : {0.1, 0.2, 0.3}) {
    for (unsigned seed = 1; seed <= 5; ++seed) {
      const Flow f = RadialFlow(foe, 600, k, sigma, fraction, seed);
      FoeEstimatorOptions options;
      // One paper round removes 10%; remove at least the outlier fraction plus one round.
      options.iterations = static_cast<int>(std::ceil(fraction / 0.1)) + 1;
      for (auto weighting : {FoeEstimatorOptions::Weighting::kFlowMagnitudeSquared,
                             FoeEstimatorOptions::Weighting::kUnit}) {
        options.weighting = weighting;
        const FoeEstimate e = EstimateFoe(f.p0, f.p1, options);
        ASSERT_TRUE(e.success) << e.failure_reason;
        const double s = FoeSigma(f, e, k, sigma, weighting);
        // 5 sigma of the largest axis bounds the radial error (P(r > 5 sigma) < 4e-6).
        EXPECT_LT((e.foe - foe).norm(), 5.0 * s)
            << "fraction " << fraction << " seed " << seed << " sigma " << s;
        int outliers_kept = 0;
        for (size_t i = 0; i < f.p0.size(); ++i) outliers_kept += e.inlier[i] && f.is_outlier[i];
        // Random-direction outliers that happen to point near the FOE are harmless; most go.
        EXPECT_LT(outliers_kept, 0.03 * f.p0.size());
      }
    }
  }
}

TEST(FoeEstimator, PaperSingleRoundTenPercentOutliers) {
  const Eigen::Vector2d foe(640.0, 360.0);
  const Flow f = RadialFlow(foe, 800, 0.05, 0.3, 0.1, 11);
  const FoeEstimate e = EstimateFoe(f.p0, f.p1, FoeEstimatorOptions());
  ASSERT_TRUE(e.success);
  // Some outliers survive a single round, so allow a bias beyond the noise-only bound.
  EXPECT_LT((e.foe - foe).norm(), 5.0);
}

TEST(FoeEstimator, LeaveOneOutEqualsBruteForce) {
  const Flow f = RadialFlow({500, 300}, 300, 0.04, 0.5, 0.2, 7);
  std::vector<Eigen::Vector2d> normals;
  std::vector<double> offsets, weights;
  std::vector<int> subset;
  for (size_t i = 0; i < f.p0.size(); ++i) {
    const Eigen::Vector2d d = (f.p1[i] - f.p0[i]).normalized();
    normals.emplace_back(-d.y(), d.x());
    offsets.push_back(normals.back().dot(f.p0[i]));
    weights.push_back((f.p1[i] - f.p0[i]).squaredNorm());
    subset.push_back(static_cast<int>(i));
  }
  for (const std::vector<double>& w : {std::vector<double>(), weights}) {
    const std::vector<double> fast = LeaveOneOutDistances(normals, offsets, w, subset, 1e-9);
    for (size_t j = 0; j < subset.size(); ++j) {
      FoeLineSystem s;
      for (size_t i = 0; i < subset.size(); ++i) {
        if (i != j) s.Add(normals[i], offsets[i], w.empty() ? 1.0 : w[i]);
      }
      Eigen::Vector2d h;
      ASSERT_TRUE(s.Solve(1e-9, &h));
      EXPECT_NEAR(fast[j], std::abs(normals[j].dot(h) - offsets[j]), 1e-9) << j;
    }
  }
}

TEST(FoeEstimator, ContractionIsRecognised) {
  const Eigen::Vector2d foe(640.0, 360.0);
  const Flow f = RadialFlow(foe, 300, 0.05, 0.2, 0.0, 3, -1.0);
  const FoeEstimate e = EstimateFoe(f.p0, f.p1, FoeEstimatorOptions());
  ASSERT_TRUE(e.success);
  EXPECT_TRUE(e.contracting);
  EXPECT_LT((e.foe - foe).norm(), 5.0 * FoeSigma(f, e, 0.05, 0.2, FoeEstimatorOptions().weighting));
}

TEST(FoeEstimator, DegenerateCasesReportReasonsNotNaN) {
  FoeEstimatorOptions options;
  // Too few vectors.
  {
    const Flow f = RadialFlow({640, 360}, 5, 0.05, 0.0, 0.0, 1);
    const FoeEstimate e = EstimateFoe(f.p0, f.p1, options);
    EXPECT_FALSE(e.success);
    EXPECT_NE(e.failure_reason.find("too few"), std::string::npos);
  }
  // Zero flow (a repeated frame).
  {
    std::vector<Eigen::Vector2d> p(100, Eigen::Vector2d(10, 10));
    for (int i = 0; i < 100; ++i) p[i] = Eigen::Vector2d(i * 10.0, i * 5.0);
    const FoeEstimate e = EstimateFoe(p, p, options);
    EXPECT_FALSE(e.success);
    EXPECT_NE(e.failure_reason.find("near-zero"), std::string::npos);
  }
  // Parallel flow (sideways translation / pure yaw): FOE at infinity.
  {
    std::vector<Eigen::Vector2d> p0, p1;
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> u(0, 700);
    for (int i = 0; i < 100; ++i) {
      p0.emplace_back(u(rng), u(rng));
      p1.push_back(p0.back() + Eigen::Vector2d(8.0, 0.0));
    }
    const FoeEstimate e = EstimateFoe(p0, p1, options);
    EXPECT_FALSE(e.success);
    EXPECT_FALSE(e.failure_reason.empty());
    EXPECT_TRUE(e.foe.allFinite());
  }
  // NaN input is skipped, not propagated.
  {
    Flow f = RadialFlow({640, 360}, 100, 0.05, 0.0, 0.0, 4);
    f.p1[3] = Eigen::Vector2d(NAN, 1.0);
    const FoeEstimate e = EstimateFoe(f.p0, f.p1, options);
    ASSERT_TRUE(e.success);
    EXPECT_FALSE(e.used[3]);
    EXPECT_TRUE(e.foe.allFinite());
  }
}

TEST(FoeEstimator, OptionsCheckNamesField) {
  FoeEstimatorOptions o;
  o.outlier_percentile = 10;
  try {
    o.Check();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("outlier_percentile"), std::string::npos);
  }
}

}  // namespace
}  // namespace foeground
