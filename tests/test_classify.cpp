// Tests of the mesh segmentation (src/classify, thesis §5.3): per-tet features against a
// brute-force voxel scan, the tet face graph against a slow builder, α-expansion over the
// max-flow layout against the edge-list version and exhaustive search, the merging order of
// eq. 5.2 on a hand-built region graph, the surface filters, and segment_mesh on a
// two-material block (tissues, label volume geometry on an oblique anisotropic grid, closed
// oriented surfaces).
#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <limits>
#include <filesystem>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "classify/merge.hpp"
#include "classify/segment_mesh.hpp"
#include "classify/tet_classify.hpp"
#include "classify/tet_features.hpp"
#include "classify/tet_graph.hpp"
#include "cluster/alpha_expansion.hpp"
#include "core/error.hpp"
#include "delaunay/quality.hpp"
#include "delaunay/triangulation.hpp"
#include "io/mesh_io.hpp"
#include "mesh/region_surface.hpp"
#include "mesh/rasterize.hpp"
#include "mesh/tet_adjacency.hpp"
#include "surface/mesh_topology.hpp"
#include "surface/surface_filters.hpp"
#include "scratch_dir.hpp"

using namespace vseg;

namespace {

// Delaunay mesh of the box corners and random points, in world mm of grid g.
TetMesh random_box_mesh(const Grid& g, std::size_t n_inside, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Points p;
  const double hx = double(g.dims[0] - 1), hy = double(g.dims[1] - 1), hz = double(g.dims[2] - 1);
  for (int c = 0; c < 8; ++c) p.push_back(g.index_to_world({c & 1 ? hx : 0, c & 2 ? hy : 0, c & 4 ? hz : 0}));
  for (std::size_t n = 0; n < n_inside; ++n) p.push_back(g.index_to_world({u(rng) * hx, u(rng) * hy, u(rng) * hz}));
  return Triangulation(p).to_tet_mesh();
}

Volume<float> random_image(const Grid& g, std::uint64_t seed) {
  Volume<float> v(g);
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> n(100, 30);
  for (float& x : v.data) x = n(rng);
  return v;
}

// The path graph 0 - 1 - ... - (n-1) in the max-flow layout (unit weights): arc 2e goes from
// e to e + 1, arc 2e + 1 back; each node's arcs in arc order.
// The graph of n nodes and the given edges (u, v), in the layout of the tet face graph:
// arc 2e runs u -> v, arc 2e + 1 runs v -> u.
cluster::PairedGraph edge_graph(std::uint32_t n, const std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges) {
  cluster::PairedGraph g;
  g.n = n;
  std::vector<std::vector<std::uint32_t>> arcs(n);
  for (const auto& [u, v] : edges) {
    arcs[u].push_back(std::uint32_t(g.head.size()));
    g.head.push_back(v);
    arcs[v].push_back(std::uint32_t(g.head.size()));
    g.head.push_back(u);
    g.w.push_back(1);
  }
  g.first = {0};
  for (std::uint32_t v = 0; v < n; ++v) {
    g.out.insert(g.out.end(), arcs[v].begin(), arcs[v].end());
    g.first.push_back(std::uint32_t(g.out.size()));
  }
  return g;
}

// A path 0 - 1 - ... - n-1.
cluster::PairedGraph chain_graph(std::uint32_t n) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> e;
  for (std::uint32_t v = 0; v + 1 < n; ++v) e.emplace_back(v, v + 1);
  return edge_graph(n, e);
}

}  // namespace

TEST_CASE("tet features: count, mean, variance, min, max equal a brute-force scan of every voxel") {
  Grid g;
  g.dims = {9, 8, 7};
  g.spacing = {1.0, 0.7, 1.3};
  g.origin = {-3, 2, 5};
  const TetMesh mesh = random_box_mesh(g, 40, 7);
  const Volume<float> img = random_image(g, 3);
  const TetVoxels tv = rasterize(mesh, g);
  const TetFeatures f = tet_features(tv, img, mesh, 3);
  // Twin: every voxel centre against every tet with the rasteriser's rule, two-pass moments.
  const std::vector<double> ijk = index_coordinates(mesh.points, g);
  std::vector<std::vector<double>> vals(mesh.num_tets());
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i)
        for (std::size_t t = 0; t < mesh.num_tets(); ++t) {
          const std::uint32_t* c = &mesh.tet[4 * t];
          if (voxel_in_tet(&ijk[3 * c[0]], &ijk[3 * c[1]], &ijk[3 * c[2]], &ijk[3 * c[3]], i, j, k, g.dims))
            vals[t].push_back(double(img.data[g.index(i, j, k)]));
        }
  std::size_t total = 0, small = 0;
  for (std::size_t t = 0; t < mesh.num_tets(); ++t) {
    CAPTURE(t);
    const std::vector<double>& v = vals[t];
    REQUIRE(f.count[t] == v.size());
    total += v.size();
    small += v.size() < 3;
    CHECK(bool(f.small[t]) == (v.size() < 3));
    if (v.empty()) {
      const std::uint32_t* c = &mesh.tet[4 * t];
      const Vec3 centroid = (mesh.points[c[0]] + mesh.points[c[1]] + mesh.points[c[2]] + mesh.points[c[3]]) * 0.25;
      CHECK(f.mean[t] == doctest::Approx(sample_trilinear(img, centroid)).epsilon(1e-12));
      CHECK(f.variance[t] == 0);
      continue;
    }
    double mu = 0;
    for (double x : v) mu += x;
    mu /= double(v.size());
    double var = 0;
    for (double x : v) var += (x - mu) * (x - mu);
    var /= double(v.size());
    CHECK(f.mean[t] == doctest::Approx(mu).epsilon(1e-12));
    CHECK(f.variance[t] == doctest::Approx(var).epsilon(1e-9).scale(1e-9));
    CHECK(f.min[t] == *std::min_element(v.begin(), v.end()));
    CHECK(f.max[t] == *std::max_element(v.begin(), v.end()));
  }
  CHECK(total == g.num_voxels());
  CHECK(f.num_small == small);
  CHECK_THROWS_AS(tet_features(tv, img, mesh, 0), Error);
}

TEST_CASE("tet features: the trilinear sample is exact at voxel centres and linear in between") {
  Grid g;
  g.dims = {4, 3, 2};
  g.spacing = {2, 1, 0.5};
  Volume<float> v(g);
  for (std::int64_t k = 0; k < 2; ++k)
    for (std::int64_t j = 0; j < 3; ++j)
      for (std::int64_t i = 0; i < 4; ++i) v.data[g.index(i, j, k)] = float(3 * i - 2 * j + 5 * k);
  CHECK(sample_trilinear(v, g.index_to_world({2, 1, 1})) == doctest::Approx(6 - 2 + 5));
  CHECK(sample_trilinear(v, g.index_to_world({1.5, 0.25, 0.5})) == doctest::Approx(4.5 - 0.5 + 2.5));
  CHECK(sample_trilinear(v, g.index_to_world({-4, 0, 0})) == doctest::Approx(0));  // clamped
}

