#include "foeground/core/grid_max_flow.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <queue>
#include <random>
#include <stdexcept>
#include <vector>

namespace foeground {
namespace {

using Capacity = GridMaxFlow::Capacity;

// Edmonds-Karp on a dense capacity matrix: slow, short, and obviously right. `reachable`, if
// given, receives the nodes that the source reaches in the final residual graph: the source side
// of the minimum cut whose source side is smallest, which is the same for every maximum flow.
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

// A random grid built into `g` and into a dense matrix (pixels row-major, the source at w h,
// the sink at w h + 1). `symmetric`: every link the same both ways (the colour cut's); else
// each direction drawn on its own, some zero. Terminal links come in two calls per pixel, both
// directions sometimes, to exercise the accumulation.
struct RandomGrid {
  int w = 0, h = 0;
  std::vector<std::vector<Capacity>> cap;
};

RandomGrid MakeRandomGrid(std::mt19937* rng, bool symmetric, GridMaxFlow* g) {
  std::uniform_int_distribution<int> side(1, 9), terminal(0, 60), link(0, 100), coin(0, 2);
  RandomGrid r;
  r.w = side(*rng);
  r.h = side(*rng);
  const int n = r.w * r.h, s = n, t = n + 1;
  r.cap.assign(n + 2, std::vector<Capacity>(n + 2, 0));
  g->Reset(r.w, r.h);
  for (int y = 0; y < r.h; ++y) {
    for (int x = 0; x < r.w; ++x) {
      const int i = y * r.w + x;
      for (int k = 0; k < 2; ++k) {
        const Capacity cs = coin(*rng) ? terminal(*rng) : 0;
        const Capacity ct = coin(*rng) ? terminal(*rng) : 0;
        g->AddTerminalWeights(x, y, cs, ct);
        r.cap[s][i] += cs;
        r.cap[i][t] += ct;
      }
      const auto draw = [&] { return coin(*rng) ? link(*rng) : 0; };
      if (x + 1 < r.w) {
        const Capacity c = draw(), rc = symmetric ? c : draw();
        g->SetRightLink(x, y, c, rc);
        r.cap[i][i + 1] = c;
        r.cap[i + 1][i] = rc;
      }
      if (y + 1 < r.h) {
        const Capacity c = draw(), rc = symmetric ? c : draw();
        g->SetDownLink(x, y, c, rc);
        r.cap[i][i + r.w] = c;
        r.cap[i + r.w][i] = rc;
      }
    }
  }
  return r;
}

void ExpectMatchesReference(std::mt19937* rng, bool symmetric, int trials) {
  GridMaxFlow g;
  for (int trial = 0; trial < trials; ++trial) {
    const RandomGrid r = MakeRandomGrid(rng, symmetric, &g);
    const int n = r.w * r.h;
    std::vector<bool> reachable;
    ASSERT_EQ(g.Solve(), ReferenceMaxFlow(r.cap, n, n + 1, &reachable)) << "trial " << trial;
    // Exactly the pixels the source reaches in the residual graph: the smallest source side,
    // whatever paths the flow took (the mask does not depend on how it was found).
    for (int y = 0; y < r.h; ++y) {
      for (int x = 0; x < r.w; ++x) {
        ASSERT_EQ(g.IsSourceSide(x, y), reachable[y * r.w + x])
            << "trial " << trial << " pixel " << x << "," << y;
      }
    }
  }
}

TEST(GridMaxFlow, MatchesEdmondsKarpAndItsSmallestSourceSideOnRandomGrids) {
  std::mt19937 rng(7);
  ExpectMatchesReference(&rng, /*symmetric=*/false, 1500);
}

TEST(GridMaxFlow, MatchesEdmondsKarpOnSegmentationGrids) {
  // The colour cut's grids (detect/mask_refine): symmetric links, strong enough beside the
  // terminal links to make long augmenting paths.
  std::mt19937 rng(11);
  ExpectMatchesReference(&rng, /*symmetric=*/true, 1500);
}

TEST(GridMaxFlow, TerminalLinksOfOnePixelCountTheirCommonPartAsFlow) {
  GridMaxFlow g;
  g.Reset(1, 1);
  g.AddTerminalWeights(0, 0, 5, 0);
  g.AddTerminalWeights(0, 0, 0, 3);
  EXPECT_EQ(g.Solve(), 3);
  EXPECT_TRUE(g.IsSourceSide(0, 0));  // 2 left from the source: cutting it would cost 2
}

TEST(GridMaxFlow, SegmentsARowAtItsWeakestLinkAndAColumnAlike) {
  // source -> 0 - 1 - 2 - 3 - 4 -> sink, the 2-3 link the weakest: pixels 0..2 on the source side.
  const Capacity links[4] = {9, 7, 2, 8};
  for (const bool column : {false, true}) {
    GridMaxFlow g;
    g.Reset(column ? 1 : 5, column ? 5 : 1);
    auto at = [&](int k) { return column ? std::make_pair(0, k) : std::make_pair(k, 0); };
    g.AddTerminalWeights(at(0).first, at(0).second, 100, 0);
    g.AddTerminalWeights(at(4).first, at(4).second, 0, 100);
    for (int k = 0; k < 4; ++k) {
      if (column) {
        g.SetDownLink(0, k, links[k], links[k]);
      } else {
        g.SetRightLink(k, 0, links[k], links[k]);
      }
    }
    EXPECT_EQ(g.Solve(), 2) << column;
    for (int k = 0; k < 5; ++k) {
      EXPECT_EQ(g.IsSourceSide(at(k).first, at(k).second), k <= 2) << column << " " << k;
    }
  }
}

TEST(GridMaxFlow, ResetReusesTheGridForADifferentProblem) {
  GridMaxFlow g;
  g.Reset(2, 1);
  g.AddTerminalWeights(0, 0, 4, 0);
  g.AddTerminalWeights(1, 0, 0, 4);
  g.SetRightLink(0, 0, 3, 0);
  EXPECT_EQ(g.Solve(), 3);
  g.Reset(1, 2);
  g.AddTerminalWeights(0, 0, 0, 4);
  g.AddTerminalWeights(0, 1, 4, 0);
  g.SetDownLink(0, 0, 3, 0);  // points the wrong way for the flow: nothing flows
  EXPECT_EQ(g.Solve(), 0);
  EXPECT_FALSE(g.IsSourceSide(0, 0));
  EXPECT_TRUE(g.IsSourceSide(0, 1));
}

TEST(GridMaxFlow, EmptyGridHasNoFlowAndNegativeSizesThrow) {
  GridMaxFlow g;
  g.Reset(0, 0);
  EXPECT_EQ(g.Solve(), 0);
  g.Reset(3, 0);
  EXPECT_EQ(g.Solve(), 0);
  EXPECT_THROW(g.Reset(-1, 2), std::invalid_argument);
  EXPECT_THROW(g.Reset(2, -1), std::invalid_argument);
}

}  // namespace
}  // namespace foeground
