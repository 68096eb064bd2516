#include "foeground/core/max_flow.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <queue>
#include <random>
#include <vector>

namespace foeground {
namespace {

using Capacity = MaxFlowGraph::Capacity;

// Edmonds-Karp on a dense capacity matrix with the source at n and the sink at n + 1: slow,
// short, and obviously right. `reachable`, if given, receives the nodes that the source reaches
// in the final residual graph: the source side of the minimum cut whose source side is
// smallest, which is the same for every maximum flow.
Capacity ReferenceMaxFlow(std::vector<std::vector<Capacity>> cap, int s, int t,
                          std::vector<bool>* reachable = nullptr) {
  const int n = static_cast<int>(cap.size());
  Capacity flow = 0;
  while (true) {
    std::vector<int> prev(n, -1);
    prev[s] = s;
    std::queue<int> q;
    q.push(s);
    while (!q.empty() && prev[t] < 0) {
      const int u = q.front();
      q.pop();
      for (int v = 0; v < n; ++v) {
        if (prev[v] < 0 && cap[u][v] > 0) {
          prev[v] = u;
          q.push(v);
        }
      }
    }
    if (prev[t] < 0) {
      if (reachable) {
        reachable->assign(n, false);
        for (int v = 0; v < n; ++v) (*reachable)[v] = prev[v] >= 0;
      }
      return flow;
    }
    Capacity b = std::numeric_limits<Capacity>::max();
    for (int v = t; v != s; v = prev[v]) b = std::min(b, cap[prev[v]][v]);
    for (int v = t; v != s; v = prev[v]) {
      cap[prev[v]][v] -= b;
      cap[v][prev[v]] += b;
    }
    flow += b;
  }
}

struct RandomGraph {
  int n = 0;
  std::vector<std::vector<Capacity>> cap;  // (n + 2) x (n + 2), source n, sink n + 1
};

// Builds the same random graph into `g` and a dense matrix; with several calls per node and
// parallel edges, to exercise the accumulation.
RandomGraph MakeRandomGraph(std::mt19937* rng, MaxFlowGraph* g) {
  std::uniform_int_distribution<int> size(1, 12), cap(0, 9), coin(0, 2);
  RandomGraph r;
  r.n = size(*rng);
  const int s = r.n, t = r.n + 1;
  r.cap.assign(r.n + 2, std::vector<Capacity>(r.n + 2, 0));
  g->Reset(r.n);
  for (int i = 0; i < r.n; ++i) {
    for (int k = 0; k < 2; ++k) {
      const Capacity cs = coin(*rng) ? cap(*rng) : 0, ct = coin(*rng) ? cap(*rng) : 0;
      g->AddTerminalWeights(i, cs, ct);
      r.cap[s][i] += cs;
      r.cap[i][t] += ct;
    }
  }
  std::uniform_int_distribution<int> node(0, std::max(0, r.n - 1));
  const int edges = r.n * 3;
  for (int e = 0; e < edges && r.n > 1; ++e) {
    const int i = node(*rng), j = node(*rng);
    if (i == j) continue;
    const Capacity c = cap(*rng), rc = coin(*rng) ? cap(*rng) : 0;
    g->AddEdge(i, j, c, rc);
    r.cap[i][j] += c;
    r.cap[j][i] += rc;
  }
  return r;
}

TEST(MaxFlowGraph, MatchesEdmondsKarpOnRandomGraphsAndItsCutHasTheFlowsCapacity) {
  std::mt19937 rng(7);
  MaxFlowGraph g;
  for (int trial = 0; trial < 3000; ++trial) {
    const RandomGraph r = MakeRandomGraph(&rng, &g);
    const Capacity flow = g.Solve();
    const int s = r.n, t = r.n + 1;
    std::vector<bool> reachable;
    ASSERT_EQ(flow, ReferenceMaxFlow(r.cap, s, t, &reachable)) << "trial " << trial;
    // Exactly the nodes the source reaches in the residual graph: the smallest source side,
    // whatever paths the flow took (the mask does not depend on how it was found).
    for (int v = 0; v < r.n; ++v) ASSERT_EQ(g.IsSourceSide(v), reachable[v]) << trial << " " << v;
    // The reported partition is a cut of exactly that capacity (a minimum cut).
    auto source_side = [&](int v) { return v == s || (v != t && g.IsSourceSide(v)); };
    Capacity cut = 0;
    for (int u = 0; u < r.n + 2; ++u) {
      for (int v = 0; v < r.n + 2; ++v) {
        if (source_side(u) && !source_side(v)) cut += r.cap[u][v];
      }
    }
    ASSERT_EQ(cut, flow) << "trial " << trial;
  }
}

TEST(MaxFlowGraph, MatchesEdmondsKarpOnSegmentationGrids) {
  // The colour cut's graphs (detect/mask_refine): a 4-connected grid, symmetric links, and a
  // terminal link per pixel towards the source or the sink; strong links make long paths.
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> side(2, 9), terminal(-60, 60), link(0, 100);
  MaxFlowGraph g;
  for (int trial = 0; trial < 300; ++trial) {
    const int w = side(rng), h = side(rng), n = w * h, s = n, t = n + 1;
    std::vector<std::vector<Capacity>> cap(n + 2, std::vector<Capacity>(n + 2, 0));
    g.Reset(n, 2 * n);
    for (int i = 0; i < n; ++i) {
      const Capacity c = terminal(rng);
      g.AddTerminalWeights(i, std::max<Capacity>(c, 0), std::max<Capacity>(-c, 0));
      (c > 0 ? cap[s][i] : cap[i][t]) = std::abs(c);
      const int x = i % w, y = i / w;
      for (const int j : {x + 1 < w ? i + 1 : -1, y + 1 < h ? i + w : -1}) {
        if (j < 0) continue;
        const Capacity l = link(rng);
        g.AddEdge(i, j, l, l);
        cap[i][j] = cap[j][i] = l;
      }
    }
    std::vector<bool> reachable;
    ASSERT_EQ(g.Solve(), ReferenceMaxFlow(cap, s, t, &reachable)) << "trial " << trial;
    for (int v = 0; v < n; ++v) ASSERT_EQ(g.IsSourceSide(v), reachable[v]) << trial << " " << v;
  }
}

TEST(MaxFlowGraph, TerminalLinksOfOneNodeCountTheirCommonPartAsFlow) {
  MaxFlowGraph g;
  g.Reset(1);
  g.AddTerminalWeights(0, 5, 0);
  g.AddTerminalWeights(0, 0, 3);
  EXPECT_EQ(g.Solve(), 3);
  EXPECT_TRUE(g.IsSourceSide(0));  // 2 left from the source: cutting it would cost 2
}

TEST(MaxFlowGraph, SegmentsAChainAtItsWeakestLink) {
  // source -> 0 - 1 - 2 - 3 - 4 -> sink, the 2-3 link the weakest: nodes 0..2 on the source side.
  MaxFlowGraph g;
  g.Reset(5);
  g.AddTerminalWeights(0, 100, 0);
  g.AddTerminalWeights(4, 0, 100);
  const Capacity links[4] = {9, 7, 2, 8};
  for (int i = 0; i < 4; ++i) g.AddEdge(i, i + 1, links[i], links[i]);
  EXPECT_EQ(g.Solve(), 2);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(g.IsSourceSide(i), i <= 2) << i;
}

TEST(MaxFlowGraph, ResetReusesTheGraphForADifferentProblem) {
  MaxFlowGraph g;
  g.Reset(2);
  g.AddTerminalWeights(0, 4, 0);
  g.AddTerminalWeights(1, 0, 4);
  g.AddEdge(0, 1, 3, 0);
  EXPECT_EQ(g.Solve(), 3);
  g.Reset(2);
  g.AddTerminalWeights(0, 0, 4);
  g.AddTerminalWeights(1, 4, 0);
  g.AddEdge(0, 1, 3, 0);  // points the wrong way now: nothing flows
  EXPECT_EQ(g.Solve(), 0);
  EXPECT_FALSE(g.IsSourceSide(0));
  EXPECT_TRUE(g.IsSourceSide(1));
}

TEST(MaxFlowGraph, EmptyGraphHasNoFlow) {
  MaxFlowGraph g;
  g.Reset(0);
  EXPECT_EQ(g.Solve(), 0);
  EXPECT_THROW(g.Reset(-1), std::invalid_argument);
}

}  // namespace
}  // namespace foeground