TEST_CASE("tet graph: the max-flow layout lists every interior face once, both arcs, areas and faces") {
  Grid g;
  g.dims = {6, 6, 6};
  const TetMesh mesh = random_box_mesh(g, 80, 11);
  const TetAdjacency adj = tet_adjacency(mesh);
  const TetGraph tg = tet_face_graph(mesh, adj);
  const cluster::PairedGraph& pg = tg.graph;
  CHECK(pg.num_edges() == adj.interior_faces);
  // Slow twin: every (t, i) with neighbour t' > t, in order.
  std::size_t e = 0;
  for (std::size_t t = 0; t < mesh.num_tets(); ++t)
    for (int i = 0; i < 4; ++i) {
      const std::int32_t o = adj(t, i);
      if (o <= std::int32_t(t)) continue;
      REQUIRE(e < pg.num_edges());
      CHECK(pg.edge_u(e) == t);
      CHECK(pg.edge_v(e) == std::uint32_t(o));
      CHECK(tg.face[e] == 4 * t + std::size_t(i));
      const std::uint32_t* c = &mesh.tet[4 * t];
      const Vec3 a = mesh.points[c[kTetFace[i][0]]], b = mesh.points[c[kTetFace[i][1]]],
                 d = mesh.points[c[kTetFace[i][2]]];
      CHECK(tg.area[e] == doctest::Approx(0.5 * norm(cross(b - a, d - a))));
      ++e;
    }
  CHECK(e == pg.num_edges());
  // out: node t's arcs in face order, each leaving t, heads its neighbours.
  for (std::size_t t = 0; t < mesh.num_tets(); ++t) {
    std::vector<std::uint32_t> heads;
    for (std::uint32_t k = pg.first[t]; k < pg.first[t + 1]; ++k) {
      const std::uint32_t a = pg.out[k];
      CHECK(pg.head[a ^ 1] == t);
      heads.push_back(pg.head[a]);
    }
    std::vector<std::uint32_t> want;
    for (int i = 0; i < 4; ++i)
      if (adj(t, i) >= 0) want.push_back(std::uint32_t(adj(t, i)));
    CHECK(heads == want);
  }
  // The same arrays for 1 and 2 threads.
  omp_set_num_threads(1);
  const TetGraph one = tet_face_graph(mesh, adj);
  omp_set_num_threads(2);
  CHECK(one.graph.out == pg.out);
  CHECK(one.graph.head == pg.head);
}

TEST_CASE("alpha expansion over the max-flow layout: each move optimal, energy never above the edge-list version's") {
  // A 3 x 4 grid graph, 3 labels, Potts: small enough for exhaustive search (3^12).
  const std::uint32_t n = 12;
  const int L = 3;
  cluster::PairedGraph g;
  g.n = n;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  for (std::uint32_t y = 0; y < 3; ++y)
    for (std::uint32_t x = 0; x < 4; ++x) {
      const std::uint32_t p = y * 4 + x;
      if (x + 1 < 4) edges.emplace_back(p, p + 1);
      if (y + 1 < 3) edges.emplace_back(p, p + 4);
    }
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::vector<std::uint32_t>> out(n);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    g.head.push_back(edges[e].second);
    g.head.push_back(edges[e].first);
    g.w.push_back(0.2 + u(rng));
    out[edges[e].first].push_back(std::uint32_t(2 * e));
    out[edges[e].second].push_back(std::uint32_t(2 * e + 1));
  }
  g.first.push_back(0);
  for (std::uint32_t p = 0; p < n; ++p) {
    g.out.insert(g.out.end(), out[p].begin(), out[p].end());
    g.first.push_back(std::uint32_t(g.out.size()));
  }
  cluster::EdgeList el;
  for (std::size_t e = 0; e < edges.size(); ++e) el.push(edges[e].first, edges[e].second, g.w[e]);
  std::vector<double> D(n * L);
  for (double& d : D) d = 3 * u(rng);
  const cluster::AlphaExpansionResult a = cluster::alpha_expansion(g, L, D.data(), nullptr, {});
  const cluster::AlphaExpansionResult b = cluster::alpha_expansion(n, L, D.data(), el, nullptr, {});
  CHECK(a.energy == doctest::Approx(cluster::labelling_energy(g, L, D.data(), nullptr, a.labels.data())));
  CHECK(a.energy == doctest::Approx(b.energy));
  // Exhaustive optimum; α-expansion is within 2x for Potts and here (a tiny grid) exact.
  double best = 1e300;
  std::vector<std::uint32_t> f(n);
  for (std::uint32_t code = 0; code < 531441; ++code) {
    std::uint32_t c = code;
    for (std::uint32_t p = 0; p < n; ++p) f[p] = c % 3, c /= 3;
    best = std::min(best, cluster::labelling_energy(g, L, D.data(), nullptr, f.data()));
  }
  CHECK(a.energy <= 2 * best + 1e-9);
  CHECK(a.energy >= best - 1e-9);
}

TEST_CASE("maxflow: assign_graph + set_edge_capacity + reset_capacities give the flows of add_edge") {
  // Two solves on one topology with different capacities, against fresh add_edge graphs.
  std::vector<std::uint32_t> first{0, 2, 4, 6, 8}, out{0, 2, 1, 4, 3, 6, 5, 7}, head{1, 0, 2, 0, 2, 1, 3, 2};
  // edges: 0: 0-1, 1: 0-2, 2: 1-2, 3: 2-3 (arcs 2e: u -> v)
  head = {1, 0, 2, 0, 2, 1, 3, 2};
  out = {0, 2, 1, 4, 3, 5, 6, 7};
  first = {0, 2, 4, 7, 8};
  cluster::MaxFlow<double> g;
  g.assign_graph(first, out, head);
  for (int round = 0; round < 2; ++round) {
    const double c[4] = {round ? 1.0 : 3.0, 2.0, round ? 4.0 : 1.0, 2.5};
    if (round) g.reset_capacities();
    cluster::MaxFlow<double> ref(4);
    const std::uint32_t eu[4] = {0, 0, 1, 2}, ev[4] = {1, 2, 2, 3};
    for (std::uint32_t e = 0; e < 4; ++e) {
      g.set_edge_capacity(e, c[e], c[e]);
      ref.add_edge(eu[e], ev[e], c[e], c[e]);
    }
    g.add_tweights(0, 5, 0);
    ref.add_tweights(0, 5, 0);
    g.add_tweights(3, 0, 5);
    ref.add_tweights(3, 0, 5);
    CHECK(g.solve() == doctest::Approx(ref.solve()));
    for (std::uint32_t p = 0; p < 4; ++p) CHECK(g.source_side(p) == ref.source_side(p));
    CHECK(g.check_trees());
  }
  CHECK_THROWS_AS(g.set_edge_capacity(0, 1, 1), Error);  // solved: reset first
  std::vector<std::uint32_t> bad_out = out;
  std::swap(bad_out[0], bad_out[2]);  // arc 1 listed under node 0: its tail is node 1
  CHECK_THROWS_AS(g.assign_graph(first, bad_out, head), Error);
  bad_out = out;
  bad_out[1] = bad_out[0];  // node 0 lists arc 0 twice and arc 2 not at all
  CHECK_THROWS_AS(g.assign_graph(first, bad_out, head), Error);
  std::vector<std::uint32_t> bad_head = head;
  bad_head[6] = 4;  // arc 6 (2 -> 3) to a node that does not exist
  CHECK_THROWS_AS(g.assign_graph(first, out, bad_head), Error);
  std::vector<std::uint32_t> bad_first = first;
  bad_first[1] = 5, bad_first[2] = 4;  // not ascending
  CHECK_THROWS_AS(g.assign_graph(bad_first, out, head), Error);
  // The overload that takes `out` over builds the same graph.
  cluster::MaxFlow<double> moved;
  moved.assign_graph(first, UninitVector<std::uint32_t>(out.begin(), out.end()), head);
  for (std::uint32_t e = 0; e < 4; ++e) moved.set_edge_capacity(e, 1.0 + e, 2.0);
  cluster::MaxFlow<double> copied;
  copied.assign_graph(first, out, head);
  for (std::uint32_t e = 0; e < 4; ++e) copied.set_edge_capacity(e, 1.0 + e, 2.0);
  moved.add_tweights(0, 5, 0), copied.add_tweights(0, 5, 0);
  moved.add_tweights(3, 0, 5), copied.add_tweights(3, 0, 5);
  CHECK(moved.solve() == copied.solve());
}

