#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace foeground {

// Maximum flow / minimum s-t cut by Boykov and Kolmogorov's augmenting-path algorithm ("An
// experimental comparison of min-cut/max-flow algorithms for energy minimization in vision",
// PAMI 2004): two search trees, grown from the source and from the sink, that are kept across
// augmentations instead of rebuilt for every path. On the sparse, short-path graphs of image
// segmentation (a grid of pixels with terminal links) it is several times faster than
// push-relabel or Dinic, which is why GrabCut implementations use it.
//
// Capacities are integers (exact arithmetic: every augmentation saturates an arc exactly, and the
// algorithm terminates). Callers with real-valued costs scale and round them.
//
// The graph keeps its buffers across Reset(), so a caller that cuts one graph per frame does
// not allocate once the largest graph has been seen.
class MaxFlowGraph {
 public:
  using Capacity = int64_t;

  // Drops all nodes and arcs and makes `num_nodes` nodes (>= 0) without arcs or terminal links.
  // `expected_edges` (edges, not arcs) only reserves memory.
  void Reset(int num_nodes, int expected_edges = 0);

  int num_nodes() const { return static_cast<int>(nodes_.size()); }

  // Adds a link source -> node of capacity `source_cap` and node -> sink of `sink_cap` (>= 0
  // each; summed with earlier calls for the node). Only their difference reaches the search: the
  // common part is flow that any cut pays (it is added to the flow value at once).
  void AddTerminalWeights(int node, Capacity source_cap, Capacity sink_cap);

  // Adds the edge i -> j of capacity `cap` and j -> i of capacity `rev_cap` (>= 0 each, i != j).
  void AddEdge(int i, int j, Capacity cap, Capacity rev_cap);

  // Computes the maximum flow and returns its value. Call once after building the graph.
  Capacity Solve();

  // After Solve(): whether `node` is on the source side of the minimum cut whose source side is
  // smallest (the nodes reachable from the source in the residual graph). Nodes that neither
  // terminal reaches could go either way at equal cost; they are reported on the sink side.
  bool IsSourceSide(int node) const {
    return nodes_[node].parent != kNone && !nodes_[node].is_sink;
  }

 private:
  // Parent markers (a node's parent is otherwise the index of its arc towards its parent).
  static constexpr int kTerminal = -1;  // a tree root: linked to its terminal directly
  static constexpr int kOrphan = -2;    // lost its parent arc in an augmentation
  static constexpr int kNone = -3;      // in neither tree (free)

  struct Node {
    int first_arc = -1;    // head of the node's list of outgoing arcs
    int parent = kNone;    // arc towards the parent, or a marker above
    int up = -1;           // the parent node (the head of arc `parent`) when parent >= 0: the tree
                           // walks of Augment and ProcessOrphan follow it without reading the arc
    int next_active = -1;  // FIFO of active nodes
    bool active = false;   // in the FIFO
    bool is_sink = false;  // in the sink's tree (meaningful when parent != kNone)
    int ts = 0;            // time stamp of `dist` (orphan adoption heuristic)
    int dist = 0;          // distance to the terminal along parents, valid when ts is current
    Capacity tr_cap = 0;   // residual terminal capacity: > 0 from the source, < 0 to the sink
  };
  struct Arc {
    int head;        // node the arc points to
    int next;        // next arc out of the same node
    Capacity r_cap;  // residual capacity
  };
  // An arc's reverse is its index xor 1 (arcs are added in pairs).

  void SetActive(int i);
  int NextActive();
  void SetOrphan(int i);
  void Augment(int middle_arc);
  void ProcessOrphan(int i);

  std::vector<Node> nodes_;
  std::vector<Arc> arcs_;
  std::vector<int> orphans_;
  int queue_first_ = -1, queue_last_ = -1;
  int time_ = 0;
  Capacity flow_ = 0;
};

// Inline: called once per pixel and per pair of neighbours while a graph is built.
inline void MaxFlowGraph::AddTerminalWeights(int node, Capacity source_cap, Capacity sink_cap) {
  Node& n = nodes_[node];
  const Capacity s = std::max<Capacity>(n.tr_cap, 0) + source_cap;
  const Capacity t = std::max<Capacity>(-n.tr_cap, 0) + sink_cap;
  flow_ += std::min(s, t);
  n.tr_cap = s - t;
}

inline void MaxFlowGraph::AddEdge(int i, int j, Capacity cap, Capacity rev_cap) {
  const int a = static_cast<int>(arcs_.size());
  arcs_.push_back({j, nodes_[i].first_arc, cap});
  arcs_.push_back({i, nodes_[j].first_arc, rev_cap});
  nodes_[i].first_arc = a;
  nodes_[j].first_arc = a + 1;
}

}  // namespace foeground
