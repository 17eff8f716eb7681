// Test-only analytic phantoms: a ball and an axis-aligned box rasterised with supersampling
// (partial-volume voxels get the covered fraction), with their exact signed distances.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include "volume/volume.hpp"

namespace vseg::testing {

// Signed distance (mm, negative inside) of a ball / box in index-space mm coordinates
// (p = index * spacing, origin 0, identity direction).
struct Ball {
  Vec3 c;
  double r;
  double sdf(Vec3 p) const { return norm(p - c) - r; }
};
struct Box {
  Vec3 lo, hi;
  double sdf(Vec3 p) const {
    Vec3 q;
    for (int a = 0; a < 3; ++a) q[a] = std::max(lo[a] - p[a], p[a] - hi[a]);
    const double m = std::max({q.x, q.y, q.z});
    if (m <= 0) return m;
    Vec3 o{std::max(q.x, 0.0), std::max(q.y, 0.0), std::max(q.z, 0.0)};
    return norm(o);
  }
};

// inside value `fg`, outside `bg`, ss^3 samples per voxel near the surface, plus Gaussian
// noise of standard deviation `noise` (fixed seed).
template <class Shape>
Volume<float> rasterize(const Shape& s, std::int64_t nx, std::int64_t ny, std::int64_t nz, Vec3 spacing,
                        float bg, float fg, int ss = 6, float noise = 0, unsigned seed = 1) {
  Volume<float> v(nx, ny, nz, bg);
  v.spacing = spacing;
  const double half = 0.5 * norm(spacing);
  std::mt19937 rng(seed);
  std::normal_distribution<float> nd(0.f, 1.f);
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i) {
        const Vec3 p{double(i) * spacing.x, double(j) * spacing.y, double(k) * spacing.z};
        const double d = s.sdf(p);
        double frac;
        if (d > half) frac = 0;
        else if (d < -half) frac = 1;
        else {
          int in = 0;
          for (int c = 0; c < ss; ++c)
            for (int b = 0; b < ss; ++b)
              for (int a = 0; a < ss; ++a) {
                const Vec3 q{p.x + ((a + 0.5) / ss - 0.5) * spacing.x, p.y + ((b + 0.5) / ss - 0.5) * spacing.y,
                             p.z + ((c + 0.5) / ss - 0.5) * spacing.z};
                in += s.sdf(q) < 0;
              }
          frac = double(in) / double(ss * ss * ss);
        }
        v(i, j, k) = float(bg + (fg - bg) * frac) + (noise > 0 ? noise * nd(rng) : 0.f);
      }
  return v;
}

}  // namespace vseg::testing