TEST_CASE("maxflow: assign_graph checks a node of high degree (the sorted path) as one of low degree") {
  // A star: node 0 joined to 1..40, so node 0 lists 40 arcs (above the pairwise-check limit).
  const std::uint32_t k = 40;
  std::vector<std::uint32_t> head, first{0}, out;
  for (std::uint32_t j = 1; j <= k; ++j) head.push_back(j), head.push_back(0);  // edge j-1: 0 -> j
  for (std::uint32_t j = 0; j < k; ++j) out.push_back(2 * j);
  first.push_back(k);
  for (std::uint32_t j = 0; j < k; ++j) out.push_back(2 * j + 1), first.push_back(std::uint32_t(out.size()));
  cluster::MaxFlow<double> g;
  g.assign_graph(first, out, head);
  for (std::uint32_t e = 0; e < k; ++e) g.set_edge_capacity(e, 1, 1);
  g.add_tweights(0, 100, 0);
  for (std::uint32_t j = 1; j <= k; ++j) g.add_tweights(j, 0, 1);
  CHECK(g.solve() == doctest::Approx(double(k)));
  std::vector<std::uint32_t> bad = out;
  bad[17] = bad[3];  // arc 6 twice in node 0's list, arc 34 missing
  CHECK_THROWS_AS(g.assign_graph(first, bad, head), Error);
}

TEST_CASE("merge: eq. 5.2 merges the pair of largest C first, pools moments exactly, stops by count and ratio") {
  // Moments pooling against a direct computation.
  const std::vector<double> a{1, 2, 4}, b{10, 11};
  Moments ma{3, 7.0 / 3, 0}, mb{2, 10.5, 0};
  for (double x : a) ma.m2 += (x - ma.mean) * (x - ma.mean);
  for (double x : b) mb.m2 += (x - mb.mean) * (x - mb.mean);
  const Moments mab = pool(ma, mb);
  double mean = 0;
  for (double x : a) mean += x;
  for (double x : b) mean += x;
  mean /= 5;
  double m2 = 0;
  for (double x : a) m2 += (x - mean) * (x - mean);
  for (double x : b) m2 += (x - mean) * (x - mean);
  CHECK(mab.n == 5);
  CHECK(mab.mean == doctest::Approx(mean));
  CHECK(mab.m2 == doctest::Approx(m2));
  CHECK(merge_criterion(ma, mb, 5) == doctest::Approx(5.0 / 6 * std::exp(-(10.5 - 7.0 / 3) * (10.5 - 7.0 / 3) / 50)));

  // A chain of 5 "tets" (one region each, classes all different): 0 - 1 - 2 - 3 - 4.
  TetFeatures f;
  const double means[5] = {0, 10, 100, 104, 300};
  const std::uint32_t counts[5] = {50, 50, 40, 60, 50};
  for (int t = 0; t < 5; ++t) {
    f.count.push_back(counts[t]);
    f.mean.push_back(means[t]);
    f.variance.push_back(16);
    f.min.push_back(means[t] - 4);
    f.max.push_back(means[t] + 4);
    f.volume_voxels.push_back(counts[t]);
    f.small.push_back(0);
  }
  cluster::PairedGraph g = chain_graph(5);
  const std::vector<std::int32_t> cls{0, 1, 2, 3, 4};
  MergeParams p;
  p.rho = 50;
  p.min_s_mu = 0;
  p.min_s_sigma = 0;
  p.min_region_voxels = 1;
  p.regions = 3;
  const MergeResult r3 = merge_regions(f, g, cls, p);
  // C(2,3) = (100/2400) e^{-16/5000} ~ 0.0415 > C(0,1) = (100/2500) e^{-100/5000} ~ 0.0392: {2,3} first, then {0,1}.
  REQUIRE(r3.num_regions() == 3);
  CHECK(r3.merge_c.size() == 2);
  CHECK(r3.merge_c[0] > r3.merge_c[1]);
  CHECK(r3.region[2] == r3.region[3]);
  CHECK(r3.region[0] == r3.region[1]);
  CHECK(r3.region[0] != r3.region[2]);
  CHECK(r3.region == std::vector<std::int32_t>{0, 0, 1, 1, 2});  // numbered by increasing mean
  CHECK(r3.mean[1] == doctest::Approx((40 * 100 + 60 * 104) / 100.0));
  CHECK(r3.stop == "count");
  p.regions = 4;
  const MergeResult r4 = merge_regions(f, g, cls, p);
  CHECK(r4.num_regions() == 4);
  CHECK(r4.region[2] == r4.region[3]);
  // Ratio: after {2,3} and {0,1} the next pair, {01, 23} (means 5 and 102.4), has C lower by
  // more than 2.5x (e^{-1.9}): the criterion stops there.
  p.regions = 0;
  p.stop_ratio = 2.5;
  const MergeResult rr = merge_regions(f, g, cls, p);
  CHECK(rr.num_regions() == 3);
  CHECK(rr.stop == "ratio");
  // Gates: with S_sigma >= 0.8 none of these pairs of different means may merge.
  p.min_s_sigma = 0.8;
  const MergeResult rg = merge_regions(f, g, cls, p);
  CHECK(rg.num_regions() == 5);
  CHECK(rg.stop == "gates");
  CHECK(rg.merges_ungated == 0);
  // A requested count is reached past the gates (step 3): the smallest region first, into its
  // neighbour of closest mean. Region 2 (40 voxels, mean 100) joins 3 (mean 104), not 1 (mean
  // 10); then of the three of 50 voxels the smallest id, 0, joins its only neighbour, 1.
  p.regions = 3;
  const MergeResult rf = merge_regions(f, g, cls, p);
  CHECK(rf.num_regions() == 3);
  CHECK(rf.stop == "count");
  CHECK(rf.merges_ungated == 2);
  CHECK(rf.region == std::vector<std::int32_t>{0, 0, 1, 1, 2});
  // Two regions touching nothing cannot be merged: the count is not reached, and says so.
  const cluster::PairedGraph apart = edge_graph(5, {{0, 1}, {1, 2}, {3, 4}});
  p.regions = 1;
  const MergeResult ra = merge_regions(f, apart, cls, p);
  CHECK(ra.num_regions() == 2);
  CHECK(ra.stop == "no adjacent pair");
  CHECK(ra.region == std::vector<std::int32_t>{0, 0, 0, 1, 1});
}

