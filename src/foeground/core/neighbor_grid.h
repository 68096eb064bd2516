#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

namespace foeground {

// Fixed-radius neighbour search over 2D points on a uniform grid of cells `radius` wide: each
// query looks at the 3x3 cells around its point, so finding every point's neighbours costs
// O(n + pairs) instead of the O(n^2) of comparing all pairs. Points are referenced by their
// index in the vector given to the constructor, which must outlive the grid.
class NeighborGrid {
 public:
  // radius > 0, pixels (or any unit the points are in).
  NeighborGrid(const std::vector<Eigen::Vector2d>& points, double radius)
      : points_(points), radius_(radius), r2_(radius * radius) {
    cells_.reserve(points.size());
    for (size_t i = 0; i < points.size(); ++i) cells_[Key(Cell(points[i]))].push_back(i);
  }

  // Indices j != i with |p_j - p_i| <= radius, ascending, into *out (cleared first).
  void Neighbors(size_t i, std::vector<size_t>* out) const {
    out->clear();
    const Eigen::Vector2i c = Cell(points_[i]);
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const auto it = cells_.find(Key({c.x() + dx, c.y() + dy}));
        if (it == cells_.end()) continue;
        for (size_t j : it->second) {
          if (j != i && (points_[j] - points_[i]).squaredNorm() <= r2_) out->push_back(j);
        }
      }
    }
    std::sort(out->begin(), out->end());
  }

 private:
  Eigen::Vector2i Cell(const Eigen::Vector2d& p) const {
    return {static_cast<int>(std::floor(p.x() / radius_)),
            static_cast<int>(std::floor(p.y() / radius_))};
  }
  // Both coordinates' 32 bits side by side, in unsigned arithmetic (shifting a negative value
  // is undefined before C++20).
  static std::uint64_t Key(const Eigen::Vector2i& c) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(c.y())) << 32) |
           static_cast<std::uint32_t>(c.x());
  }

  const std::vector<Eigen::Vector2d>& points_;
  double radius_, r2_;
  std::unordered_map<std::uint64_t, std::vector<size_t>> cells_;
};

}  // namespace foeground
