// Lab 09, performance part: the binary segmentation of a noisy 512 x 512 image (4-connected,
// lambda 40), milliseconds for your Edmonds-Karp (128 x 128 only: it is slow), your BK and the
// engine's MaxFlow, median of 3. --quick: 256 x 256.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "cluster/maxflow.hpp"
#include "common/lab.hpp"
#include "lab.hpp"

namespace {
lab09::Graph image_graph(int w, int h) {
  lab::Rng rng{9};
  lab09::Graph g;
  g.n = std::uint32_t(w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool fg = std::sin(x * 0.05) * std::cos(y * 0.07) > 0.1;
      const double v = (fg ? 1.0 : 0.0) + 0.6 * rng.normal();
      g.source_cap.push_back(std::lround(100 * v * v));
      g.sink_cap.push_back(std::lround(100 * (v - 1) * (v - 1)));
      const std::uint32_t u = std::uint32_t(y * w + x);
      if (x + 1 < w) g.edges.push_back({u, u + 1, 40, 40});
      if (y + 1 < h) g.edges.push_back({u, u + std::uint32_t(w), 40, 40});
    }
  return g;
}
}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int n = quick ? 256 : 512;
  const lab09::Graph small = image_graph(128, 128), big = image_graph(n, n);
  const double ek = 1e3 * lab::median_of_3([&] { lab09::edmonds_karp(small); });
  const double bk_small = 1e3 * lab::median_of_3([&] { lab09::boykov_kolmogorov(small); });
  const double bk = 1e3 * lab::median_of_3([&] { lab09::boykov_kolmogorov(big); });
  const double engine = 1e3 * lab::median_of_3([&] {
    vseg::cluster::MaxFlow<std::int64_t> mf(big.n);
    for (const auto& e : big.edges) mf.add_edge(e.u, e.v, e.cap, e.rev_cap);
    for (std::uint32_t u = 0; u < big.n; ++u) mf.add_tweights(u, big.source_cap[u], big.sink_cap[u]);
    mf.solve();
  });
  std::printf("128 x 128: your Edmonds-Karp %.0f ms, your BK %.1f ms\n", ek, bk_small);
  std::printf("%d x %d: your BK %.0f ms, engine MaxFlow (graph construction included) %.0f ms\n", n, n, bk, engine);
  return 0;
}