TEST_CASE("merge: a small tet joins the neighbour of closest mean, not the smallest one") {
  // 0 (big, class 0, mean 0, 10000 voxels) - 1 (small, mean 0.3) - 2 (class 1, mean 1, 10 voxels):
  // by eq. 5.2's C the tet would join region 2 (the size factor 1/N dominates, and with rho
  // 500 on values of 0..1 S_mu is ~1 for both); by the closest mean it joins region 0.
  TetFeatures f;
  const double means[3] = {0, 0.3, 1};
  const std::uint32_t counts[3] = {10000, 1, 10};
  for (int t = 0; t < 3; ++t) {
    f.count.push_back(counts[t]);
    f.mean.push_back(means[t]);
    f.variance.push_back(t == 1 ? 0 : 0.01);
    f.min.push_back(means[t]);
    f.max.push_back(means[t]);
    f.volume_voxels.push_back(counts[t]);
    f.small.push_back(counts[t] < 2);
  }
  cluster::PairedGraph g = chain_graph(3);
  MergeParams p;  // rho 500
  p.min_s_sigma = 1.1;  // no classified merges: the two segments stay apart
  const MergeResult r = merge_regions(f, g, {0, 0, 1}, p);
  CHECK(r.unclassified == 1);
  CHECK(r.merges_unclassified == 1);
  REQUIRE(r.num_regions() == 2);
  CHECK(r.region == std::vector<std::int32_t>{0, 0, 1});
}

TEST_CASE("merge: small tets join the adjacent segment of closest mean, through chains of small tets") {
  // 0 (big, class 0, mean 0) - 1 (small, 90) - 2 (small, 95) - 3 (big, class 1, mean 100).
  TetFeatures f;
  const double means[4] = {0, 90, 95, 100};
  const std::uint32_t counts[4] = {100, 0, 1, 100};
  for (int t = 0; t < 4; ++t) {
    f.count.push_back(counts[t]);
    f.mean.push_back(means[t]);
    f.variance.push_back(t == 0 || t == 3 ? 25 : 0);
    f.min.push_back(means[t]);
    f.max.push_back(means[t]);
    f.volume_voxels.push_back(counts[t] ? counts[t] : 0.5);
    f.small.push_back(counts[t] < 2);
  }
  cluster::PairedGraph g = chain_graph(4);
  MergeParams p;
  p.rho = 50;
  const MergeResult r = merge_regions(f, g, {0, 0, 1, 1}, p);
  CHECK(r.unclassified == 2);
  CHECK(r.merges_unclassified == 2);
  CHECK(r.num_regions() == 2);
  // Tet 2 joins 3 (mean 95 vs 100); then tet 1, now between 0 and {2,3} (core mean 100), joins {2,3}.
  CHECK(r.region == std::vector<std::int32_t>{0, 1, 1, 1});
}

namespace {

// Tets with the given means and counts, one region each; unclassified where `single`.
TetFeatures merge_features(const std::vector<double>& means, const std::vector<std::uint32_t>& counts,
                           const std::vector<std::uint8_t>& single) {
  TetFeatures f;
  for (std::size_t t = 0; t < means.size(); ++t) {
    f.count.push_back(counts[t]);
    f.mean.push_back(means[t]);
    f.variance.push_back(single[t] ? 0 : 1);
    f.min.push_back(means[t]);
    f.max.push_back(means[t]);
    f.volume_voxels.push_back(counts[t]);
    f.small.push_back(single[t]);
  }
  return f;
}

}  // namespace

TEST_CASE("merge: unclassified tets are judged against a segment's own mean, not the mean it has after absorbing others") {
  // A (class 0, mean 0, 10 voxels), B (class 1, mean 100, 10 voxels); u1 (mean 20, 100
  // voxels) touches A only, u2 (mean 55) touches A and B. u1 joins A first (closest pair),
  // which pulls A's mean to 18.2: against that mean u2 would join A (36.8 < 45), against
  // A's own tets' mean 0 it joins B (45 < 55), the tissue it is nearer to.
  const TetFeatures f = merge_features({0, 20, 55, 100}, {10, 100, 1, 10}, {0, 1, 1, 0});
  const cluster::PairedGraph g = edge_graph(4, {{0, 1}, {0, 2}, {2, 3}});
  MergeParams p;
  p.min_s_sigma = 1.1;  // the two segments stay apart
  const MergeResult r = merge_regions(f, g, {0, 0, 0, 1}, p);
  CHECK(r.merges_unclassified == 2);
  REQUIRE(r.num_regions() == 2);
  CHECK(r.region == std::vector<std::int32_t>{0, 0, 1, 1});
  CHECK(r.mean[0] == doctest::Approx(2000.0 / 110));  // the statistics still pool every voxel
}

TEST_CASE("merge: a mixed tet with voxel values joins the segment that fits most of its voxels (L1), not the closest mean") {
  // A (mean 0) - m - B (mean 70); m holds voxels 0, 0, 0, 100, 100: mean 40, nearer B's 70
  // than A's 0, but three of its five voxels are A's. Mean absolute deviation: 40 from A,
  // 54 from B: it joins A. Without the values it joins B by the mean.
  const TetFeatures f = merge_features({0, 40, 70}, {10, 5, 10}, {0, 1, 0});
  const cluster::PairedGraph g = chain_graph(3);
  MergeParams p;
  p.min_s_sigma = 1.1;
  const std::vector<std::uint8_t> mixed{0, 1, 0};
  TetValues v;
  v.begin = {0, 0, 5, 5};
  v.value = {0, 0, 0, 100, 100};
  const MergeResult with = merge_regions(f, g, {0, 0, 1}, p, &mixed, &v);
  CHECK(with.region == std::vector<std::int32_t>{0, 0, 1});
  const MergeResult without = merge_regions(f, g, {0, 0, 1}, p, &mixed);
  CHECK(without.region == std::vector<std::int32_t>{0, 1, 1});
  // The brute-force check of the criterion: the mean absolute deviations.
  double da = 0, db = 0;
  for (float x : v.value) da += std::fabs(x - 0.0), db += std::fabs(x - 70.0);
  CHECK(da / 5 == doctest::Approx(40));
  CHECK(db / 5 == doctest::Approx(54));
}

TEST_CASE("tet GMM: the grouped-voxel EM recovers each tissue's mean and its voxel noise from tet moments") {
  // Tets of four tissues with voxel noise 20 around -1000 (air: 3000 tets of 1 to 2000 voxels,
  // most of the weight), -90 (fat), 40 (soft: tets of 5 to 200) and 1500 (bone: 40 tets of 10
  // to 40 voxels). A tet mean's spread is 20 / sqrt(n), the within-tet variance 400 (n-1)/n:
  // the grouped EM's voxel-level model has every class at sigma 20 (within-tet variance and
  // the spread of the means pooled), and labels every tet by its tissue.
  TetFeatures f;
  std::mt19937_64 rng(11);
  auto add = [&](int count, int n_lo, int n_hi, double mu) {
    std::uniform_int_distribution<int> size(n_lo, n_hi);
    for (int i = 0; i < count; ++i) {
      const int n = size(rng);
      std::normal_distribution<double> mean_noise(0, 20 / std::sqrt(double(n)));
      const double m = mu + mean_noise(rng);
      f.count.push_back(std::uint32_t(n));
      f.mean.push_back(m);
      f.variance.push_back(400.0 * (n - 1) / n);
      f.min.push_back(m - 40);
      f.max.push_back(m + 40);
      f.volume_voxels.push_back(n);
      f.small.push_back(0);
    }
  };
  add(3000, 1, 2000, -1000);
  add(400, 5, 200, -90);
  add(600, 5, 200, 40);
  add(40, 10, 40, 1500);
  TetClassifyParams p;
  p.method = TetMethod::gmm;
  p.classes = 4;
  p.max_fit_std = 1;  // every tet is fitted
  p.fit_min_voxels = 1;
  const TetClassification g = classify_tets(f, nullptr, p);
  REQUIRE(g.class_mean.size() == 4);
  const double mu[4] = {-1000, -90, 40, 1500};
  for (int k = 0; k < 4; ++k) {
    CHECK(g.class_mean[std::size_t(k)] == doctest::Approx(mu[k]).epsilon(0.01));
    CHECK(g.class_sigma[std::size_t(k)] == doctest::Approx(20).epsilon(0.05));
  }
  double wsum = 0;
  for (double w : g.class_weight) wsum += w;
  CHECK(wsum == doctest::Approx(1));
  CHECK(g.class_weight[3] < 1e-3);  // bone: ~1000 of ~3.1M voxels
  for (std::size_t t = 0; t < f.num_tets(); ++t) CHECK(g.cls[t] == (t < 3000 ? 0 : t < 3400 ? 1 : t < 4000 ? 2 : 3));
}

