// Tests of src/cluster/graph_builders: grid n-links, binary grid cuts, tet face adjacency.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "cluster/alpha_expansion.hpp"
#include "cluster/graph_builders.hpp"
#include "cluster/maxflow.hpp"
#include "cluster/samples.hpp"
#include "core/error.hpp"
#include "core/mesh.hpp"
#include "delaunay/triangulation.hpp"

using namespace vseg;
using namespace vseg::cluster;

TEST_CASE("grid_nlinks: edge counts for 6 and 26 connectivity, weights with anisotropic spacing") {
  const std::int64_t nx = 5, ny = 4, nz = 3;
  std::vector<float> I(nx * ny * nz);
  for (std::size_t p = 0; p < I.size(); ++p) I[p] = float(p % 7);
  EdgeList e6 = grid_nlinks({nx, ny, nz}, {1, 1, 1}, I.data(), GridConnectivity::six, 1.0);
  CHECK(e6.size() == std::size_t((nx - 1) * ny * nz + nx * (ny - 1) * nz + nx * ny * (nz - 1)));
  std::size_t want26 = 0;
  for (int dk = -1; dk <= 1; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di)
        if (di || dj || dk) want26 += std::size_t((nx - std::abs(di)) * (ny - std::abs(dj)) * (nz - std::abs(dk)));
  EdgeList e26 = grid_nlinks({nx, ny, nz}, {1, 1, 1}, I.data(), GridConnectivity::twenty_six, 1.0);
  CHECK(e26.size() == want26 / 2);
  // Anisotropic spacing and the exp term, checked on every 26-edge.
  const double sp[3] = {0.5, 0.7, 1.25}, sigma = 2.0, lambda = 3.0;
  EdgeList ea = grid_nlinks({nx, ny, nz}, {sp[0], sp[1], sp[2]}, I.data(), GridConnectivity::twenty_six, sigma, lambda);
  for (std::size_t k = 0; k < ea.size(); ++k) {
    std::int64_t p = ea.u[k], q = ea.v[k];
    std::int64_t d[3] = {q % nx - p % nx, (q / nx) % ny - (p / nx) % ny, q / (nx * ny) - p / (nx * ny)};
    REQUIRE(std::max({std::abs(d[0]), std::abs(d[1]), std::abs(d[2])}) == 1);
    double dist = std::sqrt(std::pow(d[0] * sp[0], 2) + std::pow(d[1] * sp[1], 2) + std::pow(d[2] * sp[2], 2));
    double di = I[p] - I[q];
    REQUIRE(ea.w[k] == doctest::Approx(lambda * std::exp(-di * di / (2 * sigma * sigma)) / dist));
  }
}

TEST_CASE("grid_binary_cut: min-cut energy equals the brute-force optimum on a 3x3x2 grid") {
  SplitMix64 rng(6);
  for (int it = 0; it < 3; ++it) {
    CAPTURE(it);
    const std::uint32_t n = 18;
    std::vector<float> I(n);
    std::vector<double> D(2 * n);
    for (std::uint32_t p = 0; p < n; ++p) {
      I[p] = float(rng.uniform());
      D[2 * p] = 3 * rng.uniform();
      D[2 * p + 1] = 3 * rng.uniform();
    }
    BinaryCut b = grid_binary_cut({3, 3, 2}, {1, 1, 2}, I.data(), D.data(), GridConnectivity::twenty_six, 0.5, 1.5);
    MaxFlow<double> g;
    load_binary_cut(b, g);
    double flow = g.solve();
    std::vector<std::uint32_t> lab(n);
    for (std::uint32_t p = 0; p < n; ++p) lab[p] = g.source_side(p) ? 0 : 1;
    double base = 0;
    for (std::uint32_t p = 0; p < n; ++p) base += std::min(D[2 * p], D[2 * p + 1]);
    const double e = labelling_energy(n, 2, D.data(), b.nlinks, nullptr, lab.data());
    CHECK(e == doctest::Approx(base + flow));
    double best = 1e300;
    for (std::uint32_t mask = 0; mask < (1u << n); ++mask) {
      for (std::uint32_t p = 0; p < n; ++p) lab[p] = (mask >> p) & 1;
      best = std::min(best, labelling_energy(n, 2, D.data(), b.nlinks, nullptr, lab.data()));
    }
    CHECK(e == doctest::Approx(best));
  }
}

