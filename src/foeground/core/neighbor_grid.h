#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace foeground {

// Fixed-radius neighbour search over 2D points on a uniform grid of cells `radius` wide: each
// query looks at the 3x3 cells around its point, so finding every point's neighbours costs
// O(n + pairs) instead of the O(n^2) of comparing all pairs. Points are referenced by their
// index in the vector given to the constructor, which must outlive the grid. Nearest() finds
// the k points nearest any query position by searching rings of cells outward.
class NeighborGrid {
 public:
  // radius > 0, pixels (or any unit the points are in).
  NeighborGrid(const std::vector<Eigen::Vector2d>& points, double radius)
      : points_(points), radius_(radius), r2_(radius * radius) {
    for (const Eigen::Vector2d& p : points) {
      const Eigen::Vector2i c = Cell(p);
      min_cell_ = min_cell_.cwiseMin(c);
      max_cell_ = max_cell_.cwiseMax(c);
    }
    // The points sorted by cell (then index), and each occupied cell's range in that order:
    // three flat arrays instead of a hash map of vectors, which cost an allocation per occupied
    // cell (about 1,400 a frame over the classifier's grids on the shipped clip, heaptrack).
    std::vector<std::pair<std::uint64_t, std::uint32_t>> entries(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      entries[i] = {Key(Cell(points[i])), static_cast<std::uint32_t>(i)};
    }
    std::sort(entries.begin(), entries.end());
    order_.resize(entries.size());
    keys_.reserve(entries.size());
    starts_.reserve(entries.size() + 1);
    for (size_t k = 0; k < entries.size(); ++k) {
      order_[k] = entries[k].second;
      if (k == 0 || entries[k].first != entries[k - 1].first) {
        keys_.push_back(entries[k].first);
        starts_.push_back(static_cast<std::uint32_t>(k));
      }
    }
    starts_.push_back(static_cast<std::uint32_t>(entries.size()));
  }

  // Indices j != i with |p_j - p_i| <= radius, ascending, into *out (cleared first).
  void Neighbors(size_t i, std::vector<size_t>* out) const {
    out->clear();
    const Eigen::Vector2i c = Cell(points_[i]);
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const std::uint64_t key = Key({c.x() + dx, c.y() + dy});
        const auto it = std::lower_bound(keys_.begin(), keys_.end(), key);
        if (it == keys_.end() || *it != key) continue;
        const size_t cell = static_cast<size_t>(it - keys_.begin());
        for (std::uint32_t k = starts_[cell]; k < starts_[cell + 1]; ++k) {
          const size_t j = order_[k];
          if (j != i && (points_[j] - points_[i]).squaredNorm() <= r2_) out->push_back(j);
        }
      }
    }
    std::sort(out->begin(), out->end());
  }

  // The min(k, n) points nearest `q` (any position), nearest first, ties by index, into *out
  // (cleared first). Rings of cells around q's cell are searched outward until the k-th
  // nearest found so far is no farther than every unsearched cell, so a query costs
  // O((d / radius + 1)^2) cell lookups for a k-th neighbour at distance d.
  void Nearest(const Eigen::Vector2d& q, size_t k, std::vector<size_t>* out) const {
    out->clear();
    nearest_.clear();
    if (k == 0 || points_.empty()) return;
    const Eigen::Vector2i c = Cell(q);
    // Rings beyond this one hold no point.
    const int max_ring = std::max({c.x() - min_cell_.x(), max_cell_.x() - c.x(),
                                   c.y() - min_cell_.y(), max_cell_.y() - c.y(), 0});
    for (int ring = 0; ring <= max_ring; ++ring) {
      for (int dy = -ring; dy <= ring; ++dy) {
        const bool edge_row = dy == -ring || dy == ring;
        for (int dx = -ring; dx <= ring; dx += edge_row ? 1 : 2 * ring) {
          const std::uint64_t key = Key({c.x() + dx, c.y() + dy});
          const auto it = std::lower_bound(keys_.begin(), keys_.end(), key);
          if (it != keys_.end() && *it == key) {
            const size_t cell = static_cast<size_t>(it - keys_.begin());
            for (std::uint32_t m = starts_[cell]; m < starts_[cell + 1]; ++m) {
              const size_t j = order_[m];
              nearest_.emplace_back((points_[j] - q).squaredNorm(), j);
            }
          }
          if (ring == 0) break;
        }
      }
      if (nearest_.size() < k) continue;
      // Every point outside the searched block is at least this far from q.
      const double reach =
          std::min({q.x() - (c.x() - ring) * radius_, (c.x() + ring + 1) * radius_ - q.x(),
                    q.y() - (c.y() - ring) * radius_, (c.y() + ring + 1) * radius_ - q.y()});
      std::nth_element(nearest_.begin(), nearest_.begin() + (k - 1), nearest_.end());
      if (nearest_[k - 1].first <= reach * reach) break;
    }
    const size_t m = std::min(k, nearest_.size());
    std::partial_sort(nearest_.begin(), nearest_.begin() + m, nearest_.end());
    for (size_t i = 0; i < m; ++i) out->push_back(nearest_[i].second);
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
  std::vector<std::uint32_t> order_;   // point indices, grouped by cell
  std::vector<std::uint64_t> keys_;    // occupied cells' keys, ascending
  std::vector<std::uint32_t> starts_;  // cell k's points: order_[starts_[k], starts_[k + 1])
  // The occupied cells' bounding box (empty: min > max).
  Eigen::Vector2i min_cell_{Eigen::Vector2i::Constant(std::numeric_limits<int>::max())};
  Eigen::Vector2i max_cell_{Eigen::Vector2i::Constant(std::numeric_limits<int>::min())};
  // Nearest()'s candidates (squared distance, index), kept between calls (so one grid is not
  // to be queried from two threads at once).
  mutable std::vector<std::pair<double, size_t>> nearest_;
};

}  // namespace foeground
