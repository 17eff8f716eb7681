// Multi-label energy minimisation by α-expansion (Boykov, Veksler & Zabih, PAMI 2001).
//
// Energy of a labelling f (labels 0..L-1 on n nodes):
//   E(f) = sum_p D[p*L + f_p] + sum_{edges (p,q)} w_pq V(f_p, f_q)
// D: data costs n * L; edges: EdgeList (graph_builders.hpp) with weights w_pq >= 0;
// V: L * L row-major smoothness, a metric (V(a,a) = 0, V(a,b) = V(b,a) >= 0, triangle
// inequality); V == nullptr means Potts, V(a,b) = [a != b].
//
// An α-expansion move lets every node keep its label or switch to α. With x_p = 1 for
// "switch" (p on the sink side), each edge term E_pq(x_p, x_q) with
//   A = E(0,0) = w V(f_p, f_q), B = E(0,1) = w V(f_p, α), C = E(1,0) = w V(α, f_q), D = E(1,1) = 0
// is rewritten exactly (Kolmogorov & Zabih 2004) as
//   A + (C - A) x_p + (D - C) x_q + (B + C - A - D) (1 - x_p) x_q,
// a unary part on the terminal links and one arc p -> q of capacity B + C - A - D >= 0 (the
// triangle inequality); the data term adds (D_p(α) - D_p(f_p)) x_p. One max-flow gives
// the optimal move. Cycles over α = 0..L-1 until a whole cycle improves nothing; the local
// minimum is within 2 c of the optimum, c = max V / min nonzero V (factor 2 for Potts).
#pragma once
#include <cstdint>
#include <vector>

#include "cluster/graph_builders.hpp"

namespace vseg::cluster {

struct AlphaExpansionOptions {
  int max_cycles = 50;
  double rel_tol = 1e-12;  // a move is taken when it lowers E by more than rel_tol * |E|
};

struct AlphaExpansionResult {
  std::vector<std::uint32_t> labels;  // n
  double energy = 0;
  int cycles = 0;
  int moves = 0;  // accepted expansion moves
};

// init: n initial labels (e.g. the GMM or FCM maximum-probability labels); empty = all 0.
AlphaExpansionResult alpha_expansion(std::uint32_t n, int L, const double* D, const EdgeList& edges,
                                     const double* V, std::vector<std::uint32_t> init,
                                     const AlphaExpansionOptions& opt = {});

// The same over a graph in the max-flow layout: the max-flow graph is built once
// (MaxFlow::assign_graph) and only its capacities change from move to move. Each move is
// the optimal expansion as above (the two versions may pick different cuts of equal cost).
AlphaExpansionResult alpha_expansion(const PairedGraph& g, int L, const double* D, const double* V,
                                     std::vector<std::uint32_t> init, const AlphaExpansionOptions& opt = {});

double labelling_energy(const PairedGraph& g, int L, const double* D, const double* V, const std::uint32_t* labels);

double labelling_energy(std::uint32_t n, int L, const double* D, const EdgeList& edges, const double* V,
                        const std::uint32_t* labels);

// Throws vseg::Error when V is not a metric (the expansion move would not be a cut).
void validate_metric(int L, const double* V);

}  // namespace vseg::cluster
