// Graph builders for segmentation cuts: voxel grids and generic adjacency (tet meshes).
//
// Terms (Boykov & Jolly 2001 style; thesis §5.3 uses the tet face-adjacency graph):
//   t-links from class likelihoods: D_p(l) = -log P(I_p | l) (data cost of label l at p);
//     binary cut with source = label 0: cap(s->p) = D_p(1), cap(p->t) = D_p(0), so a node
//     on the source side pays D_p(0) and one on the sink side D_p(1);
//   n-links on a grid:  w_pq = lambda * exp(-(I_p - I_q)^2 / (2 sigma^2)) / dist(p, q),
//     dist in mm from the voxel spacing;
//   n-links on a generic graph from node features f (n * d):
//     w_pq = lambda * exp(-|f_p - f_q|^2 / (2 rho^2))   [thesis eq. 5.3, S_mu]
// Edges are undirected, listed once (u < v for generic graphs), symmetric capacity w.
//
// Grids: x fastest, p = i + nx*(j + ny*k); 6-connectivity = face neighbours, 26 = face,
// edge and corner neighbours. 32-bit node ids cap a grid at 2^32 - 3 voxels.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "cluster/maxflow.hpp"
#include "core/uninit_vector.hpp"

namespace vseg::cluster {

struct EdgeList {
  std::vector<std::uint32_t> u, v;  // #E endpoints
  std::vector<double> w;            // #E symmetric weights >= 0
  std::size_t size() const { return u.size(); }
  void push(std::uint32_t a, std::uint32_t b, double weight) {
    u.push_back(a);
    v.push_back(b);
    w.push_back(weight);
  }
};

// An undirected weighted graph in the max-flow layout (MaxFlow::assign_graph), for graphs
// whose builder knows the CSR directly (the tet face graph, classify/tet_graph.hpp): edge e
// joins edge_u(e) = head[2e + 1] and edge_v(e) = head[2e] (arcs 2e: u -> v, 2e + 1: v -> u);
// out[first[p] .. first[p + 1]) are the arcs leaving node p; w[e] >= 0 its weight.
// The arrays are UninitVectors (core/uninit_vector.hpp): a builder sizes them unwritten and
// fills them in parallel.
struct PairedGraph {
  std::uint32_t n = 0;
  UninitVector<std::uint32_t> first;  // n + 1
  UninitVector<std::uint32_t> out;    // 2 #E arc ids, grouped by tail
  UninitVector<std::uint32_t> head;   // 2 #E
  UninitVector<double> w;             // #E
  std::size_t num_edges() const { return w.size(); }
  std::uint32_t edge_u(std::size_t e) const { return head[2 * e + 1]; }
  std::uint32_t edge_v(std::size_t e) const { return head[2 * e]; }
};

enum class GridConnectivity { six = 6, twenty_six = 26 };

// n-links of an nx * ny * nz grid with intensities I (nx*ny*nz) and spacing (mm).
EdgeList grid_nlinks(std::array<std::int64_t, 3> dims, std::array<double, 3> spacing, const float* I,
                     GridConnectivity conn, double sigma, double lambda = 1.0);

// A binary s-t cut problem: node p gets cap_source[p] (s->p) and cap_sink[p] (p->t).
struct BinaryCut {
  std::uint32_t n = 0;
  EdgeList nlinks;
  std::vector<double> cap_source, cap_sink;  // n
};

// Binary grid segmentation: data costs D (n * 2: D_p(0), D_p(1)) as t-links, grid n-links.
BinaryCut grid_binary_cut(std::array<std::int64_t, 3> dims, std::array<double, 3> spacing, const float* I,
                          const double* data_cost, GridConnectivity conn, double sigma, double lambda);

// Loads the problem into an empty MaxFlow (capacities cast to T; nodes 0..n-1).
template <class T, NodeLayout L>
void load_binary_cut(const BinaryCut& b, MaxFlow<T, L>& g);

// n-links of a generic graph given as CSR adjacency (offsets n+1, neighbours), each
// undirected edge once (from the side with the smaller id), weights from features (n * d).
EdgeList adjacency_nlinks(std::uint32_t n, const std::uint32_t* offsets, const std::uint32_t* nbrs,
                          const double* features, int d, double rho, double lambda = 1.0);

// Face adjacency of a tet mesh (tets 4 * #T vertex ids): adj[4t + f] = 4t' + f' when face
// f of t (opposite corner f) is face f' of t', kNoFace on the boundary. Throws when a
// triangle is shared by more than two tets (non-manifold input).
inline constexpr std::uint32_t kNoFace = ~std::uint32_t(0);
std::vector<std::uint32_t> tet_face_adjacency(const std::uint32_t* tets, std::uint32_t num_tets);

// CSR adjacency (offsets #T+1, neighbours) of tets from a face-adjacency array as above.
void face_adjacency_csr(const std::uint32_t* adj, std::uint32_t num_tets, std::vector<std::uint32_t>& offsets,
                        std::vector<std::uint32_t>& nbrs);

// Synthetic tet mesh for tests and benchmarks: the Kuhn (6 tets per cube, all sharing the
// main diagonal) tetrahedralisation of a cx * cy * cz cube grid of unit spacing whose
// interior vertices are moved by up to `jitter` per axis (jitter <= 0.15 keeps every tet
// positive, checked by the tests).
// xyz: 3 * #V coordinates, tets: 4 * #T with det[p1-p0, p2-p0, p3-p0] > 0.
void kuhn_tet_mesh(int cx, int cy, int cz, double jitter, std::uint64_t seed, std::vector<double>& xyz,
                   std::vector<std::uint32_t>& tets);

}  // namespace vseg::cluster
