// Tests of src/cluster/maxflow and dimacs: Boykov–Kolmogorov against an Edmonds–Karp twin.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <queue>
#include <random>
#include <vector>

#include "cluster/dimacs.hpp"
#include "cluster/maxflow.hpp"
#include "core/error.hpp"

using namespace vseg;
using namespace vseg::cluster;

namespace {

// The obviously-correct twin: Edmonds–Karp (BFS shortest augmenting paths) on a dense
// capacity matrix over n + 2 vertices (s = n, t = n + 1).
template <class T>
struct EdmondsKarp {
  int n;
  std::vector<T> c;  // residual capacities (n+2)^2
  explicit EdmondsKarp(int nodes) : n(nodes + 2), c(std::size_t(n) * n, T(0)) {}
  T& at(int u, int v) { return c[std::size_t(u) * n + v]; }
  double solve() {
    double flow = 0;
    const int s = n - 2, t = n - 1;
    for (;;) {
      std::vector<int> prev(n, -1);
      prev[s] = s;
      std::queue<int> q;
      q.push(s);
      while (!q.empty() && prev[t] < 0) {
        int u = q.front();
        q.pop();
        for (int v = 0; v < n; ++v)
          if (prev[v] < 0 && at(u, v) > T(0)) prev[v] = u, q.push(v);
      }
      if (prev[t] < 0) return flow;
      T f = std::numeric_limits<T>::max();
      for (int v = t; v != s; v = prev[v]) f = std::min(f, at(prev[v], v));
      for (int v = t; v != s; v = prev[v]) at(prev[v], v) -= f, at(v, prev[v]) += f;
      flow += double(f);
    }
  }
  // Vertices reachable from s in the residual graph (the unique minimal min-cut side).
  std::vector<char> reachable() {
    std::vector<char> r(n, 0);
    std::vector<int> st{n - 2};
    r[n - 2] = 1;
    while (!st.empty()) {
      int u = st.back();
      st.pop_back();
      for (int v = 0; v < n; ++v)
        if (!r[v] && at(u, v) > T(0)) r[v] = 1, st.push_back(v);
    }
    return r;
  }
};

struct RandomGraph {
  int n;
  std::vector<int> eu, ev;
  std::vector<double> cuv, cvu, cs, ct;
};

RandomGraph random_graph(std::mt19937& rng, bool integral) {
  RandomGraph g;
  g.n = std::uniform_int_distribution<int>(1, 12)(rng);
  int m = std::uniform_int_distribution<int>(0, 3 * g.n)(rng);
  auto cap = [&]() {
    double x = std::uniform_real_distribution<double>(0, 10)(rng);
    if (std::uniform_int_distribution<int>(0, 4)(rng) == 0) x = 0;
    return integral ? std::floor(x) : x;
  };
  for (int e = 0; e < m; ++e) {
    g.eu.push_back(std::uniform_int_distribution<int>(0, g.n - 1)(rng));
    g.ev.push_back(std::uniform_int_distribution<int>(0, g.n - 1)(rng));
    g.cuv.push_back(cap());
    g.cvu.push_back(cap());
  }
  for (int u = 0; u < g.n; ++u) {
    g.cs.push_back(std::uniform_int_distribution<int>(0, 1)(rng) ? cap() : 0.0);
    g.ct.push_back(std::uniform_int_distribution<int>(0, 1)(rng) ? cap() : 0.0);
  }
  return g;
}

template <class T>
double twin_flow(const RandomGraph& g, std::vector<char>* side = nullptr) {
  EdmondsKarp<T> ek(g.n);
  for (std::size_t e = 0; e < g.eu.size(); ++e) {
    if (g.eu[e] == g.ev[e]) continue;
    ek.at(g.eu[e], g.ev[e]) += T(g.cuv[e]);
    ek.at(g.ev[e], g.eu[e]) += T(g.cvu[e]);
  }
  for (int u = 0; u < g.n; ++u) ek.at(g.n, u) += T(g.cs[u]), ek.at(u, g.n + 1) += T(g.ct[u]);
  double f = ek.solve();
  if (side) *side = ek.reachable();
  return f;
}

template <class G>
void load(const RandomGraph& g, G& mf) {
  using T = typename G::Cap;
  mf.add_nodes(std::uint32_t(g.n));
  for (std::size_t e = 0; e < g.eu.size(); ++e) mf.add_edge(g.eu[e], g.ev[e], T(g.cuv[e]), T(g.cvu[e]));
  for (int u = 0; u < g.n; ++u) mf.add_tweights(u, T(g.cs[u]), T(g.ct[u]));
}

// Capacity of the cut (S = source side + s) in the original graph.
template <class G>
double cut_capacity(const RandomGraph& g, const G& mf) {
  double c = 0;
  for (std::size_t e = 0; e < g.eu.size(); ++e) {
    bool su = mf.source_side(g.eu[e]), sv = mf.source_side(g.ev[e]);
    if (su && !sv) c += g.cuv[e];
    if (sv && !su) c += g.cvu[e];
  }
  for (int u = 0; u < g.n; ++u) c += mf.source_side(u) ? g.ct[u] : g.cs[u];
  return c;
}

template <class T, NodeLayout L>
void check_random_graphs(std::uint32_t seed, int count) {
  std::mt19937 rng(seed);
  for (int it = 0; it < count; ++it) {
    CAPTURE(seed);
    CAPTURE(it);
    RandomGraph g = random_graph(rng, std::is_integral_v<T>);
    std::vector<char> side;
    double want = twin_flow<T>(g, &side);
    MaxFlow<T, L> mf;
    load(g, mf);
    double got = double(mf.solve());
    const char* why = "";
    CHECK_MESSAGE(mf.check_trees(&why), std::string(why));
    if constexpr (std::is_integral_v<T>) {
      REQUIRE(got == want);
      REQUIRE(cut_capacity(g, mf) == want);
    } else {
      const double eps = std::is_same_v<T, float> ? 1e-5 : 1e-9;
      REQUIRE(got == doctest::Approx(want).epsilon(eps));
      REQUIRE(cut_capacity(g, mf) == doctest::Approx(want).epsilon(eps));
    }
    if constexpr (std::is_integral_v<T>)  // S is exactly what s reaches in the residual graph
      for (int u = 0; u < g.n; ++u) REQUIRE(bool(side[u]) == mf.source_side(u));
  }
}

}  // namespace

