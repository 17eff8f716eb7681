// MaxFlow<T>: Boykov–Kolmogorov min-cut / max-flow over flat arrays [thesis §5.3, ref. 4].
//
// Graph: #N nodes 0..N-1 plus the two terminals s (source) and t (sink), which are not
// nodes: each node u carries one signed terminal residual tr[u] (> 0: residual of s->u,
// < 0: -tr[u] is the residual of u->t). Non-terminal arcs are stored in pairs: edge e
// gives arc 2e (u->v) and arc 2e+1 (v->u), so the reverse of arc a is a ^ 1 and arc ids
// never change once created. Arc a stores its head and its residual capacity side by side
// (a pair is 2 * sizeof(Arc) bytes, one cache line). The out-arcs of node u are the arc ids
// out[first(u) .. first(u+1)), a CSR index built (by counting sort) at the first solve
// after edges were added.
//
// Algorithm (Boykov & Kolmogorov, PAMI 2004): two search trees S (rooted at s) and T
// (rooted at t) of residual arcs; parent(u) is the arc from u to its parent (or TERMINAL
// for a child of its terminal, NONE for a free node, ORPHAN during adoption).
//   growth:       an active node scans its arcs, free heads join its tree; an arc into the
//                 other tree closes an s-t path;
//   augmentation: push the bottleneck, saturated tree arcs turn their child into orphans;
//   adoption:     each orphan looks for a new parent in its tree whose root is a terminal
//                 (distance to the root checked with timestamps ts / dist, the nearest
//                 valid parent wins); a parentless orphan becomes free and its children
//                 become orphans.
// The trees persist across augmentations (that is the algorithm), and across solves:
// after capacities changed (add_tweights / add_arc_capacity on a solved graph) the
// endpoints are marked, and solve(true) repairs only the marked nodes (Kohli & Torr, ICCV
// 2005) instead of rebuilding both trees.
//
// Cut: after solve(), source_side(u) is true for u in S; free nodes are on the sink side.
// Flow value = constant flow from add_tweights (min(cs, ct) cancels immediately) + pushed.
//
// Capacities: T = int32_t, int64_t (flow summed in int64), float or double (flow summed in
// double). Instantiated in maxflow.cpp for these four and both node layouts.
//
// Node layout (template parameter L): `packed` keeps the per-node fields of the hot loops
// (first arc, parent, next active, ts, dist, tree, tr) in one struct (32 bytes for
// double); `split` keeps one array per field (30 bytes per node for double). Compared by
// tools/bench/bench_cluster (flow phase, double capacities) on a 6-connected grid, a Kuhn
// tet face graph and a Delaunay tet face graph (figures:
// paper/measurements_from_code_comments.md): packed wins the grid and ties the tet graphs
// (a node's fields share one cache line when a path visits it), so it is the default;
// split builds faster (the CSR pass streams one array) and is a little smaller in resident
// memory (both layouts well below Kolmogorov's maxflow 3.0).
// Limits: #N < 2^32 - 3, #arcs < 2^31 (32-bit ids; ~1 G edges).
#pragma once
#include <cstddef>
#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

#include "core/uninit_vector.hpp"

namespace vseg::cluster {

enum class NodeLayout { packed, split };

// Total-flow type for capacity type T.
template <class T>
using FlowOf = std::conditional_t<std::is_integral_v<T>, std::int64_t, double>;

template <class T, NodeLayout L = NodeLayout::packed>
class MaxFlow {
 public:
  using Cap = T;
  using Flow = FlowOf<T>;
  static constexpr std::uint32_t NONE = ~std::uint32_t(0);          // free node / no arc
  static constexpr std::uint32_t TERMINAL = ~std::uint32_t(0) - 1;  // parent is s or t
  static constexpr std::uint32_t ORPHAN = ~std::uint32_t(0) - 2;    // parent being replaced

  // num_nodes nodes with zero terminal capacity; edge_hint reserves arc storage.
  explicit MaxFlow(std::uint32_t num_nodes = 0, std::size_t edge_hint = 0);

  // Adds k nodes, returns the id of the first.
  std::uint32_t add_nodes(std::uint32_t k);
  // Adds the edge u->v with capacity cap and v->u with rev_cap (both >= 0); returns the
  // arc id of u->v (even; v->u is that id + 1). Self-loops are stored but never carry flow.
  std::uint32_t add_edge(std::uint32_t u, std::uint32_t v, T cap, T rev_cap);
  // Adds cap_source to s->u and cap_sink to u->t (either may be negative as long as the
  // resulting capacities stay >= 0); the common part min(.,.) is counted as flow at once.
  void add_tweights(std::uint32_t u, T cap_source, T cap_sink);
  // Changes the capacity of arc a by delta (the new capacity must be >= 0). On a solved
  // graph, flow that no longer fits is returned to the terminals (the flow value drops),
  // and both endpoints are marked for solve(true).
  void add_arc_capacity(std::uint32_t a, T delta);

