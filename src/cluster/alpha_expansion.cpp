// α-expansion by repeated binary max-flow cuts; see alpha_expansion.hpp for the construction.
#include "cluster/alpha_expansion.hpp"

#include <cmath>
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

double labelling_energy(std::uint32_t n, int L, const double* D, const EdgeList& edges, const double* V,
                        const std::uint32_t* f) {
  double e = 0;
  for (std::uint32_t p = 0; p < n; ++p) e += D[std::size_t(p) * L + f[p]];
  for (std::size_t k = 0; k < edges.size(); ++k) e += edges.w[k] * vcost(V, L, f[edges.u[k]], f[edges.v[k]]);
  return e;
}

AlphaExpansionResult alpha_expansion(std::uint32_t n, int L, const double* D, const EdgeList& edges,
                                     const double* V, std::vector<std::uint32_t> init,
                                     const AlphaExpansionOptions& opt) {
  if (L < 1) throw Error("alpha_expansion: need at least one label");
  validate_metric(L, V);
  if (init.empty()) init.assign(n, 0);
  if (init.size() != n) throw Error("alpha_expansion: initial labelling has " + std::to_string(init.size()) +
                                    " entries for " + std::to_string(n) + " nodes");
  for (std::uint32_t p = 0; p < n; ++p)
    if (init[p] >= std::uint32_t(L)) throw Error("alpha_expansion: initial label of node " + std::to_string(p) + " out of range");
  for (std::size_t k = 0; k < edges.size(); ++k)
    if (edges.u[k] >= n || edges.v[k] >= n || !(edges.w[k] >= 0))
      throw Error("alpha_expansion: edge " + std::to_string(k) + " has a bad endpoint or weight");

  AlphaExpansionResult r;
  r.labels = std::move(init);
  r.energy = labelling_energy(n, L, D, edges, V, r.labels.data());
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
      MaxFlow<double> g(n, edges.size());
      for (std::size_t k = 0; k < edges.size(); ++k) {
        const std::uint32_t p = edges.u[k], q = edges.v[k];
        const std::uint32_t fp = r.labels[p], fq = r.labels[q];
        if (fp == alpha && fq == alpha) continue;
        const double w = edges.w[k];
        const double A = w * vcost(V, L, fp, fq), B = w * vcost(V, L, fp, alpha), C = w * vcost(V, L, alpha, fq);
        unary[p] += C - A;
        unary[q] -= C;
        const double lam = B + C - A;  // >= 0 by the triangle inequality
        if (lam > 0) g.add_edge(p, q, lam, 0.0);
      }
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
      const double e = labelling_energy(n, L, D, edges, V, cand.data());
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

double labelling_energy(const PairedGraph& g, int L, const double* D, const double* V, const std::uint32_t* f) {
  double e = 0;
  for (std::uint32_t p = 0; p < g.n; ++p) e += D[std::size_t(p) * L + f[p]];
  for (std::size_t k = 0; k < g.num_edges(); ++k) e += g.w[k] * vcost(V, L, f[g.edge_u(k)], f[g.edge_v(k)]);
  return e;
}

AlphaExpansionResult alpha_expansion(const PairedGraph& graph, int L, const double* D, const double* V,
                                     std::vector<std::uint32_t> init, const AlphaExpansionOptions& opt) {
  if (L < 1) throw Error("alpha_expansion: need at least one label");
  validate_metric(L, V);
  const std::uint32_t n = graph.n;
  if (graph.head.size() != 2 * graph.num_edges())
    throw Error("alpha_expansion: the graph has " + std::to_string(graph.head.size()) + " arcs for " +
                std::to_string(graph.num_edges()) + " edge weights");
  if (init.empty()) init.assign(n, 0);
  if (init.size() != n) throw Error("alpha_expansion: initial labelling has " + std::to_string(init.size()) +
                                    " entries for " + std::to_string(n) + " nodes");
  for (std::uint32_t p = 0; p < n; ++p)
    if (init[p] >= std::uint32_t(L)) throw Error("alpha_expansion: initial label of node " + std::to_string(p) + " out of range");
  for (std::size_t k = 0; k < graph.num_edges(); ++k)
    if (!(graph.w[k] >= 0)) throw Error("alpha_expansion: edge " + std::to_string(k) + " has a bad weight");

  MaxFlow<double> g;
  g.assign_graph(graph.first, graph.out, graph.head);  // checks the topology
  AlphaExpansionResult r;
  r.labels = std::move(init);
  r.energy = labelling_energy(graph, L, D, V, r.labels.data());
  std::vector<double> unary(n);
  std::vector<std::uint32_t> cand(n);
  bool fresh = true;
  for (int cycle = 0; cycle < opt.max_cycles; ++cycle) {
    bool improved = false;
    ++r.cycles;
    for (int al = 0; al < L; ++al) {
      const std::uint32_t alpha = std::uint32_t(al);
      if (!fresh) g.reset_capacities();
      fresh = false;
      for (std::uint32_t p = 0; p < n; ++p)
        unary[p] = D[std::size_t(p) * L + alpha] - D[std::size_t(p) * L + r.labels[p]];
      for (std::size_t k = 0; k < graph.num_edges(); ++k) {
        const std::uint32_t p = graph.edge_u(k), q = graph.edge_v(k);
        const std::uint32_t fp = r.labels[p], fq = r.labels[q];
        if (fp == alpha && fq == alpha) continue;
        const double w = graph.w[k];
        const double A = w * vcost(V, L, fp, fq), B = w * vcost(V, L, fp, alpha), C = w * vcost(V, L, alpha, fq);
        unary[p] += C - A;
        unary[q] -= C;
        const double lam = B + C - A;  // >= 0 by the triangle inequality
        if (lam > 0) g.set_edge_capacity(std::uint32_t(k), lam, 0.0);
      }
      for (std::uint32_t p = 0; p < n; ++p) {
        if (unary[p] > 0)
          g.add_tweights(p, unary[p], 0.0);
        else if (unary[p] < 0)
          g.add_tweights(p, 0.0, -unary[p]);
      }
      g.solve();
      bool any = false;
      for (std::uint32_t p = 0; p < n; ++p) {
        cand[p] = g.source_side(p) ? r.labels[p] : alpha;
        any |= cand[p] != r.labels[p];
      }
      if (!any) continue;
      const double e = labelling_energy(graph, L, D, V, cand.data());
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

}  // namespace vseg::cluster