TEST_CASE("maxflow: flow value equals Edmonds-Karp on 400 random integer graphs") {
  check_random_graphs<std::int32_t, NodeLayout::packed>(11, 400);
  check_random_graphs<std::int64_t, NodeLayout::split>(12, 200);
}

TEST_CASE("maxflow: flow value equals Edmonds-Karp on 400 random double graphs") {
  check_random_graphs<double, NodeLayout::packed>(21, 400);
  check_random_graphs<float, NodeLayout::split>(22, 100);
}

TEST_CASE("maxflow: 8-connected random grid, cut capacity equals flow, both layouts agree") {
  std::mt19937 rng(5);
  const int w = 30, h = 30;
  RandomGraph g;
  g.n = w * h;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      int u = x + w * y;
      g.cs.push_back(std::uniform_int_distribution<int>(0, 20)(rng) * (x < w / 2));
      g.ct.push_back(std::uniform_int_distribution<int>(0, 20)(rng) * (x >= w / 3));
      const int dx[4] = {1, 0, 1, -1}, dy[4] = {0, 1, 1, 1};
      for (int k = 0; k < 4; ++k) {
        int xx = x + dx[k], yy = y + dy[k];
        if (xx < 0 || xx >= w || yy >= h) continue;
        g.eu.push_back(u);
        g.ev.push_back(xx + w * yy);
        g.cuv.push_back(std::uniform_int_distribution<int>(0, 9)(rng));
        g.cvu.push_back(std::uniform_int_distribution<int>(0, 9)(rng));
      }
    }
  MaxFlow<std::int32_t, NodeLayout::packed> a;
  MaxFlow<std::int32_t, NodeLayout::split> b;
  load(g, a);
  load(g, b);
  auto fa = a.solve(), fb = b.solve();
  CHECK(fa == fb);
  CHECK(double(fa) == cut_capacity(g, a));
  CHECK(a.check_trees());
  for (int u = 0; u < g.n; ++u) REQUIRE(a.source_side(u) == b.source_side(u));
  CHECK(a.stats().augmentations > 10);
}

