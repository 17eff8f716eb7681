// Corners on a smooth patch of edge surface moved onto it (volume/corner_refine.hpp): the 3 x 3
// eigen solver against its definition, spurious corners of a sphere onto the sphere, the
// corners of a crease and of a solid's corner kept, thread independence.
#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <cstdint>

#include "volume/corner_refine.hpp"

using namespace vseg;

namespace {

Grid grid100() {  // 1 mm voxels, the box [0, 99]^3
  Grid g;
  g.dims = {100, 100, 100};
  return g;
}

std::uint64_t next(std::uint64_t& s) {
  s += 0x9E3779B97F4A7C15ull;
  std::uint64_t z = s;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double uniform(std::uint64_t& s) { return double(next(s) >> 11) / 9007199254740992.0; }

// Edge points of the sphere |x - c| = R (radial normals), on a lattice of about `step` mm.
CannyResult sphere_edges(Vec3 c, double R, double step) {
  CannyResult e;
  const double pi = 3.14159265358979323846;
  const int rings = int(std::ceil(pi * R / step));
  for (int i = 0; i <= rings; ++i) {
    const double th = pi * i / rings;
    const int around = std::max(1, int(std::ceil(2 * pi * R * std::sin(th) / step)));
    for (int j = 0; j < around; ++j) {
      const double ph = 2 * pi * j / around;
      const Vec3 n{std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
      e.position.push_back(c + R * n);
      e.normal.push_back(n);
    }
  }
  return e;
}

}  // namespace

TEST_CASE("sym3_eigen: A v = lambda v, orthonormal vectors, eigenvalues in descending order") {
  std::uint64_t s = 5;
  for (int trial = 0; trial < 200; ++trial) {
    double a[6];
    for (double& x : a) x = 4 * uniform(s) - 2;
    if (trial % 3 == 0) a[3] = a[4] = a[5] = 0;       // diagonal
    if (trial % 5 == 0) a[1] = a[0], a[3] = a[5] = 0;  // a repeated eigenvalue, possibly
    double lambda[3], v[3][3];
    sym3_eigen(a, lambda, v);
    const double m[3][3] = {{a[0], a[3], a[4]}, {a[3], a[1], a[5]}, {a[4], a[5], a[2]}};
    CHECK(lambda[0] >= lambda[1]);
    CHECK(lambda[1] >= lambda[2]);
    for (int k = 0; k < 3; ++k) {
      for (int r = 0; r < 3; ++r) {
        double av = 0;
        for (int c = 0; c < 3; ++c) av += m[r][c] * v[c][k];
        CHECK(std::fabs(av - lambda[k] * v[r][k]) < 1e-12);
      }
      for (int l = 0; l < 3; ++l) {
        double d = 0;
        for (int r = 0; r < 3; ++r) d += v[r][k] * v[r][l];
        CHECK(std::fabs(d - (k == l ? 1.0 : 0.0)) < 1e-12);
      }
    }
    CHECK(std::fabs(lambda[0] + lambda[1] + lambda[2] - (a[0] + a[1] + a[2])) < 1e-12);  // the trace
  }
}

TEST_CASE("refine_corners: spurious corners of a sphere go onto it, a crease's and a cube corner's stay") {
  const Vec3 c0{20, 20, 20};
  const double R = 12;
  CannyResult e = sphere_edges(c0, R, 0.4);
  // A crease (the planes x = 50 and y = 50, x, y <= 50) and a cube corner (x, y, z = 70) far away.
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 20; ++j) {
      const double u = 0.25 * i, w = 0.25 * j;
      e.position.push_back({50, 50 - u, 45 + w}), e.normal.push_back({1, 0, 0});
      e.position.push_back({50 - u, 50, 45 + w}), e.normal.push_back({0, 1, 0});
      e.position.push_back({70, 70 - u, 70 - w}), e.normal.push_back({1, 0, 0});
      e.position.push_back({70 - u, 70, 70 - w}), e.normal.push_back({0, 1, 0});
      e.position.push_back({70 - u, 70 - w, 70}), e.normal.push_back({0, 0, 1});
    }
  // A tilted plane 0.3 x + 0.95 z = 15 (unit normal up to rounding) meeting the box face z = 0
  // near (50, 20, 0).
  const Vec3 np = normalized(Vec3{0.3, 0, 0.95});
  for (int i = -8; i <= 8; ++i)
    for (int j = -8; j <= 8; ++j) {
      const double x = 50 + 0.25 * i, y = 20 + 0.25 * j;
      e.position.push_back({x, y, (15 * std::sqrt(0.09 + 0.9025) - np.x * x) / np.z}), e.normal.push_back(np);
    }
  Points corners;
  std::uint64_t s = 9;
  for (int k = 0; k < 40; ++k) {  // up to 0.3 mm off the sphere
    Vec3 d{uniform(s) - 0.5, uniform(s) - 0.5, uniform(s) - 0.5};
    d = normalized(d);
    corners.push_back(c0 + (R + 0.6 * uniform(s) - 0.3) * d);
  }
  corners.push_back({50.2, 49.9, 47.5});  // near the crease
  corners.push_back({69.8, 70.1, 69.9});  // near the cube corner
  corners.push_back({95, 95, 95});        // no edge point near
  corners.push_back({50.5, 20, 0.05});    // its plane's point lies below the box: kept
  const Points before = corners;
  const CornerRefineStats st = refine_corners(corners, e, grid100());
  double worst = 0, worst_before = 0;
  for (int k = 0; k < 40; ++k) {
    worst = std::max(worst, std::fabs(norm(corners[std::size_t(k)] - c0) - R));
    worst_before = std::max(worst_before, std::fabs(norm(before[std::size_t(k)] - c0) - R));
  }
  MESSAGE("sphere corners: worst distance to the sphere " << worst_before << " -> " << worst << " mm; moved " << st.moved
                                                           << ", kept " << st.kept);
  // Within 1.5 mm of a corner the sphere departs from its tangent plane by at most
  // 1.5^2 / (2 R) = 0.094 mm (the cap's sagitta); the fitted plane runs through the cap, about
  // half the sagitta from its apex and rim (measured 0.049).
  CHECK(worst_before > 0.25);
  CHECK(worst < 0.06);
  CHECK(st.moved == 40);
  CHECK(st.kept == 4);
  for (std::size_t k = 40; k < 44; ++k) CHECK(norm(corners[k] - before[k]) == 0.0);
  // 1 and 2 threads: the same points.
  const int saved = omp_get_max_threads();
  Points one = before, two = before;
  omp_set_num_threads(1);
  refine_corners(one, e, grid100());
  omp_set_num_threads(2);
  refine_corners(two, e, grid100());
  omp_set_num_threads(saved);
  for (std::size_t k = 0; k < one.size(); ++k) CHECK(norm(one[k] - two[k]) == 0.0);
}
