// Lab 05, performance part: eq. 4.5 on a 96^3 volume (sphere shell and plane edges, K = 0.8),
// your propagation beside the engine's sizing_field_eq45 (OpenMP), and your brute force on
// a 32^3 crop to show its O(N E) cost; median of 3. --quick: 48^3 and 24^3.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"
#include "volume/edt.hpp"
#include "volume/lfs.hpp"
#include "volume/medial_axis.hpp"
#include "volume/sizing.hpp"

namespace {
struct Input {
  vseg::Grid g;
  std::vector<std::uint32_t> edges;
  std::vector<float> lfs;
  std::vector<std::uint32_t> nearest;  // nearest edge voxel of every voxel (the engine's seed)
};
Input make(int n) {
  vseg::Volume<std::uint8_t> m(n, n, n, 0);
  const double c = 0.5 * (n - 1), R = 0.3 * n;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double r = std::sqrt((i - c) * (i - c) + (j - c) * (j - c) + (k - 0.6 * n) * (k - 0.6 * n));
        m(i, j, k) = std::fabs(r - R) < 0.5 || k == 2;
      }
  std::vector<std::uint32_t> nearest;
  const auto D = vseg::edt(m, &nearest);
  Input in{m.grid(), {}, {}, nearest};
  for (std::size_t v = 0; v < m.data.size(); ++v)
    if (m.data[v]) in.edges.push_back(std::uint32_t(v));
  in.lfs = vseg::local_feature_size(vseg::medial_axis(D, nearest), in.edges);
  return in;
}
}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int n = quick ? 48 : 96, nb = quick ? 24 : 32;
  const Input big = make(n), small = make(nb);
  const double prop = 1e3 * lab::median_of_3([&] { lab05::sizing_propagate(big.g, big.edges, big.lfs, 0.8); });
  const double engine = 1e3 * lab::median_of_3([&] { vseg::sizing_field_eq45(big.g, big.edges, big.lfs, 0.8); });
  const double engine_seeded = 1e3 * lab::median_of_3([&] { vseg::sizing_field_eq45(big.g, big.edges, big.lfs, 0.8, nullptr, &big.nearest); });
  const double brute = 1e3 * lab::median_of_3([&] { lab05::sizing_brute(small.g, small.edges, small.lfs, 0.8); });
  const double prop_small = 1e3 * lab::median_of_3([&] { lab05::sizing_propagate(small.g, small.edges, small.lfs, 0.8); });
  std::printf("%d^3 voxels, %zu edge voxels: your propagation %.0f ms (%.0f ns/voxel), engine %.0f ms, engine seeded with the EDT's nearest-edge map %.0f ms\n", n,
              big.edges.size(), prop, prop * 1e6 / double(big.g.num_voxels()), engine, engine_seeded);
  std::printf("%d^3 voxels, %zu edge voxels: your brute force %.0f ms, your propagation %.1f ms\n", nb,
              small.edges.size(), brute, prop_small);
  return 0;
}
