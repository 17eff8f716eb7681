// Lab 04, reference solution: three 1-D lower-envelope passes, one thread, columns gathered
// one at a time.
#include <cmath>
#include <limits>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"

namespace lab04 {
namespace {
constexpr double INF = std::numeric_limits<double>::infinity();
}

void envelope_1d(const double* f, std::int64_t n, double w, double* d, std::int64_t* arg) {
  std::vector<std::int64_t> v(std::size_t(n > 0 ? n : 1));
  std::vector<double> z(std::size_t(n > 0 ? n : 1) + 1);
  std::int64_t k = -1;
  auto g = [&](std::int64_t r) { return f[r] + w * double(r) * double(r); };
  for (std::int64_t q = 0; q < n; ++q) {
    if (f[q] == INF) continue;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -INF;
      z[1] = INF;
      continue;
    }
    double s;
    for (;;) {  // z[0] = -inf ends the loop at k = 0
      const std::int64_t r = v[std::size_t(k)];
      s = (g(q) - g(r)) / (2.0 * w * double(q - r));
      if (s <= z[std::size_t(k)]) --k;
      else break;
    }
    ++k;
    v[std::size_t(k)] = q;
    z[std::size_t(k)] = s;
    z[std::size_t(k) + 1] = INF;
  }
  if (k < 0) {
    for (std::int64_t q = 0; q < n; ++q) d[q] = INF, arg[q] = -1;
    return;
  }
  std::int64_t j = 0;
  for (std::int64_t q = 0; q < n; ++q) {
    while (z[std::size_t(j) + 1] < double(q)) ++j;
    const std::int64_t r = v[std::size_t(j)];
    d[q] = w * double(q - r) * double(q - r) + f[r];
    arg[q] = r;
  }
}

vseg::Volume<double> edt_squared(const vseg::Volume<std::uint8_t>& features, std::vector<std::uint32_t>* nearest) {
  const vseg::Grid& g = features.grid();
  vseg::Volume<double> D(g, INF);
  const std::int64_t nx = g.nx(), ny = g.ny(), nz = g.nz();
  const std::size_t N = g.num_voxels();
  std::vector<std::uint32_t> idx(nearest ? N : 0, 0xffffffffu);
  for (std::size_t i = 0; i < N; ++i)
    if (features.data[i]) {
      D.data[i] = 0;
      if (nearest) idx[i] = std::uint32_t(i);
    }
  const std::int64_t n_max = std::max({nx, ny, nz});
  std::vector<double> fin(static_cast<std::size_t>(n_max)), fout(static_cast<std::size_t>(n_max));
  std::vector<std::int64_t> arg(static_cast<std::size_t>(n_max));
  std::vector<std::uint32_t> iin(static_cast<std::size_t>(n_max));
  const double w[3] = {g.spacing.x * g.spacing.x, g.spacing.y * g.spacing.y, g.spacing.z * g.spacing.z};
  const std::int64_t n_axis[3] = {nx, ny, nz}, stride[3] = {1, nx, nx * ny};
  for (int a = 0; a < 3; ++a) {
    const std::int64_t n = n_axis[a], st = stride[a];
    // every line along axis a: its first voxel has index 0 on axis a
    for (std::size_t start = 0; start < N; ++start) {
      const std::int64_t i = std::int64_t(start) % nx, j = (std::int64_t(start) / nx) % ny, k = std::int64_t(start) / (nx * ny);
      if ((a == 0 && i != 0) || (a == 1 && j != 0) || (a == 2 && k != 0)) continue;
      for (std::int64_t q = 0; q < n; ++q) {
        fin[std::size_t(q)] = D.data[start + std::size_t(q * st)];
        if (nearest) iin[std::size_t(q)] = idx[start + std::size_t(q * st)];
      }
      envelope_1d(fin.data(), n, w[a], fout.data(), arg.data());
      for (std::int64_t q = 0; q < n; ++q) {
        D.data[start + std::size_t(q * st)] = fout[std::size_t(q)];
        if (nearest) idx[start + std::size_t(q * st)] = arg[std::size_t(q)] < 0 ? 0xffffffffu : iin[std::size_t(arg[std::size_t(q)])];
      }
    }
  }
  if (nearest) *nearest = std::move(idx);
  return D;
}

}  // namespace lab04
