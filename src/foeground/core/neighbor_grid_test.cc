#include "foeground/core/neighbor_grid.h"

#include <random>

#include <gtest/gtest.h>

namespace foeground {
namespace {

// The grid finds exactly the pairs a brute-force comparison finds, in ascending order, also
// for points on cell edges, at negative coordinates and at exactly the radius.
TEST(NeighborGrid, EqualsBruteForce) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-200.0, 1000.0);
  std::vector<Eigen::Vector2d> p;
  for (int i = 0; i < 600; ++i) p.emplace_back(u(rng), 0.3 * u(rng));
  p.emplace_back(40.0, 0.0);
  p.emplace_back(80.0, 0.0);   // exactly one radius from the one before
  p.emplace_back(-40.0, 0.0);  // and from (0, 0) below
  p.emplace_back(0.0, 0.0);
  const double r = 40.0;
  const NeighborGrid grid(p, r);
  std::vector<size_t> got, want;
  size_t pairs = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    want.clear();
    for (size_t j = 0; j < p.size(); ++j) {
      if (j != i && (p[j] - p[i]).squaredNorm() <= r * r) want.push_back(j);
    }
    grid.Neighbors(i, &got);
    EXPECT_EQ(got, want) << "point " << i;
    pairs += want.size();
  }
  EXPECT_GT(pairs, 600u);  // the data do have neighbours
}

TEST(NeighborGrid, EmptyAndSingle) {
  const std::vector<Eigen::Vector2d> none;
  const NeighborGrid empty(none, 10.0);
  const std::vector<Eigen::Vector2d> one{{5.0, 5.0}};
  const NeighborGrid single(one, 10.0);
  std::vector<size_t> out{7};
  single.Neighbors(0, &out);
  EXPECT_TRUE(out.empty());
}

}  // namespace
}  // namespace foeground
