#include "foeground/estimators/linear_regression.h"

#include <random>

#include <gtest/gtest.h>

namespace foeground {
namespace {

TEST(LinearRegression, RecoversKnownCoefficientsExactly) {
  // y = 2.5 - 0.01 x + 0.03 y over pixel coordinates of a 1280x720 image.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(0, 1280), uy(0, 720);
  const int n = 500;
  Eigen::MatrixXd X(n, 2);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    X(i, 0) = ux(rng);
    X(i, 1) = uy(rng);
    y(i) = 2.5 - 0.01 * X(i, 0) + 0.03 * X(i, 1);
  }
  const LinearRegressionResult r = FitLinearRegression(X, y);
  ASSERT_TRUE(r.success);
  EXPECT_NEAR(r.coefficients(0), 2.5, 1e-9);
  EXPECT_NEAR(r.coefficients(1), -0.01, 1e-12);
  EXPECT_NEAR(r.coefficients(2), 0.03, 1e-12);
  EXPECT_NEAR(r.rms_residual, 0.0, 1e-9);
  EXPECT_NEAR(r.r_squared, 1.0, 1e-12);
}

TEST(LinearRegression, NoisyFitWithinStandardError) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(0, 1280), uy(0, 720);
  std::normal_distribution<double> noise(0.0, 0.5);
  const int n = 2000;
  Eigen::MatrixXd X(n, 2);
  Eigen::VectorXd y(n);
  for (int i = 0; i < n; ++i) {
    X(i, 0) = ux(rng);
    X(i, 1) = uy(rng);
    y(i) = 1.0 + 0.002 * X(i, 0) + 0.01 * X(i, 1) + noise(rng);
  }
  const LinearRegressionResult r = FitLinearRegression(X, y);
  ASSERT_TRUE(r.success);
  // Standard error of a slope = sigma / (sqrt(n) * std(x)); std(x) = 1280 / sqrt(12) = 370,
  // so 0.5 / (44.7 * 370) = 3e-5 for b1 and 0.5 / (44.7 * 208) = 5.4e-5 for b2. 5 sigma bounds.
  EXPECT_NEAR(r.coefficients(1), 0.002, 1.5e-4);
  EXPECT_NEAR(r.coefficients(2), 0.01, 2.7e-4);
  EXPECT_NEAR(r.rms_residual, 0.5, 0.05);
}

TEST(LinearRegression, RankDeficientFails) {
  // All points on one image row: the y slope is not identifiable.
  Eigen::MatrixXd X(10, 2);
  Eigen::VectorXd y(10);
  for (int i = 0; i < 10; ++i) {
    X(i, 0) = i;
    X(i, 1) = 100.0;
    y(i) = i;
  }
  EXPECT_FALSE(FitLinearRegression(X, y).success);
  EXPECT_FALSE(FitLinearRegression(X.topRows(2), y.head(2)).success);
}

}  // namespace
}  // namespace foeground
