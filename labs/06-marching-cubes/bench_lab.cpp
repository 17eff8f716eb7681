// Lab 06, performance part: milliseconds to extract the iso-surface of a 256^3 volume (a
// smooth blobby field), yours and the engine's (OpenMP), median of 3. --quick: 128^3.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "common/lab.hpp"
#include "lab.hpp"
#include "surface/marching_cubes.hpp"

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  const int n = quick ? 128 : 256;
  vseg::Volume<float> v(n, n, n, 0.0f);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double x = 12.0 * i / n, y = 12.0 * j / n, z = 12.0 * k / n;
        v(i, j, k) = float(std::sin(x) * std::cos(y) + std::sin(y) * std::cos(z) + std::sin(z) * std::cos(x));
      }
  const lab06::CaseTable table = lab06::build_case_table();
  auto median3 = [](auto fn) { return lab::median_of_3(fn) * 1e3; };
  std::size_t faces = 0, faces_engine = 0;
  const double yours = median3([&] { faces = lab06::marching_cubes_table(v, 0.3f, table).num_faces(); });
  const double engine = median3([&] { faces_engine = vseg::marching_cubes(v, 0.3f).num_faces(); });
  std::printf("%d^3 voxels (a gyroid-like field, iso 0.3): yours %.0f ms (%zu faces), engine %.0f ms (%zu faces)\n", n,
              yours, faces, engine, faces_engine);
  std::printf("per voxel: yours %.1f ns, engine %.1f ns\n", yours * 1e6 / double(v.num_voxels()),
              engine * 1e6 / double(v.num_voxels()));
  return 0;
}