TEST_CASE("tet_face_adjacency: Kuhn mesh is positive, glued symmetrically, with the right boundary") {
  const int cx = 4, cy = 3, cz = 5;
  std::vector<double> xyz;
  std::vector<std::uint32_t> tets;
  kuhn_tet_mesh(cx, cy, cz, 0.15, 7, xyz, tets);
  const std::uint32_t nt = std::uint32_t(tets.size() / 4);
  CHECK(nt == 6u * cx * cy * cz);
  double vol = 0;
  for (std::uint32_t t = 0; t < nt; ++t) {
    const double* p[4];
    for (int i = 0; i < 4; ++i) p[i] = &xyz[3 * tets[4 * t + i]];
    double a[3], b[3], c[3];
    for (int k = 0; k < 3; ++k) a[k] = p[1][k] - p[0][k], b[k] = p[2][k] - p[0][k], c[k] = p[3][k] - p[0][k];
    double det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
    REQUIRE(det > 0);
    vol += det / 6;
  }
  CHECK(vol == doctest::Approx(double(cx * cy * cz)));
  std::vector<std::uint32_t> adj = tet_face_adjacency(tets.data(), nt);
  std::size_t boundary = 0;
  for (std::uint32_t r = 0; r < 4 * nt; ++r) {
    if (adj[r] == kNoFace) {
      ++boundary;
      continue;
    }
    REQUIRE(adj[adj[r]] == r);
    REQUIRE((adj[r] >> 2) != (r >> 2));
    // The shared face has the same vertex set: the opposite corners are not in the other tet.
    std::uint32_t t = r >> 2, u = adj[r] >> 2;
    std::uint32_t opp_t = tets[r], opp_u = tets[adj[r]];
    for (int i = 0; i < 4; ++i) REQUIRE(tets[4 * u + i] != opp_t);
    for (int i = 0; i < 4; ++i) REQUIRE(tets[4 * t + i] != opp_u);
  }
  CHECK(boundary == std::size_t(4 * (cx * cy + cy * cz + cx * cz)));
  // A triangle shared three times is rejected.
  std::vector<std::uint32_t> bad{0, 1, 2, 3, 0, 1, 2, 4, 0, 1, 2, 5};
  CHECK_THROWS_AS(tet_face_adjacency(bad.data(), 3), Error);
}

TEST_CASE("adjacency_nlinks: graph cut on a tet face-adjacency graph separates two regions") {
  const int c = 8;
  std::vector<double> xyz;
  std::vector<std::uint32_t> tets;
  kuhn_tet_mesh(c, c, c, 0.1, 3, xyz, tets);
  const std::uint32_t nt = std::uint32_t(tets.size() / 4);
  std::vector<std::uint32_t> adj = tet_face_adjacency(tets.data(), nt), off, nb;
  face_adjacency_csr(adj.data(), nt, off, nb);
  CHECK(off.back() == nb.size());
  // Feature: mean intensity of a ball (1) in background (0) plus noise; truth by centroid.
  SplitMix64 rng(8);
  std::vector<double> feat(nt);
  std::vector<int> truth(nt);
  for (std::uint32_t t = 0; t < nt; ++t) {
    double g[3] = {0, 0, 0};
    for (int i = 0; i < 4; ++i)
      for (int k = 0; k < 3; ++k) g[k] += xyz[3 * tets[4 * t + i] + k] / 4;
    double r = std::sqrt(std::pow(g[0] - 4, 2) + std::pow(g[1] - 4, 2) + std::pow(g[2] - 4, 2));
    truth[t] = r < 2.5 ? 0 : 1;
    feat[t] = (truth[t] == 0 ? 1.0 : 0.0) + 0.4 * std::sqrt(-2 * std::log(1 - rng.uniform())) * std::cos(6.283185307 * rng.uniform());
  }
  EdgeList e = adjacency_nlinks(nt, off.data(), nb.data(), feat.data(), 1, 0.6, 1.0);
  CHECK(e.size() == nb.size() / 2);
  MaxFlow<double> g(nt);
  int raw_ok = 0;
  for (std::uint32_t t = 0; t < nt; ++t) {
    double d0 = (feat[t] - 1) * (feat[t] - 1), d1 = feat[t] * feat[t];
    raw_ok += (d0 < d1 ? 0 : 1) == truth[t];
    g.add_tweights(t, d1, d0);
  }
  for (std::size_t k = 0; k < e.size(); ++k) g.add_edge(e.u[k], e.v[k], e.w[k], e.w[k]);
  g.solve();
  int ok = 0;
  for (std::uint32_t t = 0; t < nt; ++t) ok += (g.source_side(t) ? 0 : 1) == truth[t];
  CAPTURE(raw_ok);
  CHECK(ok > 0.95 * nt);
  CHECK(ok > raw_ok + 0.03 * nt);
}

