// Lab 02, performance part: seconds to triangulate n random points (median of 3) by your
// naive and walking Bowyer-Watson, the walk in input and in BRIO order, and the engine's
// Triangulation (one thread). --quick: smaller n.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vector>

#include "common/lab.hpp"
#include "delaunay/spatial_sort.hpp"
#include "delaunay/triangulation.hpp"
#include "lab.hpp"

namespace {
using Rng = lab::Rng;
}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  std::printf("%8s %10s %12s %12s %12s %12s\n", "n", "naive s", "walk s", "walk+BRIO s", "engine s", "steps/pt");
  for (std::size_t n : quick ? std::vector<std::size_t>{2000, 20000} : std::vector<std::size_t>{2000, 8000, 100000, 400000}) {
    Rng r{n};
    vseg::Points p;
    for (std::size_t i = 0; i < n; ++i) p.push_back({r.uniform(), r.uniform(), r.uniform()});
    std::vector<std::uint32_t> order(n);
    for (std::uint32_t i = 0; i < n; ++i) order[i] = i;
    vseg::brio_sort({p.x.data(), p.y.data(), p.z.data(), 1}, order);
    const double naive = n <= 8000 ? lab::median_of_3([&] { lab02::delaunay_naive(p); }) : -1;
    lab02::WalkStats ws, bs;
    const double walk = n <= 100000 ? lab::median_of_3([&] { lab02::delaunay_walk(p, nullptr, &ws); }) : -1;
    const double brio = lab::median_of_3([&] { lab02::delaunay_walk(p, &order, &bs); });
    const double engine = lab::median_of_3([&] { vseg::Triangulation t(p); });
    std::printf("%8zu %10.3f %12.3f %12.3f %12.3f %5.1f / %4.1f\n", n, naive, walk, brio, engine,
                double(ws.walk_steps) / double(n), double(bs.walk_steps) / double(n));
  }
  std::printf("(-1: not run, too slow; steps/pt: walk steps per point, input order / BRIO order)\n");
  return 0;
}
