// Lab 09 tests: the student's Edmonds-Karp and Boykov-Kolmogorov against the engine's
// vseg::cluster::MaxFlow<int64_t>; the cut's capacity counted in the original graph (the
// max-flow min-cut theorem) as the twin of every flow value.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "cluster/maxflow.hpp"
#include "common/lab.hpp"
#include "lab.hpp"

namespace {

using Rng = lab::Rng;

lab09::Cut engine_cut(const lab09::Graph& g) {
  vseg::cluster::MaxFlow<std::int64_t> mf(g.n);
  for (const auto& e : g.edges) mf.add_edge(e.u, e.v, e.cap, e.rev_cap);
  for (std::uint32_t u = 0; u < g.n; ++u) mf.add_tweights(u, g.source_cap[u], g.sink_cap[u]);
  lab09::Cut c{mf.solve(), std::vector<std::uint8_t>(g.n)};
  for (std::uint32_t u = 0; u < g.n; ++u) c.source_side[u] = mf.source_side(u);
  return c;
}

// Capacity of the cut (S = source_side) in the original graph.
std::int64_t cut_capacity(const lab09::Graph& g, const std::vector<std::uint8_t>& S) {
  std::int64_t c = 0;
  for (std::uint32_t u = 0; u < g.n; ++u) c += S[u] ? g.sink_cap[u] : g.source_cap[u];
  for (const auto& e : g.edges) {
    if (S[e.u] && !S[e.v]) c += e.cap;
    if (S[e.v] && !S[e.u]) c += e.rev_cap;
  }
  return c;
}

// The textbook example (CLRS fig. 26.6): s = node 0's source arcs, t = node 3's sink arcs.
lab09::Graph textbook() {
  lab09::Graph g;
  g.n = 4;  // v1 v2 v3 v4
  g.source_cap = {16, 13, 0, 0};
  g.sink_cap = {0, 0, 20, 4};
  g.edges = {{0, 2, 12, 0}, {1, 0, 4, 0}, {2, 1, 9, 0}, {1, 3, 14, 0}, {3, 2, 7, 0}, {0, 1, 10, 0}};
  return g;
}

lab09::Graph random_graph(std::uint32_t n, std::size_t m, std::uint64_t seed) {
  Rng r{seed};
  lab09::Graph g;
  g.n = n;
  for (std::uint32_t u = 0; u < n; ++u) {
    g.source_cap.push_back(r.uniform() < 0.3 ? std::int64_t(100 * r.uniform()) : 0);
    g.sink_cap.push_back(r.uniform() < 0.3 ? std::int64_t(100 * r.uniform()) : 0);
  }
  for (std::size_t e = 0; e < m; ++e) {
    const auto u = std::uint32_t(r.uniform() * n), v = std::uint32_t(r.uniform() * n);
    g.edges.push_back({u, v, std::int64_t(50 * r.uniform()), r.uniform() < 0.5 ? std::int64_t(50 * r.uniform()) : 0});
  }
  return g;
}

// Binary segmentation of a noisy w x h image of a disk: unaries (x - mu)^2 scaled to
// integers, Potts pairwise lambda on 4-neighbours. Source side = foreground.
struct Segmentation {
  lab09::Graph g;
  std::vector<std::uint8_t> truth;
};
Segmentation segmentation(int w, int h, double sigma, std::int64_t lambda, std::uint64_t seed) {
  Rng r{seed};
  Segmentation s;
  s.g.n = std::uint32_t(w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool fg = (x - 0.45 * w) * (x - 0.45 * w) + (y - 0.55 * h) * (y - 0.55 * h) < 0.09 * w * h;
      s.truth.push_back(fg);
      const double v = (fg ? 1.0 : 0.0) + sigma * r.normal();
      s.g.source_cap.push_back(std::int64_t(std::lround(100 * v * v)));              // cost of background
      s.g.sink_cap.push_back(std::int64_t(std::lround(100 * (v - 1) * (v - 1))));    // cost of foreground
      const std::uint32_t u = std::uint32_t(y * w + x);
      if (x + 1 < w) s.g.edges.push_back({u, u + 1, lambda, lambda});
      if (y + 1 < h) s.g.edges.push_back({u, u + std::uint32_t(w), lambda, lambda});
    }
  return s;
}

}  // namespace

