#include "foeground/estimators/linear_regression.h"

#include <Eigen/QR>

namespace foeground {

LinearRegressionResult FitLinearRegression(const Eigen::MatrixXd& X, const Eigen::VectorXd& y) {
  LinearRegressionResult result;
  const Eigen::Index n = X.rows();
  const Eigen::Index k = X.cols();
  if (n != y.size() || n <= k) return result;
  Eigen::MatrixXd design(n, k + 1);
  design.col(0).setOnes();
  design.rightCols(k) = X;
  // The rank threshold is relative to the largest pivot, so it does not depend on pixel units.
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(design);
  qr.setThreshold(1e-10);
  if (qr.rank() < k + 1) return result;
  result.coefficients = qr.solve(y);
  const Eigen::VectorXd residual = y - design * result.coefficients;
  result.rms_residual = std::sqrt(residual.squaredNorm() / static_cast<double>(n));
  const double ss_tot = (y.array() - y.mean()).square().sum();
  result.r_squared = ss_tot > 0.0 ? 1.0 - residual.squaredNorm() / ss_tot : 1.0;
  result.success = true;
  return result;
}

}  // namespace foeground