TEST_CASE("surface filters: small shells go, spikes are flattened, the rest stays closed and oriented") {
  // Two closed tets (an octahedron-free check): a big one and a tiny one far away.
  TriMesh m;
  auto add_tet = [&](Vec3 o, double s) {
    const std::uint32_t b = std::uint32_t(m.num_points());
    m.points.push_back(o);
    m.points.push_back(o + Vec3{s, 0, 0});
    m.points.push_back(o + Vec3{0, s, 0});
    m.points.push_back(o + Vec3{0, 0, s});
    const std::uint32_t f[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
    for (const auto& t : f) m.tri.insert(m.tri.end(), {b + t[0], b + t[1], b + t[2]});
  };
  add_tet({0, 0, 0}, 10);   // volume 1000/6
  add_tet({50, 0, 0}, 1);   // volume 1/6
  REQUIRE(analyze_topology(m).closed_manifold());
  const PartsRemoved pr = remove_small_parts(m, 1.0);
  CHECK(pr.components_before == 2);
  CHECK(pr.components_after == 1);
  CHECK(pr.faces_removed == 4);
  CHECK(m.num_points() == 4);
  CHECK(analyze_topology(m).closed_manifold());
  CHECK(signed_volume(m) == doctest::Approx(1000.0 / 6));
  // Cone angles of the unit-corner tet: the right corner has 3 x 90 deg.
  const std::vector<double> ang = cone_angles(m);
  for (std::size_t v = 0; v < m.num_points(); ++v)
    if (norm(m.points[v]) == 0) CHECK(ang[v] == doctest::Approx(1.5 * M_PI));  // three right angles
  // A spike: a pyramid tip far above a square base (closed: base as two triangles).
  TriMesh s;
  for (Vec3 p : {Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{1, 1, 0}, Vec3{0, 1, 0}, Vec3{0.5, 0.5, 20}}) s.points.push_back(p);
  s.tri = {0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4, 0, 2, 1, 0, 3, 2};
  REQUIRE(analyze_topology(s).closed_manifold());
  CHECK(cone_angles(s)[4] < 15 * M_PI / 180);
  CHECK(remove_spikes(s, 100, 1) >= 1);
  CHECK(s.points[4].z < 20);
  CHECK(analyze_topology(s).closed_manifold());
}

TEST_CASE("segment_mesh: a two-material block on an oblique anisotropic grid gives two tissues, closed surfaces") {
  Grid g;
  g.dims = {20, 18, 16};
  g.spacing = {1.0, 0.8, 1.5};
  g.origin = {10, -5, 3};
  const double c = std::cos(0.3), s = std::sin(0.3);
  g.direction.m = {c, -s, 0, s, c, 0, 0, 0, 1};
  // Bone (1000 HU) in the middle third along x, soft tissue (40 HU) elsewhere, noise 20 HU.
  Volume<float> img(g);
  std::mt19937_64 rng(2);
  std::normal_distribution<float> noise(0, 20);
  for (std::int64_t k = 0; k < g.dims[2]; ++k)
    for (std::int64_t j = 0; j < g.dims[1]; ++j)
      for (std::int64_t i = 0; i < g.dims[0]; ++i)
        img.data[g.index(i, j, k)] = (i >= 7 && i <= 12 ? 1000.f : 40.f) + noise(rng);
  // Mesh: lattice points in index space at the bone's planes x = 6.5 and 12.5 and a grid.
  Points p;
  for (double x : {0.0, 3.0, 6.5, 9.5, 12.5, 16.0, 19.0})
    for (double y : {0.0, 4.25, 8.5, 12.75, 17.0})
      for (double z : {0.0, 5.0, 10.0, 15.0}) p.push_back(g.index_to_world({x, y, z}));
  const TetMesh mesh = Triangulation(p).to_tet_mesh();
  SegmentParams sp;
  sp.classify.classes = 2;
  sp.min_part_volume_mm3 = 1;
  for (TetMethod m : {TetMethod::fcm, TetMethod::gmm, TetMethod::maxflow}) {
    CAPTURE(tet_method_name(m));
    sp.classify.method = m;
    const MeshSegmentation r = segment_mesh(mesh, img, sp);
    CHECK(r.labels.grid().same_geometry(g));
    CHECK(r.tissues.grid().same_geometry(g));
    std::size_t wrong = 0;
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i)
          wrong += r.tissues.data[g.index(i, j, k)] != (i >= 7 && i <= 12 ? kTissueBone : kTissueSoft);
    CHECK(wrong == 0);
    REQUIRE(r.surfaces.size() == 2);
    for (const TissueSurface& t : r.surfaces) {
      CHECK(t.closed_manifold);
      CHECK(signed_volume(t.surface) > 0);
    }
    // The bone slab: 6 voxels of 1 mm along x -> between the planes 6.5 and 12.5 (6 mm) x 13.6 x 22.5 mm.
    CHECK(signed_volume(r.surfaces[1].surface) == doctest::Approx(6.0 * 17 * 0.8 * 15 * 1.5).epsilon(1e-9));
  }
}

TEST_CASE("segment_mesh: min_region_mm3 gives an island of one class below it to the region around it") {
  // Soft tissue (40 HU) with a bone cube (1000 HU) of 6^3 voxels of 1 mm (216 mm^3), noise
  // 20 HU; the mesh conforms to the cube (lattice planes at its faces). By default the cube is
  // a region of its own, bone; with min_region_mm3 = 300 it is unclassified and joins the soft
  // tissue, the only region left.
  Grid g;
  g.dims = {20, 20, 20};
  Volume<float> img(g);
  std::mt19937_64 rng(5);
  std::normal_distribution<float> noise(0, 20);
  const auto in_cube = [](std::int64_t i, std::int64_t j, std::int64_t k) {
    return i >= 6 && i <= 11 && j >= 6 && j <= 11 && k >= 6 && k <= 11;
  };
  for (std::int64_t k = 0; k < 20; ++k)
    for (std::int64_t j = 0; j < 20; ++j)
      for (std::int64_t i = 0; i < 20; ++i) img.data[g.index(i, j, k)] = (in_cube(i, j, k) ? 1000.f : 40.f) + noise(rng);
  Points p;
  for (double x : {0.0, 3.0, 5.5, 8.5, 11.5, 15.0, 19.0})
    for (double y : {0.0, 3.0, 5.5, 8.5, 11.5, 15.0, 19.0})
      for (double z : {0.0, 3.0, 5.5, 8.5, 11.5, 15.0, 19.0}) p.push_back({x, y, z});
  const TetMesh mesh = Triangulation(p).to_tet_mesh();
  SegmentParams sp;
  sp.classify.classes = 2;
  sp.min_part_volume_mm3 = 1;
  const auto bone_voxels = [](const MeshSegmentation& r) {
    return std::count(r.tissues.data.begin(), r.tissues.data.end(), kTissueBone);
  };
  const MeshSegmentation kept = segment_mesh(mesh, img, sp);
  CHECK(bone_voxels(kept) == 216);
  CHECK(kept.regions.num_regions() == 2);
  sp.min_region_mm3 = 300;
  const MeshSegmentation joined = segment_mesh(mesh, img, sp);
  CHECK(bone_voxels(joined) == 0);
  CHECK(joined.regions.num_regions() == 1);
  sp.min_region_mm3 = 200;  // below the cube's volume: kept
  CHECK(bone_voxels(segment_mesh(mesh, img, sp)) == 216);
}

