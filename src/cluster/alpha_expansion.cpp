// α-expansion by repeated binary max-flow cuts; see alpha_expansion.hpp for the construction.
#include "cluster/alpha_expansion.hpp"

#include <cmath>
#include <memory>
#include <string>

#include "cluster/maxflow.hpp"
#include "core/error.hpp"

namespace vseg::cluster {

namespace {

inline double vcost(const double* V, int L, std::uint32_t a, std::uint32_t b) {
  return V ? V[std::size_t(a) * L + b] : double(a != b);
}

}  // namespace

void validate_metric(int L, const double* V) {
  if (!V) return;
  for (int a = 0; a < L; ++a)
    for (int b = 0; b < L; ++b) {
      const double v = V[a * L + b];
      if (a == b ? v != 0 : !(v >= 0))
        throw Error("alpha_expansion: smoothness V(" + std::to_string(a) + "," + std::to_string(b) +
                    ") must be 0 on the diagonal and >= 0 elsewhere");
      if (v != V[b * L + a]) throw Error("alpha_expansion: smoothness matrix is not symmetric");
      for (int c = 0; c < L; ++c)
        if (v > V[a * L + c] + V[c * L + b] + 1e-12 * std::abs(v))
          throw Error("alpha_expansion: smoothness violates the triangle inequality at (" + std::to_string(a) + "," +
                      std::to_string(c) + "," + std::to_string(b) + "); expansion needs a metric");
    }
}

namespace {

// E(f) over edges given by edge(k) -> {p, q, w}.
template <class EdgeAt>
double energy_of(std::uint32_t n, int L, const double* D, const double* V, std::size_t num_edges, EdgeAt edge,
                 const std::uint32_t* f) {
  double e = 0;
  for (std::uint32_t p = 0; p < n; ++p) e += D[std::size_t(p) * L + f[p]];
  for (std::size_t k = 0; k < num_edges; ++k) {
    const auto [p, q, w] = edge(k);
    e += w * vcost(V, L, f[p], f[q]);
  }
  return e;
}

struct Edge {
  std::uint32_t p, q;
  double w;
};

// The cycles of expansion moves, shared by both graph forms. Cut: begin() before each move
// (a fresh or reset max-flow graph), arc(k, p, q, lam) for the pairwise arcs with lam > 0,
// then add_tweights / solve / source_side as MaxFlow's.
template <class EdgeAt, class Cut>
AlphaExpansionResult expansion_cycles(std::uint32_t n, int L, const double* D, const double* V, std::size_t num_edges,
                                      EdgeAt edge, std::vector<std::uint32_t> init, const AlphaExpansionOptions& opt,
                                      Cut& cut) {
  AlphaExpansionResult r;
  r.labels = std::move(init);
  r.energy = energy_of(n, L, D, V, num_edges, edge, r.labels.data());
  std::vector<double> unary(n);
  std::vector<std::uint32_t> cand(n);
  for (int cycle = 0; cycle < opt.max_cycles; ++cycle) {
    bool improved = false;
    ++r.cycles;
    for (int al = 0; al < L; ++al) {
      const std::uint32_t alpha = std::uint32_t(al);
      // Unary coefficients of x_p (cost of switching) and pairwise arcs; constants dropped
      // (the move is judged by recomputing E).
      for (std::uint32_t p = 0; p < n; ++p)
        unary[p] = D[std::size_t(p) * L + alpha] - D[std::size_t(p) * L + r.labels[p]];
      cut.begin();
      for (std::size_t k = 0; k < num_edges; ++k) {
        const auto [p, q, w] = edge(k);
        const std::uint32_t fp = r.labels[p], fq = r.labels[q];
        if (fp == alpha && fq == alpha) continue;
        const double A = w * vcost(V, L, fp, fq), B = w * vcost(V, L, fp, alpha), C = w * vcost(V, L, alpha, fq);
        unary[p] += C - A;
        unary[q] -= C;
        const double lam = B + C - A;  // >= 0 by the triangle inequality
        if (lam > 0) cut.arc(k, p, q, lam);
      }
      auto& g = cut.graph();
      for (std::uint32_t p = 0; p < n; ++p) {
        if (unary[p] > 0)
          g.add_tweights(p, unary[p], 0.0);  // paid when x_p = 1 (sink side)
        else if (unary[p] < 0)
          g.add_tweights(p, 0.0, -unary[p]);  // c x = c + (-c)(1 - x): constant dropped
      }
      g.solve();
      bool any = false;
      for (std::uint32_t p = 0; p < n; ++p) {
        cand[p] = g.source_side(p) ? r.labels[p] : alpha;
        any |= cand[p] != r.labels[p];
      }
      if (!any) continue;
      const double e = energy_of(n, L, D, V, num_edges, edge, cand.data());
      if (e < r.energy - opt.rel_tol * std::abs(r.energy)) {
        r.labels.swap(cand);
        r.energy = e;
        ++r.moves;
        improved = true;
      }
    }
    if (!improved) break;
  }
  return r;
}

// The checks both entry points make of L, V and the initial labelling (filled with 0 when empty).
void check_problem(std::uint32_t n, int L, const double* V, std::vector<std::uint32_t>& init) {
  if (L < 1) throw Error("alpha_expansion: need at least one label");
  validate_metric(L, V);
  if (init.empty()) init.assign(n, 0);
  if (init.size() != n) throw Error("alpha_expansion: initial labelling has " + std::to_string(init.size()) +
                                    " entries for " + std::to_string(n) + " nodes");
  for (std::uint32_t p = 0; p < n; ++p)
    if (init[p] >= std::uint32_t(L)) throw Error("alpha_expansion: initial label of node " + std::to_string(p) + " out of range");
}

}  // namespace

double labelling_energy(std::uint32_t n, int L, const double* D, const EdgeList& edges, const double* V,
                        const std::uint32_t* f) {
  return energy_of(n, L, D, V, edges.size(), [&](std::size_t k) { return Edge{edges.u[k], edges.v[k], edges.w[k]}; }, f);
}

double labelling_energy(const PairedGraph& g, int L, const double* D, const double* V, const std::uint32_t* f) {
  return energy_of(g.n, L, D, V, g.num_edges(), [&](std::size_t k) { return Edge{g.edge_u(k), g.edge_v(k), g.w[k]}; }, f);
}

AlphaExpansionResult alpha_expansion(std::uint32_t n, int L, const double* D, const EdgeList& edges,
                                     const double* V, std::vector<std::uint32_t> init,
                                     const AlphaExpansionOptions& opt) {
  check_problem(n, L, V, init);
  for (std::size_t k = 0; k < edges.size(); ++k)
    if (edges.u[k] >= n || edges.v[k] >= n || !(edges.w[k] >= 0))
      throw Error("alpha_expansion: edge " + std::to_string(k) + " has a bad endpoint or weight");
  // A fresh graph per move, with only the arcs of positive capacity.
  struct FreshCut {
    std::uint32_t n;
    std::size_t hint;
    std::unique_ptr<MaxFlow<double>> g;
    void begin() { g = std::make_unique<MaxFlow<double>>(n, hint); }
    void arc(std::size_t, std::uint32_t p, std::uint32_t q, double lam) { g->add_edge(p, q, lam, 0.0); }
    MaxFlow<double>& graph() { return *g; }
  } cut{n, edges.size(), nullptr};
  return expansion_cycles(n, L, D, V, edges.size(), [&](std::size_t k) { return Edge{edges.u[k], edges.v[k], edges.w[k]}; },
                          std::move(init), opt, cut);
}

AlphaExpansionResult alpha_expansion(const PairedGraph& graph, int L, const double* D, const double* V,
                                     std::vector<std::uint32_t> init, const AlphaExpansionOptions& opt) {
  const std::uint32_t n = graph.n;
  check_problem(n, L, V, init);
  if (graph.head.size() != 2 * graph.num_edges())
    throw Error("alpha_expansion: the graph has " + std::to_string(graph.head.size()) + " arcs for " +
                std::to_string(graph.num_edges()) + " edge weights");
  for (std::size_t k = 0; k < graph.num_edges(); ++k)
    if (!(graph.w[k] >= 0)) throw Error("alpha_expansion: edge " + std::to_string(k) + " has a bad weight");
  // One graph for every move (topology checked once), its capacities reset between moves.
  struct ReusedCut {
    MaxFlow<double> g;
    bool fresh = true;
    void begin() {
      if (!fresh) g.reset_capacities();
      fresh = false;
    }
    void arc(std::size_t k, std::uint32_t, std::uint32_t, double lam) { g.set_edge_capacity(std::uint32_t(k), lam, 0.0); }
    MaxFlow<double>& graph() { return g; }
  } cut;
  cut.g.assign_graph(graph.first, graph.out, graph.head);
  return expansion_cycles(n, L, D, V, graph.num_edges(),
                          [&](std::size_t k) { return Edge{graph.edge_u(k), graph.edge_v(k), graph.w[k]}; },
                          std::move(init), opt, cut);
}

}  // namespace vseg::cluster
