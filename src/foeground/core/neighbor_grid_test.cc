#include "foeground/core/neighbor_grid.h"

#include <algorithm>
#include <random>
#include <utility>
#include <vector>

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

// Nearest() returns what sorting all points by distance (ties by index) returns: for queries
// inside the points' extent, far outside it, on cell corners, and for k larger than n.
TEST(NeighborGrid, NearestEqualsBruteForce) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-100.0, 900.0);
  std::vector<Eigen::Vector2d> p;
  for (int i = 0; i < 400; ++i) p.emplace_back(u(rng), 0.5 * u(rng));
  p.emplace_back(60.0, 60.0);  // two points at the same distance from (90, 60)
  p.emplace_back(120.0, 60.0);
  const NeighborGrid grid(p, 30.0);
  std::vector<Eigen::Vector2d> queries{{90.0, 60.0}, {0.0, 0.0}, {-500.0, 2000.0}, {30.0, 30.0}};
  for (int i = 0; i < 200; ++i) queries.emplace_back(u(rng), 0.5 * u(rng));
  std::vector<size_t> got;
  std::vector<std::pair<double, size_t>> all;
  for (const size_t k : {size_t{1}, size_t{6}, size_t{25}, size_t{1000}}) {
    for (const Eigen::Vector2d& q : queries) {
      all.clear();
      for (size_t j = 0; j < p.size(); ++j) all.emplace_back((p[j] - q).squaredNorm(), j);
      std::sort(all.begin(), all.end());
      std::vector<size_t> want;
      for (size_t j = 0; j < std::min(k, all.size()); ++j) want.push_back(all[j].second);
      grid.Nearest(q, k, &got);
      EXPECT_EQ(got, want) << "k " << k << " query " << q.transpose();
    }
  }
}

TEST(NeighborGrid, EmptyAndSingle) {
  const std::vector<Eigen::Vector2d> none;
  const NeighborGrid empty(none, 10.0);
  const std::vector<Eigen::Vector2d> one{{5.0, 5.0}};
  const NeighborGrid single(one, 10.0);
  std::vector<size_t> out{7};
  single.Neighbors(0, &out);
  EXPECT_TRUE(out.empty());
  out = {7};
  empty.Nearest({1.0, 2.0}, 3, &out);
  EXPECT_TRUE(out.empty());
  single.Nearest({-50.0, 400.0}, 3, &out);
  EXPECT_EQ(out, std::vector<size_t>{0});
}

}  // namespace
}  // namespace foeground
