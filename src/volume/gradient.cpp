// Central-difference gradient in mm (see gradient.hpp for the stencil).
#include "volume/gradient.hpp"

#include <cmath>

namespace vseg {

namespace {

// Calls f(n, gi, gj, gk) for every voxel; the interior of each row is a branch-free loop.
template <class F>
void for_each_gradient(const Volume<float>& v, F&& f) {
  const std::int64_t nx = v.nx(), ny = v.ny(), nz = v.nz();
  const float hx = float(0.5 / v.spacing.x), hy = float(0.5 / v.spacing.y), hz = float(0.5 / v.spacing.z);
  const float* d = v.data.data();
#pragma omp parallel for schedule(static)
  for (std::int64_t k = 0; k < nz; ++k) {
    for (std::int64_t j = 0; j < ny; ++j) {
      const std::int64_t row = nx * (j + ny * k);
      const float* c = d + row;
      const float* ym = d + nx * ((j > 0 ? j - 1 : j) + ny * k);
      const float* yp = d + nx * ((j + 1 < ny ? j + 1 : j) + ny * k);
      const float* zm = d + nx * (j + ny * (k > 0 ? k - 1 : k));
      const float* zp = d + nx * (j + ny * (k + 1 < nz ? k + 1 : k));
      for (std::int64_t i = 0; i < nx; ++i) {
        const std::int64_t im = i > 0 ? i - 1 : i, ip = i + 1 < nx ? i + 1 : i;
        f(std::size_t(row + i), (c[ip] - c[im]) * hx, (yp[i] - ym[i]) * hy, (zp[i] - zm[i]) * hz);
      }
    }
  }
}

}  // namespace

GradientField gradient_central(const Volume<float>& in) {
  GradientField g{Volume<float>(in.grid()), Volume<float>(in.grid()), Volume<float>(in.grid())};
  float* a = g.gi.data.data();
  float* b = g.gj.data.data();
  float* c = g.gk.data.data();
  for_each_gradient(in, [&](std::size_t n, float x, float y, float z) {
    a[n] = x;
    b[n] = y;
    c[n] = z;
  });
  return g;
}

Volume<float> gradient_magnitude(const Volume<float>& in) {
  Volume<float> m(in.grid());
  float* o = m.data.data();
  for_each_gradient(in, [&](std::size_t n, float x, float y, float z) { o[n] = std::sqrt(x * x + y * y + z * z); });
  return m;
}

}  // namespace vseg
