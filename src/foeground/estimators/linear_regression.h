#pragma once

#include <Eigen/Core>

namespace foeground {

// Ordinary least squares y ~ [1, X] * b (multiple linear regression, the paper's eq. 7 when X
// holds pixel x and y). Solved by column-pivoting QR, not normal equations, because pixel
// coordinates (~1e3) squared would cost six digits of precision.
struct LinearRegressionResult {
  bool success = false;
  // b0 (intercept) followed by one slope per column of X.
  Eigen::VectorXd coefficients;
  // Root-mean-square residual, units of y.
  double rms_residual = 0.0;
  // Coefficient of determination R^2 (1 = perfect fit; can be <= 0 for a useless model).
  double r_squared = 0.0;
};

// X: n x k explanatory variables, y: n responses. Fails (success = false) when n <= k or the
// design matrix is rank deficient (e.g. all points on one line when k = 2).
LinearRegressionResult FitLinearRegression(const Eigen::MatrixXd& X, const Eigen::VectorXd& y);

}  // namespace foeground