  // The whole topology in one step, for callers that know it (the tet face graph,
  // classify/tet_graph.hpp; no edge list, no sort): head[a] is the head of arc a, arcs paired
  // as add_edge makes them (the reverse of arc a is a ^ 1, so head.size() is even); first
  // (#N + 1 entries, first[0] = 0, first[#N] = #arcs) and out (#arcs) are the CSR of out-arc
  // ids by tail (tail(a) = head[a ^ 1]), every arc once. Replaces the graph and all state:
  // #N = first.size() - 1 nodes, every capacity and terminal weight 0, flow 0. Throws Error on
  // inconsistent sizes, a head out of range or an out-list that is not a permutation grouped
  // by tail. The checks, the copies and the node initialisation are OpenMP loops on arrays
  // on huge pages (a graph of 1.1 million tets: some 25 ms on 2 cores).
  void assign_graph(std::span<const std::uint32_t> first, std::span<const std::uint32_t> out,
                    std::span<const std::uint32_t> head);
  // The same, taking `out` over instead of copying it (the tet graph's builder hands its
  // array on: one allocation and one pass over it fewer).
  void assign_graph(std::span<const std::uint32_t> first, UninitVector<std::uint32_t>&& out,
                    std::span<const std::uint32_t> head);
  // Capacities of edge e (arcs 2e: cap, 2e + 1: rev_cap), both >= 0, on a graph not yet
  // solved since the last reset (or construction).
  void set_edge_capacity(std::uint32_t e, T cap, T rev_cap);
  // Every residual and terminal weight back to 0, flow 0, no trees; topology kept. The graph
  // is then as after assign_graph, ready for new capacities (an α-expansion move).
  void reset_capacities();

  // Computes the maximum flow from the current residual graph. reuse_trees = true keeps
  // the search trees of the previous solve and repairs only the marked nodes; otherwise
  // both trees are rebuilt from the terminal residuals. Returns the total flow value.
  Flow solve(bool reuse_trees = false);
  // Builds the CSR out-arc index now (solve() does it when needed); lets benchmarks time
  // graph construction apart from the flow.
  void prepare() {
    if (!csr_valid_) build_csr();
  }

  // --- results and state (valid after solve) ---
  bool source_side(std::uint32_t u) const;
  Flow flow() const { return flow_; }
  std::uint32_t num_nodes() const { return n_; }
  std::uint32_t num_arcs() const { return std::uint32_t(arcs_.size()); }
  std::uint32_t arc_head(std::uint32_t a) const { return arcs_[a].head; }
  std::uint32_t arc_tail(std::uint32_t a) const { return arcs_[a ^ 1].head; }
  T residual(std::uint32_t a) const { return arcs_[a].rcap; }
  T terminal_residual(std::uint32_t u) const { return nodes_.tr(u); }
  // Bytes held by the graph (node, arc and CSR arrays plus queues), by capacity.
  std::size_t memory_bytes() const;
  // Checks the tree invariants (parent arcs have residual, children in the parent's tree,
  // roots are terminal children with the right sign, no active-free inconsistency at the
  // end); returns false and fills *why when broken. For tests.
  bool check_trees(const char** why = nullptr) const;

  struct Stats {
    std::uint64_t augmentations = 0, orphans = 0, grown = 0;
  };
  const Stats& stats() const { return stats_; }

