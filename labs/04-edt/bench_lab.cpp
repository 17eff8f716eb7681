// Lab 04, performance part: milliseconds for the squared EDT (with the nearest-feature map)
// of a 256^3 volume whose features are a sphere shell (an edge surface), yours and the
// engine's (OpenMP, all threads), median of 3. --quick: 128^3.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include <omp.h>

#include "common/lab.hpp"
#include "lab.hpp"
#include "volume/edt.hpp"

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int n = quick ? 128 : 256;
  vseg::Volume<std::uint8_t> f(n, n, n, 0);
  f.spacing = {0.8, 0.8, 1.5};
  const double c = 0.5 * (n - 1), R = 0.35 * n;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double r = std::sqrt((i - c) * (i - c) + (j - c) * (j - c) + (k - c) * (k - c));
        f(i, j, k) = std::fabs(r - R) < 0.5;
      }
  auto median3 = [](auto fn) { return lab::median_of_3(fn) * 1e3; };
  std::vector<std::uint32_t> near;
  const double yours = median3([&] { lab04::edt_squared(f, &near); });
  const double engine = median3([&] { vseg::edt_squared(f, &near); });
  const double engine1 = median3([&] {
    omp_set_num_threads(1);
    vseg::edt_squared(f, &near);
  });
  std::printf("%d^3 voxels, sphere shell features, with the nearest-feature map\n", n);
  std::printf("yours: %.0f ms   engine, %d threads: %.0f ms   engine, 1 thread: %.0f ms\n", yours,
              omp_get_num_procs(), engine, engine1);
  std::printf("per voxel: yours %.1f ns, engine 1 thread %.1f ns\n", yours * 1e6 / double(f.num_voxels()),
              engine1 * 1e6 / double(f.num_voxels()));
  return 0;
}