TEST_CASE("segment_mesh: the tets of a boundary's partial-volume layer (edge voxels) join the tissue that fits them") {
  // Soft tissue (40 HU) for i <= 7, a layer of 600 HU at i = 8..10 (voxels about a third
  // cortical bone: soft tissue by majority), cortical bone (1650 HU) for i >= 11; noise 20 HU.
  // The mesh's lattice planes bound the layer, so its tets hold layer voxels only (about 15
  // each): a low spread, not mixed. With 3 classes the layer is a class of its own, named bone by its mean
  // (> 300 HU); given the edge mask (the layer, where Canny's edges lie), its tets are
  // unclassified and join the soft tissue, whose mean fits their voxels better (L1: 560 against
  // 1050).
  Grid g;
  g.dims = {20, 12, 12};
  Volume<float> img(g);
  Volume<std::uint8_t> edges(g);
  std::mt19937_64 rng(7);
  std::normal_distribution<float> noise(0, 20);
  for (std::int64_t k = 0; k < 12; ++k)
    for (std::int64_t j = 0; j < 12; ++j)
      for (std::int64_t i = 0; i < 20; ++i) {
        img.data[g.index(i, j, k)] = (i <= 7 ? 40.f : i <= 10 ? 600.f : 1650.f) + noise(rng);
        edges.data[g.index(i, j, k)] = i >= 8 && i <= 10;
      }
  Points p;
  for (double x : {0.0, 3.0, 7.5, 10.5, 14.0, 19.0})
    for (double y : {0.0, 5.5, 11.0})
      for (double z : {0.0, 5.5, 11.0}) p.push_back({x, y, z});
  const TetMesh mesh = Triangulation(p).to_tet_mesh();
  SegmentParams sp;
  sp.classify.classes = 3;
  sp.classify.method = TetMethod::fcm;  // FCM's three centres are the three levels (this GMM's start puts two at 1650)
  sp.min_part_volume_mm3 = 1;
  const auto bone_voxels = [](const MeshSegmentation& r) {
    return std::count(r.tissues.data.begin(), r.tissues.data.end(), kTissueBone);
  };
  const MeshSegmentation plain = segment_mesh(mesh, img, sp);
  REQUIRE(plain.classes.class_mean.size() == 3);
  CHECK(plain.classes.class_mean[1] == doctest::Approx(600).epsilon(0.02));
  CHECK(bone_voxels(plain) == 12 * 144);
  CHECK(plain.edge_tets == 0);
  const MeshSegmentation with = segment_mesh(mesh, img, sp, &edges);
  CHECK(with.edge_tets > 0);
  CHECK(bone_voxels(with) == 9 * 144);
  for (std::int64_t k = 0; k < 12; ++k)
    for (std::int64_t j = 0; j < 12; ++j)
      for (std::int64_t i = 0; i < 20; ++i) CHECK(with.tissues.data[g.index(i, j, k)] == (i <= 10 ? kTissueSoft : kTissueBone));
  // Edge voxels on one of the layer's three voxel planes: a third of each layer tet's voxels,
  // below edge_tet_fraction (one half): the tets keep their class.
  Volume<std::uint8_t> thin_edges(g);
  for (std::int64_t k = 0; k < 12; ++k)
    for (std::int64_t j = 0; j < 12; ++j) thin_edges.data[g.index(9, j, k)] = 1;
  const MeshSegmentation few = segment_mesh(mesh, img, sp, &thin_edges);
  CHECK(few.edge_tets == 0);
  CHECK(bone_voxels(few) == 12 * 144);
  sp.edge_tet_fraction = 0;  // any edge voxel
  CHECK(segment_mesh(mesh, img, sp, &thin_edges).edge_tets > 0);
  sp.edge_tet_fraction = 0.5;
  sp.edge_tets_unclassified = false;  // the switch: as without the mask
  CHECK(bone_voxels(segment_mesh(mesh, img, sp, &edges)) == 12 * 144);
  Grid other = g;
  other.dims = {20, 12, 11};
  const Volume<std::uint8_t> wrong(other);
  CHECK_THROWS_AS(segment_mesh(mesh, img, sp, &wrong), Error);
}

TEST_CASE("surface filters: the copies of a pinched vertex come apart, so STL keeps the surface a 2-manifold") {
  // Two tets of one region sharing only vertex 3 (a bowtie): one surface vertex per umbrella.
  TetMesh m;
  for (Vec3 p : {Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0.3, 0.3, 1}, Vec3{1, 0, 2}, Vec3{0, 1, 2},
                 Vec3{0, 0, 2}})
    m.points.push_back(p);
  m.tet = {0, 1, 2, 3, 3, 4, 5, 6};
  // orientation: make both positive
  for (std::size_t t = 0; t < 2; ++t) {
    std::uint32_t* c = &m.tet[4 * t];
    const Vec3 a = m.points[c[0]], b = m.points[c[1]], d = m.points[c[2]], e = m.points[c[3]];
    if (dot(cross(b - a, d - a), e - a) < 0) std::swap(c[0], c[1]);
  }
  const std::vector<std::int32_t> labels{1, 1};
  RegionSurfaceOptions ro;
  ro.labels = {1};
  std::vector<RegionSurface> rs = region_surfaces(m, tet_adjacency(m), labels, ro);
  REQUIRE(rs.size() == 1);
  TriMesh s = rs[0].mesh;
  REQUIRE(s.num_points() == 8);  // vertex 3 twice
  REQUIRE(analyze_topology(s).closed_manifold());
  CHECK(separate_copies(s, rs[0].mesh_vertex, 1e-3) == 2);
  const std::string path = (vseg::testing::temp_path("vseg_test_pinch.stl")).string();
  write_tri_mesh(path, s);
  const TriMesh back = read_tri_mesh(path);
  CHECK(back.num_points() == 8);  // not welded
  CHECK(analyze_topology(back).closed_manifold());
  // Without the separation the reader welds the copies into a pinch.
  write_tri_mesh(path, rs[0].mesh);
  CHECK_FALSE(analyze_topology(read_tri_mesh(path)).closed_manifold());
  std::filesystem::remove(path);
}

