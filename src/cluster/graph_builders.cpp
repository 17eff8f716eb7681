// Graph builders: voxel-grid n-links and t-links, generic adjacency n-links, tet face
// adjacency, synthetic Kuhn tet meshes. See graph_builders.hpp for the terms.
#include "cluster/graph_builders.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "cluster/samples.hpp"
#include "core/error.hpp"

namespace vseg::cluster {

namespace {

void check_grid(std::array<std::int64_t, 3> dims, std::array<double, 3> spacing, const char* what) {
  for (int a = 0; a < 3; ++a) {
    if (dims[a] < 1) throw Error(std::string(what) + ": grid dimensions must be positive");
    if (!(spacing[a] > 0) || !std::isfinite(spacing[a])) throw Error(std::string(what) + ": spacing must be positive");
  }
  if (double(dims[0]) * double(dims[1]) * double(dims[2]) >= 4294967293.0)
    throw Error(std::string(what) + ": grid has too many voxels for 32-bit node ids");
}

}  // namespace

EdgeList grid_nlinks(std::array<std::int64_t, 3> dims, std::array<double, 3> spacing, const float* I,
                     GridConnectivity conn, double sigma, double lambda) {
  check_grid(dims, spacing, "grid_nlinks");
  if (!(sigma > 0)) throw Error("grid_nlinks: sigma must be positive");
  // Half of the neighbourhood (offsets with the first non-zero component positive), so
  // every undirected edge is listed once, in voxel order.
  struct Off {
    int di, dj, dk;
    double inv_dist;
  };
  std::vector<Off> offs;
  for (int dk = -1; dk <= 1; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        int nz = (di != 0) + (dj != 0) + (dk != 0);
        if (nz == 0 || (conn == GridConnectivity::six && nz != 1)) continue;
        bool forward = dk > 0 || (dk == 0 && (dj > 0 || (dj == 0 && di > 0)));
        if (!forward) continue;
        double dist = std::sqrt(std::pow(di * spacing[0], 2) + std::pow(dj * spacing[1], 2) + std::pow(dk * spacing[2], 2));
        offs.push_back({di, dj, dk, 1.0 / dist});
      }
  const std::int64_t nx = dims[0], ny = dims[1], nz = dims[2];
  EdgeList e;
  const std::size_t est = std::size_t(nx * ny * nz) * offs.size();
  e.u.reserve(est);
  e.v.reserve(est);
  e.w.reserve(est);
  const double inv2s2 = 1.0 / (2 * sigma * sigma);
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i) {
        const std::uint32_t p = std::uint32_t(i + nx * (j + ny * k));
        for (const Off& o : offs) {
          std::int64_t a = i + o.di, b = j + o.dj, c = k + o.dk;
          if (a < 0 || a >= nx || b < 0 || b >= ny || c >= nz) continue;
          const std::uint32_t q = std::uint32_t(a + nx * (b + ny * c));
          const double d = double(I[p]) - double(I[q]);
          e.push(p, q, lambda * std::exp(-d * d * inv2s2) * o.inv_dist);
        }
      }
  return e;
}

BinaryCut grid_binary_cut(std::array<std::int64_t, 3> dims, std::array<double, 3> spacing, const float* I,
                          const double* data_cost, GridConnectivity conn, double sigma, double lambda) {
  BinaryCut b;
  b.nlinks = grid_nlinks(dims, spacing, I, conn, sigma, lambda);
  b.n = std::uint32_t(dims[0] * dims[1] * dims[2]);
  b.cap_source.resize(b.n);
  b.cap_sink.resize(b.n);
  for (std::uint32_t p = 0; p < b.n; ++p) {
    const double d0 = data_cost[2 * std::size_t(p)], d1 = data_cost[2 * std::size_t(p) + 1];
    if (!(d0 >= 0) || !(d1 >= 0)) throw Error("grid_binary_cut: data cost of voxel " + std::to_string(p) + " is negative or NaN");
    // Only the difference matters for the cut; subtract the common part.
    const double m = std::min(d0, d1);
    b.cap_source[p] = d1 - m;
    b.cap_sink[p] = d0 - m;
  }
  return b;
}

template <class T, NodeLayout L>
void load_binary_cut(const BinaryCut& b, MaxFlow<T, L>& g) {
  if (g.num_nodes() != 0) throw Error("load_binary_cut: the target graph is not empty");
  g.add_nodes(b.n);
  for (std::uint32_t p = 0; p < b.n; ++p)
    if (b.cap_source[p] != 0 || b.cap_sink[p] != 0) g.add_tweights(p, T(b.cap_source[p]), T(b.cap_sink[p]));
  for (std::size_t e = 0; e < b.nlinks.size(); ++e) {
    const T c = T(b.nlinks.w[e]);
    g.add_edge(b.nlinks.u[e], b.nlinks.v[e], c, c);
  }
}

template void load_binary_cut(const BinaryCut&, MaxFlow<std::int32_t, NodeLayout::packed>&);
template void load_binary_cut(const BinaryCut&, MaxFlow<std::int32_t, NodeLayout::split>&);
template void load_binary_cut(const BinaryCut&, MaxFlow<double, NodeLayout::packed>&);
template void load_binary_cut(const BinaryCut&, MaxFlow<double, NodeLayout::split>&);
template void load_binary_cut(const BinaryCut&, MaxFlow<float, NodeLayout::packed>&);