 private:
  struct Arc {
    std::uint32_t head;
    T rcap;
  };
  struct PackedNode {
    std::uint32_t first, parent, next, ts, dist;
    std::uint8_t sink, marked;
    T tr;
  };
  // Node storage with identical accessors for both layouts.
  struct PackedNodes {
    UninitVector<PackedNode> v;  // #N + 1 (the last only holds first = #arcs)
    void resize(std::size_t n) { v.resize(n + 1, PackedNode{0, NONE, NONE, 0, 0, 0, 0, T(0)}); }
    // Exactly n + 1 fresh nodes with first(u) = first[u] (parallel first touch).
    void assign(std::span<const std::uint32_t> first) {
      const std::size_t n = first.size() - 1;
      v = UninitVector<PackedNode>();
      v.resize(n + 1);
#pragma omp parallel for schedule(static)
      for (std::size_t u = 0; u <= n; ++u) v[u] = PackedNode{first[u], NONE, NONE, 0, 0, 0, 0, T(0)};
    }
    std::uint32_t& first(std::uint32_t u) { return v[u].first; }
    std::uint32_t& parent(std::uint32_t u) { return v[u].parent; }
    std::uint32_t& next(std::uint32_t u) { return v[u].next; }
    std::uint32_t& ts(std::uint32_t u) { return v[u].ts; }
    std::uint32_t& dist(std::uint32_t u) { return v[u].dist; }
    std::uint8_t& sink(std::uint32_t u) { return v[u].sink; }
    std::uint8_t& marked(std::uint32_t u) { return v[u].marked; }
    T& tr(std::uint32_t u) { return v[u].tr; }
    std::uint32_t first(std::uint32_t u) const { return v[u].first; }
    std::uint32_t parent(std::uint32_t u) const { return v[u].parent; }
    std::uint8_t sink(std::uint32_t u) const { return v[u].sink; }
    T tr(std::uint32_t u) const { return v[u].tr; }
    std::size_t bytes() const { return v.capacity() * sizeof(PackedNode); }
  };
  struct SplitNodes {
    UninitVector<std::uint32_t> first_, parent_, next_, ts_, dist_;
    UninitVector<std::uint8_t> sink_, marked_;
    UninitVector<T> tr_;
    void resize(std::size_t n) {
      first_.resize(n + 1, 0);
      parent_.resize(n, NONE);
      next_.resize(n, NONE);
      ts_.resize(n, 0);
      dist_.resize(n, 0);
      sink_.resize(n, 0);
      marked_.resize(n, 0);
      tr_.resize(n, T(0));
    }
    void assign(std::span<const std::uint32_t> first) {
      const std::size_t n = first.size() - 1;
      *this = SplitNodes{};
      first_.resize(n + 1), parent_.resize(n), next_.resize(n), ts_.resize(n), dist_.resize(n);
      sink_.resize(n), marked_.resize(n), tr_.resize(n);
      first_[n] = first[n];
#pragma omp parallel for schedule(static)
      for (std::size_t u = 0; u < n; ++u) {
        first_[u] = first[u];
        parent_[u] = next_[u] = NONE;
        ts_[u] = dist_[u] = 0;
        sink_[u] = marked_[u] = 0;
        tr_[u] = T(0);
      }
    }
    std::uint32_t& first(std::uint32_t u) { return first_[u]; }
    std::uint32_t& parent(std::uint32_t u) { return parent_[u]; }
    std::uint32_t& next(std::uint32_t u) { return next_[u]; }
    std::uint32_t& ts(std::uint32_t u) { return ts_[u]; }
    std::uint32_t& dist(std::uint32_t u) { return dist_[u]; }
    std::uint8_t& sink(std::uint32_t u) { return sink_[u]; }
    std::uint8_t& marked(std::uint32_t u) { return marked_[u]; }
    T& tr(std::uint32_t u) { return tr_[u]; }
    std::uint32_t first(std::uint32_t u) const { return first_[u]; }
    std::uint32_t parent(std::uint32_t u) const { return parent_[u]; }
    std::uint8_t sink(std::uint32_t u) const { return sink_[u]; }
    T tr(std::uint32_t u) const { return tr_[u]; }
    std::size_t bytes() const {
      return (first_.capacity() + parent_.capacity() + next_.capacity() + ts_.capacity() +
              dist_.capacity()) * 4 + sink_.capacity() + marked_.capacity() + tr_.capacity() * sizeof(T);
    }
  };
  using Nodes = std::conditional_t<L == NodeLayout::packed, PackedNodes, SplitNodes>;

  void check_topology(std::span<const std::uint32_t> first, std::span<const std::uint32_t> out,
                      std::span<const std::uint32_t> head) const;
  void adopt_topology(std::span<const std::uint32_t> first, std::span<const std::uint32_t> head);
  void build_csr();
  void init_trees();
  void init_reuse();
  void mark(std::uint32_t u);
  void set_active(std::uint32_t u);
  std::uint32_t next_active();
  void augment(std::uint32_t a);  // a: arc from an S node to a T node
  void adopt_orphans();
  void process_orphan(std::uint32_t u);
  void detach_subtree(std::uint32_t u);
  void push_orphan(std::uint32_t u);

  std::uint32_t n_ = 0;
  Nodes nodes_;
  UninitVector<Arc> arcs_;           // 2 * #edges, pair (2e, 2e+1)
  UninitVector<std::uint32_t> out_;  // CSR: out-arc ids grouped by tail
  std::vector<std::uint32_t> orphans_;
  std::vector<std::uint32_t> changed_;  // marked nodes since the last solve
  std::uint32_t q_head_ = NONE, q_tail_ = NONE;
  std::uint32_t time_ = 0;
  bool csr_valid_ = false, solved_ = false;
  Flow flow_ = 0;
  Stats stats_;
};

}  // namespace vseg::cluster
