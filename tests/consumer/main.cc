// Uses the installed library: FOE of exact radial flow, printed; exit 0 when it is right.
#include <cstdio>
#include <vector>

#include "foeground/estimators/foe_estimator.h"

int main() {
  std::vector<Eigen::Vector2d> p0, p1;
  const Eigen::Vector2d foe(600.0, 340.0);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector2d p(40.0 + 23.0 * i, 60.0 + (i * 37) % 600);
    p0.push_back(p);
    p1.push_back(p + 0.05 * (p - foe));
  }
  const foeground::FoeEstimate e = foeground::EstimateFoe(p0, p1, {});
  std::printf("foe %.3f %.3f\n", e.foe.x(), e.foe.y());
  return e.success && (e.foe - foe).norm() < 1e-6 ? 0 : 1;
}
