// Triangulation against the plain Bowyer-Watson of bowyer_watson_reference.hpp: the same
// tet set, as sorted quadruples of input indices, on generic and on degenerate input (the
// Delaunay triangulation is unique under the simulation of simplicity by input index).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/error.hpp"
#include "delaunay/bowyer_watson_reference.hpp"
#include "delaunay_test_util.hpp"

using namespace vseg;
using namespace vseg::testing;

namespace {

// Builds both and compares; returns the number of tets.
std::size_t require_same(const Points& p) {
  const auto reference = bowyer_watson_reference(p);
  Triangulation t(p);
  require_valid(t, false);
  const auto fast = tet_set(t);
  CHECK(fast.size() == reference.size());
  REQUIRE(fast == reference);
  return fast.size();
}

Points shuffled(const Points& p, std::uint64_t seed) {
  std::vector<std::size_t> order(p.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), std::mt19937_64(seed));
  Points q;
  for (std::size_t i : order) q.push_back(p[i]);
  return q;
}

// Integer points with x^2 + y^2 + z^2 == r2: exactly cospherical.
Points sphere_points(int r2) {
  Points p;
  const int r = int(std::sqrt(double(r2))) + 1;
  for (int x = -r; x <= r; ++x)
    for (int y = -r; y <= r; ++y)
      for (int z = -r; z <= r; ++z)
        if (x * x + y * y + z * z == r2) p.push_back({double(x), double(y), double(z)});
  return p;
}

}  // namespace

TEST_CASE("reference Bowyer-Watson: random points, several seeds") {
  for (auto [n, seed] : {std::pair<std::size_t, std::uint64_t>{5, 1}, {40, 2}, {300, 3}, {1500, 4}, {1500, 5}}) {
    CAPTURE(n);
    CAPTURE(seed);
    const std::size_t tets = require_same(random_points(n, seed));
    CHECK(tets >= n - 4);
  }
}

TEST_CASE("reference Bowyer-Watson: a 6^3 integer grid (every cube cospherical), in two input orders") {
  const Points grid = grid_points(6);
  CHECK(require_same(grid) > 5 * 5 * 5 * 5);  // at least 5 tets per cube
  for (std::uint64_t seed : {7, 8}) require_same(shuffled(grid, seed));
}

TEST_CASE("reference Bowyer-Watson: cospherical points, with and without the centre") {
  Points p = sphere_points(1105);  // 5 * 13 * 17: many representations as a sum of three squares
  REQUIRE(p.size() > 150);
  require_same(p);
  p.push_back({0, 0, 0});  // its cavity is every tet
  require_same(p);
  require_same(shuffled(p, 9));
  // The corners of a cube and of a cuboctahedron around them: two spheres.
  Points q = sphere_points(3);
  const Points mid = sphere_points(2);
  for (std::size_t i = 0; i < mid.size(); ++i) q.push_back(mid[i]);
  require_same(q);
}

TEST_CASE("reference Bowyer-Watson: points with duplicates (the smallest index of a group is kept)") {
  Points p = random_points(800, 10);
  for (std::size_t i = 0; i < 200; ++i) p.push_back(p[(i * 13) % 800]);
  require_same(shuffled(p, 11));
  Points g = grid_points(5);
  const std::size_t n = g.size();
  for (std::size_t i = 0; i < n; i += 3) g.push_back(g[i]);
  g.push_back({-0.0, 0.0, -0.0});  // equal to (0, 0, 0)
  require_same(shuffled(g, 12));
}

TEST_CASE("reference Bowyer-Watson: points on planes, collinear runs, a flat start") {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(0, 1);
  Points p;
  for (int k = 0; k < 30; ++k) p.push_back({double(k), 0.0, 0.0});  // collinear, then coplanar first points
  for (int k = 0; k < 30; ++k) p.push_back({double(k % 6), double(k / 6), 0.0});
  for (int i = 0; i < 300; ++i) {
    const double a = u(rng), b = u(rng);
    switch (i % 3) {
      case 0: p.push_back({a, b, 0.0}); break;
      case 1: p.push_back({a, b, 1.0}); break;
      default: p.push_back({0.5, a, b}); break;
    }
  }
  require_same(p);
  Points flat;
  for (int i = 0; i < 20; ++i) flat.push_back({double(i % 5), double(i / 5), 3.0});
  CHECK_THROWS_AS(bowyer_watson_reference(flat), Error);
}