TEST_CASE("tet texture: 1-ring, GLCM and LBP features equal a brute-force scan of the voxel grid") {
  Grid g;
  g.dims = {10, 9, 8};
  g.spacing = {1.0, 1.2, 0.8};
  const TetMesh mesh = random_box_mesh(g, 30, 5);
  const Volume<float> img = random_image(g, 9);
  const TetVoxels tv = rasterize(mesh, g);
  const TetFeatures f = tet_features(tv, img, mesh);
  const TetAdjacency adj = tet_adjacency(mesh);
  TextureOptions o;
  o.ring = o.glcm = o.lbp = true;
  o.levels = 8;
  o.lo = 40;
  o.hi = 160;
  const TetTexture tx = tet_texture(f, tv, img, adj.neighbor.data(), o);
  REQUIRE(tx.d == 11);
  const Volume<std::int32_t> owner = tet_of_voxel(tv, g);
  auto level = [&](float v) { return std::size_t(std::clamp((double(v) - 40) / 120 * 8, 0.0, 7.0)); };
  for (std::size_t t = 0; t < mesh.num_tets(); ++t) {
    CAPTURE(t);
    const double* x = &tx.x[t * 11];
    // 1-ring: the voxels of t and its face neighbours.
    std::vector<double> ring;
    std::set<std::int32_t> members{std::int32_t(t)};
    for (int i = 0; i < 4; ++i)
      if (adj(t, i) >= 0) members.insert(adj(t, i));
    std::vector<double> glcm(64, 0);
    double pairs = 0, hist[7] = {0, 0, 0, 0, 0, 0, 0}, n = 0;
    for (std::int64_t k = 0; k < g.dims[2]; ++k)
      for (std::int64_t j = 0; j < g.dims[1]; ++j)
        for (std::int64_t i = 0; i < g.dims[0]; ++i) {
          const std::size_t v = g.index(i, j, k);
          if (members.count(owner.data[v])) ring.push_back(img.data[v]);
          if (owner.data[v] != std::int32_t(t)) continue;
          ++n;
          const std::int64_t nb[3][3] = {{i + 1, j, k}, {i, j + 1, k}, {i, j, k + 1}};
          for (const auto& q : nb) {
            if (q[0] >= g.dims[0] || q[1] >= g.dims[1] || q[2] >= g.dims[2]) continue;
            const std::size_t w = g.index(q[0], q[1], q[2]);
            if (owner.data[w] != std::int32_t(t)) continue;
            glcm[level(img.data[v]) * 8 + level(img.data[w])] += 1;
            glcm[level(img.data[w]) * 8 + level(img.data[v])] += 1;
            pairs += 2;
          }
          int bits = 0;
          const std::int64_t six[6][3] = {{i - 1, j, k}, {i + 1, j, k}, {i, j - 1, k}, {i, j + 1, k}, {i, j, k - 1}, {i, j, k + 1}};
          for (const auto& q : six) {
            const std::int64_t a = std::clamp<std::int64_t>(q[0], 0, g.dims[0] - 1),
                               b = std::clamp<std::int64_t>(q[1], 0, g.dims[1] - 1),
                               c = std::clamp<std::int64_t>(q[2], 0, g.dims[2] - 1);
            bits += img.data[g.index(a, b, c)] >= img.data[v];
          }
          hist[bits] += 1;
        }
    double rm = f.mean[t], rv = 0;  // no voxel in the ring: the tet's own (sampled) mean
    if (!ring.empty()) {
      rm = 0;
      for (double v : ring) rm += v;
      rm /= double(ring.size());
      for (double v : ring) rv += (v - rm) * (v - rm);
      rv /= double(ring.size());
    }
    CHECK(x[0] == doctest::Approx(rm).epsilon(1e-9));
    CHECK(x[1] == doctest::Approx(std::sqrt(rv)).epsilon(1e-9));
    double contrast = 0, homogeneity = pairs > 0 ? 0 : 1;
    for (std::size_t a = 0; a < 8; ++a)
      for (std::size_t b = 0; b < 8; ++b)
        if (pairs > 0) {
          const double p = glcm[a * 8 + b] / pairs, d = double(a) - double(b);
          contrast += p * d * d;
          homogeneity += p / (1 + std::abs(d));
        }
    CHECK(x[2] == doctest::Approx(contrast));
    CHECK(x[3] == doctest::Approx(homogeneity));
    for (int q = 0; q <= 6; ++q) CHECK(x[4 + q] == doctest::Approx(n > 0 ? hist[q] / n : (q == 6 ? 1.0 : 0.0)));
  }
  // The classification takes them as extra columns.
  TetClassifyParams cp;
  cp.classes = 2;
  cp.method = TetMethod::gmm;
  const TetClassification c = classify_tets(f, nullptr, cp, &tx);
  CHECK(c.cls.size() == mesh.num_tets());
}

namespace {

// The slow twin of remove_appendages: the same two rules written plainly - face neighbours
// found by matching sorted vertex triples, per-vertex maps of solid-angle sums - one Jacobi
// pass at a time, until no change.
std::size_t appendages_twin(const TetMesh& m, std::vector<std::int32_t>& tissue, std::vector<std::int32_t>& region,
                            int passes, double cone_sr, const AppendageGuard* guard = nullptr) {
  const std::size_t T = m.num_tets();
  std::map<std::array<std::uint32_t, 3>, std::vector<std::size_t>> faces;
  for (std::size_t t = 0; t < T; ++t)
    for (int f = 0; f < 4; ++f) {
      std::array<std::uint32_t, 3> key{};
      int k = 0;
      for (int c = 0; c < 4; ++c)
        if (c != f) key[std::size_t(k++)] = m.tet[4 * t + std::size_t(c)];
      std::sort(key.begin(), key.end());
      faces[key].push_back(t);
    }
  std::vector<std::vector<std::size_t>> nb(T);
  std::set<std::uint32_t> hull;
  for (const auto& [key, ts] : faces) {
    if (ts.size() == 2) {
      nb[ts[0]].push_back(ts[1]);
      nb[ts[1]].push_back(ts[0]);
    } else {
      hull.insert(key.begin(), key.end());
    }
  }
  std::vector<std::vector<std::pair<std::size_t, double>>> at(m.num_points());  // vertex -> (tet, solid angle)
  for (std::size_t t = 0; t < T; ++t) {
    const std::uint32_t* q = &m.tet[4 * t];
    const auto w = tet_solid_angles(m.points[q[0]], m.points[q[1]], m.points[q[2]], m.points[q[3]]);
    for (int c = 0; c < 4; ++c) at[q[c]].push_back({t, w[std::size_t(c)]});
  }
  auto most_common_region = [&](const std::vector<std::size_t>& ts, std::int32_t b) {
    std::map<std::int32_t, int> c;
    for (std::size_t u : ts)
      if (tissue[u] == b) ++c[region[u]];
    std::int32_t best = -1;
    int bc = 0;
    for (const auto& [r, n] : c)
      if (n > bc) best = r, bc = n;  // map order: the smaller id wins ties
    return best;
  };
  std::size_t changed = 0;
  for (int pass = 0; pass < passes; ++pass) {
    std::vector<double> decided(T, std::numeric_limits<double>::infinity());
    std::vector<std::int32_t> nt = tissue, nr = region;
    for (std::size_t t = 0; t < T; ++t) {  // face rule
      std::map<std::int32_t, int> c;
      for (std::size_t u : nb[t]) ++c[tissue[u]];
      if (nb[t].size() < 3 || c[tissue[t]] > 1) continue;
      for (const auto& [b, n] : c)
        if (b != tissue[t] && n >= 3) {
          nt[t] = b;
          nr[t] = most_common_region(nb[t], b);
          decided[t] = 0;
        }
    }
    if (cone_sr > 0)
      for (std::size_t v = 0; v < m.num_points(); ++v) {  // cone rule, vertex by vertex
        if (hull.count(std::uint32_t(v)) || at[v].empty()) continue;
        std::map<std::int32_t, double> sum;
        for (const auto& [t, w] : at[v]) sum[tissue[t]] += w;
        if (sum.size() < 2) continue;
        auto lo = sum.begin(), hi = sum.begin();
        for (auto it = sum.begin(); it != sum.end(); ++it) {
          if (it->second < lo->second) lo = it;
          if (it->second > hi->second) hi = it;
        }
        if (lo == hi || !(lo->second < cone_sr)) continue;
        std::vector<std::size_t> ts;
        for (const auto& e : at[v]) ts.push_back(e.first);
        const std::int32_t r = most_common_region(ts, hi->first);
        for (const auto& [t, w] : at[v]) {
          if (tissue[t] != lo->first || !(lo->second < decided[t])) continue;
          // ties between corners: the earlier corner of the tet
          nt[t] = hi->first, nr[t] = r, decided[t] = lo->second;
        }
      }
    if (guard)
      for (std::size_t t = 0; t < T; ++t) {
        if (nt[t] == tissue[t]) continue;
        const double ma = guard->region_mean[region[t]], mb = guard->region_mean[nr[t]], x = guard->tet_mean[t];
        if (std::fabs(x - ma) < guard->min_shift * std::fabs(mb - ma)) nt[t] = tissue[t], nr[t] = region[t];
      }
    std::size_t n = 0;
    for (std::size_t t = 0; t < T; ++t) n += nt[t] != tissue[t];
    if (n == 0) break;
    tissue = nt, region = nr;
    changed += n;
  }
  return changed;
}

}  // namespace