TEST_CASE("graph cut on the dual graph of a Delaunay triangulation separates a noisy ball") {
  // 4000 random points in a 10 mm cube; the dual graph (tets, shared faces) from our
  // sort-based tet_face_adjacency must match the triangulation's own neighbours.
  SplitMix64 rng(12);
  Points pts;
  for (int i = 0; i < 4000; ++i) pts.push_back({10 * rng.uniform(), 10 * rng.uniform(), 10 * rng.uniform()});
  Triangulation dt(pts);
  TetMesh mesh = dt.to_tet_mesh();
  const std::uint32_t nt = std::uint32_t(mesh.num_tets());
  REQUIRE(nt == dt.num_tets());
  std::vector<std::uint32_t> adj = tet_face_adjacency(mesh.tet.data(), nt), off, nb;
  std::size_t boundary = 0;
  for (auto r : adj) boundary += r == kNoFace;
  CHECK(boundary == dt.num_ghost_tets());  // every hull triangle is a boundary face
  std::size_t finite_pairs = 0;
  for (std::size_t t = 0; t < dt.num_slots(); ++t) {
    if (!dt.is_live(TetId(t)) || dt.is_ghost(TetId(t))) continue;
    for (int f = 0; f < 4; ++f) finite_pairs += !dt.is_ghost(dt.tet_adj[4 * t + f] >> 2);
  }
  face_adjacency_csr(adj.data(), nt, off, nb);
  CHECK(nb.size() == finite_pairs);
  // Features: ball of radius 3 (value 1) in 0, noise sd 0.45; t-links from likelihoods.
  std::vector<double> feat(nt);
  std::vector<int> truth(nt);
  for (std::uint32_t t = 0; t < nt; ++t) {
    double g[3] = {0, 0, 0};
    for (int i = 0; i < 4; ++i) {
      Vec3 p = mesh.points[mesh.tet[4 * t + i]];
      g[0] += p.x / 4, g[1] += p.y / 4, g[2] += p.z / 4;
    }
    truth[t] = std::hypot(g[0] - 5, g[1] - 5, g[2] - 5) < 3 ? 0 : 1;
    feat[t] = (truth[t] == 0 ? 1.0 : 0.0) + 0.45 * std::sqrt(-2 * std::log(1 - rng.uniform())) * std::cos(6.283185307 * rng.uniform());
  }
  EdgeList e = adjacency_nlinks(nt, off.data(), nb.data(), feat.data(), 1, 0.6, 1.0);
  MaxFlow<double> g(nt);
  int raw_ok = 0;
  for (std::uint32_t t = 0; t < nt; ++t) {
    double d0 = (feat[t] - 1) * (feat[t] - 1), d1 = feat[t] * feat[t];
    raw_ok += (d0 < d1 ? 0 : 1) == truth[t];
    g.add_tweights(t, d1, d0);
  }
  for (std::size_t k = 0; k < e.size(); ++k) g.add_edge(e.u[k], e.v[k], e.w[k], e.w[k]);
  g.solve();
  CHECK(g.check_trees());
  int ok = 0;
  for (std::uint32_t t = 0; t < nt; ++t) ok += (g.source_side(t) ? 0 : 1) == truth[t];
  CAPTURE(raw_ok);
  CAPTURE(nt);
  CHECK(ok > 0.93 * nt);
  CHECK(ok > raw_ok + 0.03 * nt);
}