EdgeList adjacency_nlinks(std::uint32_t n, const std::uint32_t* offsets, const std::uint32_t* nbrs,
                          const double* features, int d, double rho, double lambda) {
  if (!(rho > 0)) throw Error("adjacency_nlinks: rho must be positive");
  EdgeList e;
  e.u.reserve(offsets[n] / 2);
  e.v.reserve(offsets[n] / 2);
  e.w.reserve(offsets[n] / 2);
  const double inv2r2 = 1.0 / (2 * rho * rho);
  for (std::uint32_t p = 0; p < n; ++p)
    for (std::uint32_t k = offsets[p]; k < offsets[p + 1]; ++k) {
      const std::uint32_t q = nbrs[k];
      if (q >= n) throw Error("adjacency_nlinks: neighbour " + std::to_string(q) + " of node " + std::to_string(p) + " out of range");
      if (q <= p) continue;
      double s = 0;
      for (int c = 0; c < d; ++c) {
        const double t = features[std::size_t(p) * d + c] - features[std::size_t(q) * d + c];
        s += t * t;
      }
      e.push(p, q, lambda * std::exp(-s * inv2r2));
    }
  return e;
}

std::vector<std::uint32_t> tet_face_adjacency(const std::uint32_t* tets, std::uint32_t num_tets) {
  // Sort the 4 #T faces by their sorted vertex triple; equal neighbours are glued.
  struct Face {
    std::uint32_t a, b, c, ref;
  };
  std::vector<Face> f(std::size_t(num_tets) * 4);
  for (std::uint32_t t = 0; t < num_tets; ++t)
    for (int i = 0; i < 4; ++i) {
      std::uint32_t v[3], m = 0;
      for (int j = 0; j < 4; ++j)
        if (j != i) v[m++] = tets[4 * std::size_t(t) + j];
      std::sort(v, v + 3);
      f[4 * std::size_t(t) + i] = {v[0], v[1], v[2], 4 * t + std::uint32_t(i)};
    }
  std::sort(f.begin(), f.end(), [](const Face& x, const Face& y) {
    return x.a != y.a ? x.a < y.a : x.b != y.b ? x.b < y.b : x.c != y.c ? x.c < y.c : x.ref < y.ref;
  });
  std::vector<std::uint32_t> adj(std::size_t(num_tets) * 4, kNoFace);
  for (std::size_t i = 0; i < f.size();) {
    std::size_t j = i + 1;
    while (j < f.size() && f[j].a == f[i].a && f[j].b == f[i].b && f[j].c == f[i].c) ++j;
    if (j - i > 2)
      throw Error("tet_face_adjacency: triangle (" + std::to_string(f[i].a) + ", " + std::to_string(f[i].b) + ", " +
                  std::to_string(f[i].c) + ") is shared by " + std::to_string(j - i) + " tets");
    if (j - i == 2) {
      adj[f[i].ref] = f[i + 1].ref;
      adj[f[i + 1].ref] = f[i].ref;
    }
    i = j;
  }
  return adj;
}

void face_adjacency_csr(const std::uint32_t* adj, std::uint32_t num_tets, std::vector<std::uint32_t>& offsets,
                        std::vector<std::uint32_t>& nbrs) {
  offsets.assign(std::size_t(num_tets) + 1, 0);
  nbrs.clear();
  nbrs.reserve(std::size_t(num_tets) * 4);
  for (std::uint32_t t = 0; t < num_tets; ++t) {
    for (int f = 0; f < 4; ++f) {
      const std::uint32_t r = adj[4 * std::size_t(t) + f];
      if (r != kNoFace) nbrs.push_back(r >> 2);
    }
    offsets[t + 1] = std::uint32_t(nbrs.size());
  }
}

void kuhn_tet_mesh(int cx, int cy, int cz, double jitter, std::uint64_t seed, std::vector<double>& xyz,
                   std::vector<std::uint32_t>& tets) {
  if (cx < 1 || cy < 1 || cz < 1) throw Error("kuhn_tet_mesh: cube counts must be positive");
  const std::uint32_t vx = cx + 1, vy = cy + 1, vz = cz + 1;
  xyz.resize(std::size_t(vx) * vy * vz * 3);
  SplitMix64 rng(seed);
  for (std::uint32_t k = 0; k < vz; ++k)
    for (std::uint32_t j = 0; j < vy; ++j)
      for (std::uint32_t i = 0; i < vx; ++i) {
        const std::size_t v = i + vx * (j + std::size_t(vy) * k);
        const bool interior = i > 0 && j > 0 && k > 0 && i < vx - 1 && j < vy - 1 && k < vz - 1;
        const std::uint32_t ijk[3] = {i, j, k};
        for (int a = 0; a < 3; ++a)
          xyz[3 * v + a] = double(ijk[a]) + (interior ? jitter * (2 * rng.uniform() - 1) : 0.0);
      }
  // The 6 tets of a cube: paths 000 -> 111 along the axes in every order (x, y, z unit
  // steps), all containing the main diagonal; orientation fixed by the permutation parity.
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  const bool odd[6] = {false, true, true, false, false, true};
  tets.clear();
  tets.reserve(std::size_t(cx) * cy * cz * 24);
  for (int k = 0; k < cz; ++k)
    for (int j = 0; j < cy; ++j)
      for (int i = 0; i < cx; ++i)
        for (int t = 0; t < 6; ++t) {
          int c[3] = {i, j, k};
          std::uint32_t v[4];
          v[0] = std::uint32_t(c[0] + vx * (c[1] + vy * c[2]));
          for (int s = 0; s < 3; ++s) {
            ++c[perms[t][s]];
            v[s + 1] = std::uint32_t(c[0] + vx * (c[1] + vy * c[2]));
          }
          if (odd[t]) std::swap(v[2], v[3]);
          tets.insert(tets.end(), v, v + 4);
        }
}

}  // namespace vseg::cluster