TEST_CASE("appendages: the face and cone rules equal their slow twin, for any thread count, and clean a ball's surface") {
  Grid g;
  g.dims = {20, 20, 20};
  const TetMesh mesh = random_box_mesh(g, 1500, 11);
  const TetAdjacency adj = tet_adjacency(mesh);
  const std::size_t T = mesh.num_tets();
  const Vec3 c{9.5, 9.5, 9.5};
  // A ball in tissue 0, its halves x < c and x > c tissues 1 and 2; two regions per tissue
  // (region = 2 tissue + (y < c)). Then noise: every 23rd tet given the next tissue, so that
  // appendages of one tet exist on every side.
  std::vector<std::int32_t> tissue0(T), region0(T);
  std::vector<std::uint8_t> below(T);
  for (std::size_t t = 0; t < T; ++t) {
    Vec3 x{0, 0, 0};
    for (int k = 0; k < 4; ++k) x = x + mesh.points[mesh.tet[4 * t + std::size_t(k)]];
    x = x / 4.0;
    below[t] = x.y < c.y;
    tissue0[t] = norm(x - c) < 6 ? (x.x < c.x ? 1 : 2) : 0;
    if (t % 23 == 0) tissue0[t] = (tissue0[t] + 1) % 3;
    region0[t] = 2 * tissue0[t] + below[t];
  }
  // ... and blobs of several tets, which the face rule does not see: the star of every 40th
  // vertex (the box's corners and faces included) given the other tissue of its first tet.
  {
    std::vector<std::vector<std::size_t>> star(mesh.num_points());
    for (std::size_t t = 0; t < T; ++t)
      for (int k = 0; k < 4; ++k) star[mesh.tet[4 * t + std::size_t(k)]].push_back(t);
    for (std::size_t v = 0; v < mesh.num_points(); v += 40) {
      const std::int32_t other = (tissue0[star[v][0]] + 1) % 3;
      for (std::size_t t : star[v]) tissue0[t] = other, region0[t] = 2 * other + below[t];
    }
  }
  std::vector<std::size_t> counts;
  for (double cone : {0.0, 1.0, 2.0}) {
    CAPTURE(cone);
    std::vector<std::int32_t> ta = tissue0, ra = region0, tb = tissue0, rb = region0;
    omp_set_num_threads(1);
    const std::size_t na = remove_appendages(mesh, adj.neighbor.data(), ta, ra, 8, cone);
    const std::size_t nb = appendages_twin(mesh, tb, rb, 8, cone);
    CHECK(na == nb);
    CHECK(ta == tb);
    CHECK(ra == rb);
    std::vector<std::int32_t> tc = tissue0, rc = region0;
    omp_set_num_threads(2);
    CHECK(remove_appendages(mesh, adj.neighbor.data(), tc, rc, 8, cone) == na);
    CHECK(tc == ta);
    CHECK(rc == ra);
    CHECK(na > 0);
    counts.push_back(na);
    // Every tet keeps a region of its tissue.
    for (std::size_t t = 0; t < T; ++t) CHECK(ra[t] / 2 == ta[t]);
  }
  // The guard: tet means of which some lie near their own region's mean and some between.
  {
    const std::vector<double> region_mean{0, 10, 100, 110, 200, 210};
    std::vector<double> tet_mean(T);
    for (std::size_t t = 0; t < T; ++t) tet_mean[t] = region_mean[std::size_t(region0[t])] + double(t % 7) * 12.0 - 36.0;
    const AppendageGuard guard{tet_mean.data(), region_mean.data(), 0.25};
    std::vector<std::int32_t> ta = tissue0, ra = region0, tb = tissue0, rb = region0, tu = tissue0, ru = region0;
    const std::size_t na = remove_appendages(mesh, adj.neighbor.data(), ta, ra, 8, 1.0, &guard);
    CHECK(na == appendages_twin(mesh, tb, rb, 8, 1.0, &guard));
    CHECK(ta == tb);
    CHECK(ra == rb);
    CHECK(na > 0);
    CHECK(na < remove_appendages(mesh, adj.neighbor.data(), tu, ru, 8, 1.0));  // the guard keeps some
  }
  CHECK(counts[0] < counts[1]);  // the cone rule finds what the face rule does not
  CHECK(counts[1] < counts[2]);
  // An isolated tet of the other tissue goes; a tet of the ball with its four neighbours in
  // the ball stays; the ball keeps most of its tets.
  std::vector<std::int32_t> clean(T), creg(T);
  std::size_t ball = 0, interior = ~std::size_t(0), lone = ~std::size_t(0);
  for (std::size_t t = 0; t < T; ++t) {
    Vec3 x{0, 0, 0};
    for (int k = 0; k < 4; ++k) x = x + mesh.points[mesh.tet[4 * t + std::size_t(k)]];
    x = x / 4.0;
    clean[t] = norm(x - c) < 6 ? 1 : 0;
    creg[t] = clean[t];
    ball += clean[t];
  }
  for (std::size_t t = 0; t < T && (interior == ~std::size_t(0) || lone == ~std::size_t(0)); ++t) {
    int in = 0, n = 0;
    for (int f = 0; f < 4; ++f) {
      const std::int32_t u = adj.neighbor[4 * t + std::size_t(f)];
      if (u < 0) continue;
      ++n;
      in += clean[std::size_t(u)];
    }
    if (clean[t] == 1 && in == 4 && interior == ~std::size_t(0)) interior = t;
    if (clean[t] == 0 && n == 4 && in == 0 && lone == ~std::size_t(0)) lone = t;
  }
  REQUIRE(interior != ~std::size_t(0));
  REQUIRE(lone != ~std::size_t(0));
  std::vector<std::int32_t> tt = clean, rr = creg;
  tt[lone] = 1, rr[lone] = 1;
  remove_appendages(mesh, adj.neighbor.data(), tt, rr, 8, 1.0);
  CHECK(tt[lone] == 0);
  CHECK(rr[lone] == 0);
  CHECK(tt[interior] == 1);
  std::size_t kept = 0;
  for (std::size_t t = 0; t < T; ++t) kept += clean[t] == 1 && tt[t] == 1;
  CHECK(double(kept) > 0.9 * double(ball));
}
