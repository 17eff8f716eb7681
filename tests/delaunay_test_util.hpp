// Inputs and oracles shared by the tests of src/delaunay (tests/test_delaunay_*.cpp).
#pragma once
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "core/mesh.hpp"
#include "delaunay/triangulation.hpp"
#include "delaunay/validate.hpp"

namespace vseg::testing {

using i128 = __int128;

// orient3d of small-integer points (stored in doubles), exactly.
inline i128 orient_i128(const double* a, const double* b, const double* c, const double* d) {
  i128 u[3], v[3], w[3];
  for (int i = 0; i < 3; ++i) {
    u[i] = i128(b[i]) - i128(a[i]);
    v[i] = i128(c[i]) - i128(a[i]);
    w[i] = i128(d[i]) - i128(a[i]);
  }
  return u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0]);
}

// n points uniform in the unit cube.
inline Points random_points(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Points p;
  for (std::size_t i = 0; i < n; ++i) p.push_back({u(rng), u(rng), u(rng)});
  return p;
}

// n points uniform in the cube [lo, hi]^3, drawn from rng (x, y, z of each in turn).
inline Points random_points(std::size_t n, double lo, double hi, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(lo, hi);
  Points p;
  for (std::size_t i = 0; i < n; ++i) p.push_back({u(rng), u(rng), u(rng)});
  return p;
}

// The 8 corners of the cube [0, side]^3, then n points uniform in [margin, side - margin]^3.
inline Points cube_corners_and_random(double side, std::size_t n, double margin, std::mt19937& rng) {
  Points p;
  for (int c = 0; c < 8; ++c) p.push_back({c & 1 ? side : 0.0, c & 2 ? side : 0.0, c & 4 ? side : 0.0});
  const Points inner = random_points(n, margin, side - margin, rng);
  for (std::size_t i = 0; i < inner.size(); ++i) p.push_back(inner[i]);
  return p;
}

// The n^3 integer points of [0, n-1]^3, x fastest.
inline Points grid_points(int n) {
  Points p;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) p.push_back({double(i), double(j), double(k)});
  return p;
}

// The finite tets as sorted quadruples of input indices (comparable across constructions).
inline std::vector<std::array<std::uint32_t, 4>> tet_set(const Triangulation& t) {
  std::vector<std::array<std::uint32_t, 4>> s;
  for (TetId i = 0; i < t.num_slots(); ++i) {
    if (!t.is_live(i) || t.is_ghost(i)) continue;
    std::array<std::uint32_t, 4> q;
    for (int k = 0; k < 4; ++k) q[std::size_t(k)] = t.input_id[t.tet_v[4 * i + TetId(k)]];
    std::sort(q.begin(), q.end());
    s.push_back(q);
  }
  std::sort(s.begin(), s.end());
  return s;
}

// validate() passes, and with brute the O(#T #V) empty-sphere oracle too.
inline void require_valid(const Triangulation& t, bool brute) {
  const ValidationReport r = validate(t);
  INFO(r.summary());
  REQUIRE(r.ok());
  if (brute) {
    const ValidationReport b = check_empty_spheres(t);
    INFO(b.summary());
    REQUIRE(b.ok());
  }
}

}  // namespace vseg::testing
