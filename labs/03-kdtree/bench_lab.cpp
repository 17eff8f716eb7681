// Lab 03, performance part: nanoseconds per nearest query (one thread, median of 3) of your
// tree and the engine's KdTree, with the queries in random order and in Morton order;
// build times. --quick: 200 000 points and queries instead of 2 000 000.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"
#include "spatial/kdtree.hpp"

namespace {
using Rng = lab::Rng;
}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const std::size_t n = quick ? 200000 : 2000000;
  Rng r{3};
  vseg::Points p, q;
  for (std::size_t i = 0; i < n; ++i) p.push_back({r.uniform(), r.uniform(), r.uniform()});
  for (std::size_t i = 0; i < n; ++i) q.push_back({r.uniform(), r.uniform(), r.uniform()});
  lab03::KdTree t;
  const double build_lab = lab::median_of_3([&] { t = lab03::build_kdtree(p, 16); });
  vseg::KdTree e;
  const double build_engine = lab::median_of_3([&] { e = vseg::KdTree(p); });
  const auto order = lab03::morton_order(q);
  volatile std::uint64_t sink = 0;
  auto run = [&](bool sorted, bool engine) {
    return lab::median_of_3([&] {
      std::uint64_t acc = 0;
      for (std::size_t k = 0; k < n; ++k) {
        const auto i = sorted ? order[k] : k;
        acc += engine ? e.nearest(q[i]).id : lab03::nearest(t, q[i]).id;
      }
      sink = sink + acc;
    }) * 1e9 / double(n);
  };
  std::printf("%zu points, %zu queries, one thread\n", n, n);
  std::printf("build: yours %.3f s, engine %.3f s\n", build_lab, build_engine);
  std::printf("%-16s %12s %12s\n", "ns per query", "random order", "Morton order");
  std::printf("%-16s %12.1f %12.1f\n", "yours", run(false, false), run(true, false));
  std::printf("%-16s %12.1f %12.1f\n", "engine", run(false, true), run(true, true));
  return 0;
}