TEST_CASE("step1: Edmonds-Karp: the engine's flow and cut, the cut's capacity equal to the flow") {
  const auto t = lab09::edmonds_karp(textbook());
  CHECK(t.flow == 23);
  CHECK(t.source_side == engine_cut(textbook()).source_side);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const auto g = random_graph(30 + std::uint32_t(seed), 120, seed);
    const auto c = lab09::edmonds_karp(g);
    const auto e = engine_cut(g);
    REQUIRE(c.flow == e.flow);
    REQUIRE(c.source_side == e.source_side);
    REQUIRE(cut_capacity(g, c.source_side) == c.flow);
  }
  const auto s = segmentation(24, 20, 0.5, 30, 3);
  const auto c = lab09::edmonds_karp(s.g);
  CHECK(c.flow == engine_cut(s.g).flow);
  CHECK(cut_capacity(s.g, c.source_side) == c.flow);
}

TEST_CASE("step2: Boykov-Kolmogorov: the same flows and cuts as Edmonds-Karp and the engine") {
  lab09::BkStats st;
  const auto t = lab09::boykov_kolmogorov(textbook(), &st);
  CHECK(t.flow == 23);
  CHECK(st.augmentations >= 1);
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const auto g = random_graph(20 + std::uint32_t(seed), 40 + 5 * seed, 100 + seed);
    const auto c = lab09::boykov_kolmogorov(g);
    const auto e = engine_cut(g);
    REQUIRE(c.flow == e.flow);
    REQUIRE(c.source_side == e.source_side);
    REQUIRE(c.flow == lab09::edmonds_karp(g).flow);
    REQUIRE(cut_capacity(g, c.source_side) == c.flow);
  }
  // no terminal arcs: flow 0, nothing on the source side; s -> u -> t directly: that flow
  lab09::Graph g0;
  g0.n = 3, g0.source_cap = {0, 5, 0}, g0.sink_cap = {0, 3, 0}, g0.edges = {{0, 1, 4, 4}, {1, 2, 4, 4}};
  const auto c0 = lab09::boykov_kolmogorov(g0);
  CHECK(c0.flow == 3);
  CHECK(c0.source_side == std::vector<std::uint8_t>{1, 1, 1});
}

TEST_CASE("step3: a noisy image cut by BK: the engine's labels, far fewer errors than without smoothing") {
  for (std::uint64_t seed : {5, 6}) {
    const auto smooth = segmentation(64, 48, 0.6, 40, seed);
    const auto raw = segmentation(64, 48, 0.6, 0, seed);
    lab09::BkStats st;
    const auto c = lab09::boykov_kolmogorov(smooth.g, &st);
    const auto e = engine_cut(smooth.g);
    REQUIRE(c.flow == e.flow);
    REQUIRE(c.source_side == e.source_side);
    REQUIRE(cut_capacity(smooth.g, c.source_side) == c.flow);
    const auto c_raw = lab09::boykov_kolmogorov(raw.g);
    std::size_t err = 0, err_raw = 0;
    for (std::size_t u = 0; u < smooth.truth.size(); ++u) {
      err += c.source_side[u] != smooth.truth[u];
      err_raw += c_raw.source_side[u] != raw.truth[u];
    }
    MESSAGE("seed " << seed << ": " << err << " wrong pixels with lambda = 40, " << err_raw << " without smoothing (of "
            << smooth.truth.size() << "); " << st.augmentations << " augmentations, " << st.orphans << " orphans");
    CHECK(double(err) < 0.06 * double(smooth.truth.size()));
    CHECK(3 * err < err_raw);
  }
}