TEST_CASE("maxflow: tree reuse after capacity changes gives the same flow as a fresh solve") {
  for (std::uint32_t seed = 100; seed < 300; ++seed) {
    CAPTURE(seed);
    std::mt19937 rng(seed);
    bool integral = seed % 2 == 0;
    RandomGraph g = random_graph(rng, integral);
    MaxFlow<double> mf;
    load(g, mf);
    mf.solve();
    for (int round = 0; round < 4; ++round) {
      CAPTURE(round);
      int changes = std::uniform_int_distribution<int>(1, 4)(rng);
      for (int c = 0; c < changes; ++c) {
        double d = std::uniform_real_distribution<double>(-6, 6)(rng);
        if (integral) d = std::round(d);
        if (!g.eu.empty() && std::uniform_int_distribution<int>(0, 1)(rng)) {
          std::size_t e = std::uniform_int_distribution<std::size_t>(0, g.eu.size() - 1)(rng);
          bool rev = std::uniform_int_distribution<int>(0, 1)(rng);
          double& cap = rev ? g.cvu[e] : g.cuv[e];
          d = std::max(d, -cap);
          cap += d;
          mf.add_arc_capacity(std::uint32_t(2 * e + rev), d);
        } else {
          int u = std::uniform_int_distribution<int>(0, g.n - 1)(rng);
          double ds = std::max(d, -g.cs[u]);
          double dt = std::uniform_real_distribution<double>(-6, 6)(rng);
          if (integral) dt = std::round(dt);
          dt = std::max(dt, -g.ct[u]);
          g.cs[u] += ds;
          g.ct[u] += dt;
          mf.add_tweights(u, ds, dt);
        }
      }
      double got = mf.solve(true);
      double want = twin_flow<double>(g);
      const char* why = "";
      REQUIRE_MESSAGE(mf.check_trees(&why), std::string(why));
      REQUIRE(got == doctest::Approx(want).epsilon(1e-9));
      REQUIRE(cut_capacity(g, mf) == doctest::Approx(want).epsilon(1e-9));
      MaxFlow<double> fresh;
      load(g, fresh);
      REQUIRE(fresh.solve() == doctest::Approx(got).epsilon(1e-9));
    }
  }
}

TEST_CASE("maxflow: adding edges to a solved graph and re-solving with reuse") {
  std::mt19937 rng(7);
  for (int it = 0; it < 100; ++it) {
    CAPTURE(it);
    RandomGraph g = random_graph(rng, true);
    MaxFlow<std::int64_t> mf;
    load(g, mf);
    mf.solve();
    for (int k = 0; k < 3; ++k) {
      int u = std::uniform_int_distribution<int>(0, g.n - 1)(rng), v = std::uniform_int_distribution<int>(0, g.n - 1)(rng);
      double c = std::uniform_int_distribution<int>(0, 9)(rng);
      g.eu.push_back(u), g.ev.push_back(v), g.cuv.push_back(c), g.cvu.push_back(0);
      mf.add_edge(u, v, std::int64_t(c), 0);
    }
    REQUIRE(double(mf.solve(true)) == twin_flow<std::int64_t>(g));
  }
}

TEST_CASE("maxflow: invalid input is rejected with a message") {
  MaxFlow<double> mf(2);
  CHECK_THROWS_AS(mf.add_edge(0, 2, 1, 1), Error);
  CHECK_THROWS_AS(mf.add_edge(0, 1, -1, 1), Error);
  std::uint32_t a = mf.add_edge(0, 1, 1, 0);
  CHECK_THROWS_AS(mf.add_arc_capacity(a, -2), Error);
}

TEST_CASE("dimacs: parses the standard example and solves it") {
  const char* text =
      "c tiny example\n"
      "p max 6 8\n"
      "n 1 s\n"
      "n 6 t\n"
      "a 1 2 5\na 1 3 15\na 2 4 5\na 2 5 5\na 3 4 5\na 3 5 5\na 4 6 15\na 5 6 5\n";
  DimacsGraph d = parse_dimacs_max(text, "tiny.max");
  CHECK(d.num_nodes == 6);
  CHECK(d.source == 0);
  CHECK(d.sink == 5);
  CHECK(d.tail.size() == 8);
  CHECK(d.integral);
  MaxFlow<std::int64_t> g;
  std::vector<std::uint32_t> node_of;
  load_dimacs(d, g, node_of);
  CHECK(g.solve() == 15);
  CHECK(node_of[0] == MaxFlow<std::int64_t>::NONE);
}

TEST_CASE("dimacs: errors name the file and line") {
  auto msg = [](const char* text) {
    try {
      parse_dimacs_max(text, "g.max");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(msg("p max 3 1\nn 1 s\nn 3 t\na 1 4 2\n") == "g.max:4: arc head 4 is outside 1..3");
  CHECK(msg("a 1 2 3\n") == "g.max:1: arc line before the problem line");
  CHECK(msg("p max 3 1\nn 1 s\nn 3 t\na 1 2 -2\n") == "g.max:4: capacity '-2' is not a finite number >= 0");
  CHECK(msg("p max 3 2\nn 1 s\nn 3 t\na 1 2 2\n") == "g.max: problem line declares 2 arcs, file has 1");
  CHECK(msg("p max 3 0\nn 1 s\n") == "g.max: no sink line 'n ID t'");
  CHECK(msg("p min 3 0\n") == "g.max:1: expected 'p max NODES ARCS'");
  CHECK(msg("p max 3 0\nn 1 s\nx\n") == "g.max:3: unknown line type 'x'");
}
