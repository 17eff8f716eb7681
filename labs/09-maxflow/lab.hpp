// Lab 09: minimum s-t cuts by Edmonds-Karp and by Boykov-Kolmogorov (labs/09-maxflow/README.md).
//
// A graph of n nodes 0..n-1 plus the two terminals s and t (not nodes): node u has the
// terminal arcs s -> u of capacity source_cap[u] and u -> t of capacity sink_cap[u]; each
// edge e joins u -> v with capacity cap and v -> u with capacity rev_cap. Capacities are
// non-negative integers (64-bit), so every flow value is exact.
// Result: the maximum flow value and the source side of the minimum cut that is smallest:
// the nodes reachable from s in the final residual graph (every max-flow algorithm ends with
// the same set; the engine's vseg::cluster::MaxFlow::source_side gives it too).
#pragma once
#include <cstdint>
#include <vector>

namespace lab09 {

struct Graph {
  std::uint32_t n = 0;
  std::vector<std::int64_t> source_cap, sink_cap;  // n each
  struct Edge {
    std::uint32_t u, v;
    std::int64_t cap, rev_cap;
  };
  std::vector<Edge> edges;
};

struct Cut {
  std::int64_t flow = 0;
  std::vector<std::uint8_t> source_side;  // n: 1 = reachable from s in the residual graph
};

// Step 1: shortest augmenting paths (breadth-first from s in the residual graph), until t
// is unreachable. O(V E^2): the slow, obviously correct twin of step 2.
Cut edmonds_karp(const Graph& g);

struct BkStats {
  std::uint64_t augmentations = 0;  // paths pushed
  std::uint64_t orphans = 0;        // orphans processed by adoption
};

// Steps 2-3: Boykov-Kolmogorov: two search trees S (from s) and T (from t) grown from the
// terminal arcs and reused across augmentations (growth, augmentation, adoption).
Cut boykov_kolmogorov(const Graph& g, BkStats* stats = nullptr);

}  // namespace lab09
