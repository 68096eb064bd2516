#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace foeground {

// Maximum flow / minimum s-t cut on a 4-connected grid of pixels with terminal links, by
// Boykov and Kolmogorov's augmenting-path algorithm ("An experimental comparison of
// min-cut/max-flow algorithms for energy minimization in vision", PAMI 2004): two search trees,
// grown from the source and from the sink, that are kept across augmentations instead of rebuilt
// for every path. On the short-path grids of image segmentation it is several times faster than
// push-relabel or Dinic, which is why GrabCut implementations use it. The colour cut of the dense
// masks (detect/mask_refine) is such a grid.
//
// The grid's arcs are implicit: a pixel's four residual capacities sit side by side, its
// neighbours are found by adding an offset, and the grid is padded with a one-pixel frame of
// nodes that no arc reaches, so no step checks the image border. Each node keeps its parent
// node besides the direction of its parent arc, so the tree walks (most of the time goes to
// them: the augmenting paths on DAVIS's cuts are ~25 nodes long) wait on one load a step. On
// the colour-cut grids of DAVIS's 40 frames and of synthetic `crossing` (docs/bench.md,
// "Session 39"), building and solving took 0.34 us a pixel with the general graph of arc lists
// this replaces (core/max_flow.h until session 39), 0.24 with its parent nodes and the one-arc
// paths below, and take 0.20 here.
//
// The minimum cut reported is the one whose source side is smallest (the pixels the source
// reaches in the residual graph), which any maximum flow gives: the search order does not change
// the result (tested against Edmonds-Karp).
//
// Capacities are integers (exact arithmetic: every augmentation saturates an arc exactly, and
// the algorithm terminates); callers with real-valued costs scale and round them. The buffers
// are kept across Reset(): a caller that cuts one grid per frame does not allocate once the
// largest grid has been seen.
class GridMaxFlow {
 public:
  using Capacity = int64_t;

  // Drops the last grid and makes a width x height one (>= 0 each) without links.
  void Reset(int width, int height);

  int width() const { return width_; }
  int height() const { return height_; }

  // Adds a link source -> pixel (x, y) of capacity `source_cap` and pixel -> sink of `sink_cap`
  // (>= 0 each; summed with earlier calls for the pixel). Only their difference reaches the
  // search: the common part is flow that any cut pays (it is added to the flow value at once).
  void AddTerminalWeights(int x, int y, Capacity source_cap, Capacity sink_cap);

  // Sets the links between (x, y) and its right-hand neighbour (x + 1 < width) / the one below
  // it (y + 1 < height): `cap` from (x, y) to it, `rev_cap` back (>= 0 each).
  void SetRightLink(int x, int y, Capacity cap, Capacity rev_cap);
  void SetDownLink(int x, int y, Capacity cap, Capacity rev_cap);

  // Computes the maximum flow and returns its value. Call once after building the grid.
  Capacity Solve();

  // After Solve(): whether (x, y) is on the source side of the minimum cut whose source side
  // is smallest (the pixels the source reaches in the residual graph).
  bool IsSourceSide(int x, int y) const {
    const Node& n = nodes_[Index(x, y)];
    return n.parent != kNone && !n.is_sink;
  }

 private:
  // Directions of a pixel's arcs (its index in the pixel's four): down, right, left, up, the
  // order in which the search visits them (that of the general graph's arc lists for a grid
  // built row by row; the cut does not depend on it, the work a little); the reverse of
  // direction d is 3 - d.
  static constexpr int kDown = 0, kRight = 1, kLeft = 2, kUp = 3;
  static constexpr int Reverse(int d) { return 3 - d; }
  // Parent markers (a node's parent is otherwise the direction of its arc towards its parent).
  static constexpr int8_t kTerminal = -1;  // a tree root: linked to its terminal directly
  static constexpr int8_t kOrphan = -2;    // lost its parent arc in an augmentation
  static constexpr int8_t kNone = -3;      // in neither tree (free), and every padding node

  struct Node {
    Capacity tr_cap = 0;    // residual terminal capacity: > 0 from the source, < 0 to the sink
    int next_active = -1;   // FIFO of active nodes
    int ts = 0;             // time stamp of `dist` (orphan adoption heuristic)
    int dist = 0;           // distance to the terminal along parents, valid when ts is current
    int up = -1;            // the parent node when parent >= 0 (the tree walks follow it)
    int8_t parent = kNone;  // direction of the arc towards the parent, or a marker above
    bool active = false;    // in the FIFO
    bool is_sink = false;   // in the sink's tree (meaningful when parent != kNone)
  };

  int Index(int x, int y) const { return (y + 1) * stride_ + x + 1; }
  // Residual capacity of the arc from node i in direction d.
  Capacity& Cap(int i, int d) { return caps_[4 * static_cast<size_t>(i) + d]; }
  int Neighbor(int i, int d) const { return i + offset_[d]; }

  void SetActive(int i);
  int NextActive();
  void SetOrphan(int i);
  void Augment(int from, int d);
  void ProcessOrphan(int i);

  int width_ = 0, height_ = 0, stride_ = 2;
  int offset_[4] = {2, 1, -1, -2};
  std::vector<Node> nodes_;     // the padded grid, row-major, (width + 2) x (height + 2)
  std::vector<Capacity> caps_;  // four per node: its arcs down, right, left, up
  std::vector<int> orphans_;
  std::vector<int> path_;  // Augment's tree paths
  int queue_first_ = -1, queue_last_ = -1;
  int time_ = 0;
  Capacity flow_ = 0;
};

// Inline: called once per pixel and per pair of neighbours while a grid is built.
inline void GridMaxFlow::AddTerminalWeights(int x, int y, Capacity source_cap, Capacity sink_cap) {
  Node& n = nodes_[Index(x, y)];
  const Capacity s = std::max<Capacity>(n.tr_cap, 0) + source_cap;
  const Capacity t = std::max<Capacity>(-n.tr_cap, 0) + sink_cap;
  flow_ += std::min(s, t);
  n.tr_cap = s - t;
}

inline void GridMaxFlow::SetRightLink(int x, int y, Capacity cap, Capacity rev_cap) {
  const int i = Index(x, y);
  Cap(i, kRight) = cap;
  Cap(i + 1, kLeft) = rev_cap;
}

inline void GridMaxFlow::SetDownLink(int x, int y, Capacity cap, Capacity rev_cap) {
  const int i = Index(x, y);
  Cap(i, kDown) = cap;
  Cap(i + stride_, kUp) = rev_cap;
}

}  // namespace foeground
