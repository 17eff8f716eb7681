// Tests of the adaptation kernels of src/mesh (edge_split, variational, sizing_sampler):
// eq. 4.1 and the sampler by hand, eq. 4.2-4.3 on uniform and linear fields (hand-computed
// positions and counts), crossings with synthetic planar edge surfaces, the filter against
// an O(n^2) twin, eq. 4.4 against a 1-ring scan of the TetMesh, the attraction onto a plane
// and a corner, and the boundary refinement's candidates.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <numbers>
#include <random>
#include <vector>

#include "core/error.hpp"
#include "mesh/edge_split.hpp"
#include "mesh/sizing_sampler.hpp"
#include "mesh/variational.hpp"

using namespace vseg;

namespace {

Grid make_grid(std::int64_t nx, std::int64_t ny, std::int64_t nz, Vec3 spacing = {1, 1, 1}, Vec3 origin = {0, 0, 0}) {
  Grid g;
  g.dims = {nx, ny, nz};
  g.spacing = spacing;
  g.origin = origin;
  return g;
}

Volume<float> field(const Grid& g, const std::function<double(double, double, double)>& f) {
  Volume<float> v(g);
  for (std::int64_t k = 0; k < g.nz(); ++k)
    for (std::int64_t j = 0; j < g.ny(); ++j)
      for (std::int64_t i = 0; i < g.nx(); ++i) v(i, j, k) = float(f(double(i), double(j), double(k)));
  return v;
}

Volume<float> uniform(double h, std::int64_t n = 32) {
  return field(make_grid(n, n, n), [h](double, double, double) { return h; });
}

// A synthetic edge detector output: every voxel (i, j, k) of column i = `column` is an edge
// voxel, at position (x, y(j) + dy, z(k)) with y, z of its centre, normal `normal` (axis-
// aligned grids).
struct PlaneSpec {
  std::int64_t column;
  double x;
  Vec3 normal;
  double dy = 0;
};
CannyResult plane_edges(const Grid& g, const std::vector<PlaneSpec>& planes) {
  CannyResult r;
  r.edges = Volume<std::uint8_t>(g);
  for (std::int64_t k = 0; k < g.nz(); ++k)
    for (std::int64_t j = 0; j < g.ny(); ++j)
      for (std::int64_t i = 0; i < g.nx(); ++i)
        for (const PlaneSpec& p : planes)
          if (p.column == i) {
            r.edges(i, j, k) = 1;
            r.voxel.push_back(std::uint32_t(g.index(i, j, k)));
            r.position.push_back({p.x, g.index_to_world({double(i), double(j), double(k)}).y + p.dy,
                                  g.index_to_world({double(i), double(j), double(k)}).z});
            r.normal.push_back(normalized(p.normal));
            r.magnitude.push_back(1);
          }
  return r;
}

Vec3 at(const Points& p, std::size_t i) { return p[i]; }

}  // namespace

// ---- eq. 4.1 and the sampler ----------------------------------------------------------

TEST_CASE("eq. 4.1 by hand: l_H = ||AB|| (1/h(A) + 1/h(B)) / 2") {
  CHECK(control_length({0, 0, 0}, {3, 4, 0}, 2, 2) == doctest::Approx(2.5));   // 5 * (1/2 + 1/2) / 2
  CHECK(control_length({0, 0, 0}, {3, 4, 0}, 1, 4) == doctest::Approx(3.125)); // 5 * (1 + 1/4) / 2
  CHECK(control_length({1, 1, 1}, {1, 1, 1}, 1, 1) == 0);
  const Volume<float> h = uniform(2.0);
  const SizingSampler s(h);
  CHECK(control_length(s, {1, 2, 3}, {4, 6, 3}) == doctest::Approx(2.5));
  // Linear field h = 1 + x / 2 (index = world here): h(2) = 2, h(6) = 4.
  const Volume<float> lin = field(make_grid(20, 4, 4), [](double i, double, double) { return 1 + i / 2; });
  const SizingSampler sl(lin);
  CHECK(control_length(sl, {2, 1, 1}, {6, 1, 1}) == doctest::Approx(4 * (0.5 + 0.25) / 2));
}

TEST_CASE("SizingSampler: trilinear in index space, clamped, floored") {
  // h = 1 + x/2: linear in the index, so trilinear sampling reproduces it exactly.
  const Volume<float> lin = field(make_grid(20, 4, 4), [](double i, double, double) { return 1 + i / 2; });
  const SizingSampler s(lin);
  CHECK(s({2.5, 1.3, 1.7}) == doctest::Approx(2.25));
  CHECK(s({-5, 1, 1}) == doctest::Approx(1.0));    // clamped to voxel 0
  CHECK(s({100, 9, -3}) == doctest::Approx(10.5)); // clamped to voxel 19
  CHECK(s.max_h() == doctest::Approx(10.5));
  // 2x2x2 corners 1..8: the centre is their mean; a face centre the mean of its four.
  Volume<float> c(make_grid(2, 2, 2));
  for (int n = 0; n < 8; ++n) c.data[std::size_t(n)] = float(n + 1);
  const SizingSampler sc(c);
  CHECK(sc({0.5, 0.5, 0.5}) == doctest::Approx(4.5));
  CHECK(sc({0.5, 0.5, 0}) == doctest::Approx(2.5));   // (1 + 2 + 3 + 4) / 4
  CHECK(sc({1, 0.25, 1}) == doctest::Approx(6.5));    // x = 1, z = 1: 6 + 0.25 (8 - 6)
  // Spacing and origin: world = origin + spacing * index.
  const Volume<float> g2 = field(make_grid(8, 4, 4, {2, 1, 0.5}, {10, 0, 0}), [](double i, double, double k) { return 1 + i + k; });
  const SizingSampler s2(g2);
  CHECK(s2({13, 1, 0.75}) == doctest::Approx(1 + 1.5 + 1.5));
  // An infinite voxel only affects points within one voxel of it; NaN and tiny give the floor.
  Volume<float> inf = uniform(3.0, 8);
  inf(7, 7, 7) = INFINITY;
  inf(0, 0, 0) = NAN;
  const SizingSampler si(inf, 0.25);
  CHECK(si({6, 6, 6}) == doctest::Approx(3.0));
  CHECK(std::isinf(si({6.5, 6.5, 6.5})));
  CHECK(si({0, 0, 0}) == doctest::Approx(0.25));
  CHECK(std::isinf(si.max_h()));
  CHECK_THROWS_AS(SizingSampler(inf, 0), Error);
}

// ---- eq. 4.2-4.3 -----------------------------------------------------------------------

TEST_CASE("eq. 4.2-4.3, uniform h: the hand-computed points") {
  // h = 2, ||AB|| = 6: l_H = 3. Halving until l_H < 0.1: 32 sub-edges of 0.1875 mm, l_H
  // 0.09375 each (exact in binary). S_i = (i + 1) 0.09375 passes 1 at i = 10 (Q_10 at
  // 1.875 mm) and 2 at i = 21 (Q_21 at 3.9375 mm); it never exceeds 3.
  const Volume<float> h = uniform(2.0);
  const SizingSampler s(h);
  const std::vector<Vec3> p = split_edge(s, {1, 5, 5}, {7, 5, 5});
  REQUIRE(p.size() == 2);
  CHECK(p[0].x == 2.875);
  CHECK(p[1].x == 4.9375);
  CHECK(p[0].y == 5);
  CHECK(p[1].z == 5);
  // Reversed edge: the points from B's side, in order from the new A.
  const std::vector<Vec3> r = split_edge(s, {7, 5, 5}, {1, 5, 5});
  REQUIRE(r.size() == 2);
  CHECK(r[0].x == 7 - 1.875);
  CHECK(r[1].x == 7 - 3.9375);
}

TEST_CASE("eq. 4.2-4.3, uniform h: count = round(l_H) - 1 with the min_tail rule") {
  // h = 1; l_H(AB) = ||AB||. Hand count (points at i = floor(k / delta) with delta the
  // sub-edge length, kept while l_H(Q_i B) >= 0.5):
  //   0.9: none; 1.2: k = 1 at 0.98 leaves 0.22 -> none; 2.4: 1 (k = 2 at 1.95 leaves 0.45);
  //   2.7: 2; 3.4: 2 (k = 3 at 2.975 leaves 0.425); 3.6: 3 (k = 3 at 2.98 leaves 0.62).
  const Volume<float> h = uniform(1.0, 16);
  const SizingSampler s(h);
  //   3.52: 3 (k = 3 at Q_54 = 2.97 leaves 0.55, though Q_55 would leave 0.495).
  const std::pair<double, std::size_t> cases[] = {{0.9, 0}, {1.2, 0}, {2.4, 1}, {2.7, 2}, {3.4, 2},
                                                  {3.52, 3}, {3.6, 3}, {9.3, 8}};
  for (auto [L, expected] : cases) {
    CAPTURE(L);
    const std::vector<Vec3> p = split_edge(s, {2, 3, 3}, {2 + L, 3, 3});
    CHECK(p.size() == expected);
    for (std::size_t k = 0; k < p.size(); ++k) {  // spacing h: the k-th point within T below k + 1
      CHECK(p[k].x - 2 <= double(k + 1));
      CHECK(p[k].x - 2 > double(k + 1) - 0.1);
    }
  }
  // The literal rule (min_tail = 0): 3.4 gives its third point (at 2.975).
  SplitParams literal;
  literal.min_tail = 0;
  const std::vector<Vec3> p = split_edge(s, {2, 3, 3}, {5.4, 3, 3}, literal);
  REQUIRE(p.size() == 3);
  CHECK(p[2].x - 2 == doctest::Approx(2.975));
}

TEST_CASE("eq. 4.2-4.3: T sets the precision; the depth guard") {
  const Volume<float> h = uniform(1.0, 16);
  const SizingSampler s(h);
  // L = 3.3: T = 0.1 -> 64 sub-edges of 0.0515625, first point at 19 * 0.0515625 = 0.9796875;
  // T = 0.01 -> 512 sub-edges of 0.00644531..., first point at 155 * 3.3 / 512.
  SplitParams coarse, fine;
  fine.T = 0.01;
  const std::vector<Vec3> pc = split_edge(s, {1, 2, 2}, {4.3, 2, 2}, coarse);
  const std::vector<Vec3> pf = split_edge(s, {1, 2, 2}, {4.3, 2, 2}, fine);
  REQUIRE(pc.size() == 2);
  REQUIRE(pf.size() == 2);
  CHECK(pc[0].x - 1 == doctest::Approx(0.9796875));
  CHECK(pf[0].x - 1 == doctest::Approx(155 * 3.3 / 512));
  CHECK(std::abs(pf[0].x - 2) < 0.01);
  CHECK(std::abs(pc[0].x - 2) > 0.01);
  // Guard at depth 2: four sub-edges of l_H 0.75; sums 0.75, 1.5, 2.25, 3 -> Q_1 (0.75), Q_2 (1.5).
  SplitParams shallow;
  shallow.max_depth = 2;
  const std::vector<Vec3> pg = split_edge(s, {1, 2, 2}, {4, 2, 2}, shallow);
  REQUIRE(pg.size() == 2);
  CHECK(pg[0].x == 1.75);
  CHECK(pg[1].x == 2.5);
  // l_H = T exactly is divided again (eq. 4.2 stops at l_H < T): L = 3, T = 0.75 gives
  // sub-edges 1.5, 0.75 (divided), 0.375: points at Q_2 = 0.75 and Q_5 = 1.875 (with sub-edges
  // of 0.75 the second would be at 1.5).
  SplitParams t75;
  t75.T = 0.75;
  const std::vector<Vec3> pt = split_edge(s, {1, 2, 2}, {4, 2, 2}, t75);
  REQUIRE(pt.size() == 2);
  CHECK(pt[0].x == 1.75);
  CHECK(pt[1].x == 2.875);
  SplitParams bad;
  bad.T = 1;
  CHECK_THROWS_AS(split_edge(s, {1, 2, 2}, {4, 2, 2}, bad), Error);
  bad.T = 0;
  CHECK_THROWS_AS(split_edge(s, {1, 2, 2}, {4, 2, 2}, bad), Error);
}

TEST_CASE("eq. 4.2-4.3, linear h: points at unit control length of the exact integral") {
  // h = 1 + x/8 along x (exact in float and reproduced by the sampler). Halving to l_H < T
  // makes S a trapezoid rule of int dx / h, so the k-th point X_k satisfies
  //   F(X_k) in (k - T, k],  F(x) = 8 ln((8 + x) / (8 + x_A)),
  // up to the trapezoid error (< 1e-3 here). F(40.5) from x_A = 0.5 is 13.93: 13 points.
  const Volume<float> h = field(make_grid(64, 4, 4), [](double i, double, double) { return 1 + i / 8; });
  const SizingSampler s(h);
  const double xa = 0.5, xb = 40.5;
  const std::vector<Vec3> p = split_edge(s, {xa, 1, 2}, {xb, 1, 2});
  REQUIRE(p.size() == 13);
  auto F = [&](double x) { return 8 * std::log((8 + x) / (8 + xa)); };
  for (std::size_t k = 0; k < p.size(); ++k) {
    CAPTURE(k);
    CHECK(F(p[k].x) <= double(k + 1) + 1e-3);
    CHECK(F(p[k].x) > double(k + 1) - 0.1 - 1e-3);
  }
  // Hand values: X_1 = 8.5 e^(1/8) - 8 = 1.6318 and X_13 = 8.5 e^(13/8) - 8 = 35.1666, each
  // within T h(X) below.
  CHECK(p[0].x <= 1.6318 + 1e-3);
  CHECK(p[0].x > 1.6318 - 0.1 * 1.21);
  CHECK(p[12].x <= 35.1666 + 1e-2);
  CHECK(p[12].x > 35.1666 - 0.1 * 5.4);
  // Growing spacing: the field doubles the size along the edge.
  CHECK(p[12].x - p[11].x > 3 * (p[1].x - p[0].x));
}

// ---- crossings -------------------------------------------------------------------------

TEST_CASE("walk_voxels: the voxels of a segment in order, clipped to the grid") {
  const Grid g = make_grid(10, 10, 10);
  const std::vector<WalkVoxel> w = walk_voxels(g, {0.2, 0.2, 0.2}, {3.2, 0.2, 0.2});
  REQUIRE(w.size() == 4);
  for (std::size_t i = 0; i < 4; ++i) CHECK(w[i].voxel == g.index(std::int64_t(i), 0, 0));
  CHECK(w[0].t0 == 0);
  CHECK(w[0].t1 == doctest::Approx(0.1));  // leaves voxel 0 at x = 0.5
  CHECK(w[3].t1 == 1);
  // A diagonal walk is 6-connected, from A's voxel to B's voxel, t increasing.
  const std::vector<WalkVoxel> d = walk_voxels(g, {1.1, 2.3, 0.9}, {7.4, 5.2, 8.6});
  CHECK(d.front().voxel == g.index(1, 2, 1));
  CHECK(d.back().voxel == g.index(7, 5, 9));
  CHECK(d.size() == 1 + 6 + 3 + 8);
  for (std::size_t i = 1; i < d.size(); ++i) CHECK(d[i].t0 >= d[i - 1].t0);
  // Outside parts are not walked.
  const std::vector<WalkVoxel> o = walk_voxels(g, {-5, 3, 3}, {2, 3, 3});
  REQUIRE(o.size() == 3);
  CHECK(o[0].voxel == g.index(0, 3, 3));
  CHECK(o[0].t0 == doctest::Approx(4.5 / 7));
  CHECK(walk_voxels(g, {-5, 30, 3}, {2, 30, 3}).empty());
}

TEST_CASE("edge_crossings: a planar edge at x = 10.3 is crossed at x = 10.3") {
  const Grid g = make_grid(24, 16, 16);
  const CannyResult c = plane_edges(g, {{10, 10.3, {1, 0, 0}}});
  const ImageEdges e(c);
  const Vec3 a{4.2, 3.1, 5.3}, b{17.7, 9.4, 7.9};
  const std::vector<Vec3> x = edge_crossings(e, a, b);
  REQUIRE(x.size() == 1);
  const double t = (10.3 - a.x) / (b.x - a.x);
  CHECK(x[0].x == doctest::Approx(10.3).epsilon(1e-12));
  CHECK(x[0].y == doctest::Approx(a.y + t * (b.y - a.y)));
  CHECK(x[0].z == doctest::Approx(a.z + t * (b.z - a.z)));
  // An endpoint on the surface gives no crossing (min_gap), nor does a segment that stops short.
  CHECK(edge_crossings(e, {10.3, 5, 5}, {16, 5, 5}).empty());
  CHECK(edge_crossings(e, {2, 5, 5}, {9.2, 5, 5}).empty());
}

TEST_CASE("edge_crossings: a crease point's voxel gives the crease point itself, in order with the plane crossings") {
  const Grid g = make_grid(24, 16, 16);
  CannyResult c = plane_edges(g, {{10, 10.3, {1, 0, 0}}});
  c.creases.push_back({14.2, 7.1, 6.9});   // in voxel (14, 7, 7)
  c.creases.push_back({14.4, 7.3, 7.2});   // the same voxel: the first one counts
  c.creases.push_back({-3, 5, 5});         // outside the grid: ignored
  const ImageEdges e(c);
  CHECK(e.crease_of_voxel(g.index(14, 7, 7)) == 0);
  CHECK(e.crease_of_voxel(g.index(14, 7, 8)) == -1);
  CHECK(e.crease_of_voxel(g.index(0, 5, 5)) == -1);
  // through the plane, then through the crease voxel
  const Vec3 a{4.2, 6.8, 7.1}, b{20.5, 7.2, 6.8};
  const std::vector<Vec3> x = edge_crossings(e, a, b);
  REQUIRE(x.size() == 2);
  CHECK(x[0].x == doctest::Approx(10.3).epsilon(1e-12));
  CHECK(x[1] == c.creases[0]);  // the point on the crease, not on AB
  // a segment that misses the crease voxel
  CHECK(edge_crossings(e, {12, 2, 2}, {20, 2.5, 2}).empty());
  // near an endpoint (within min_gap): no crossing
  CHECK(edge_crossings(e, {13.8, 7.1, 6.9}, {20, 7.1, 6.9}).empty());
  // without creases nothing is looked up
  const CannyResult plain = plane_edges(g, {{10, 10.3, {1, 0, 0}}});
  CHECK(ImageEdges(plain).crease_of_voxel(g.index(14, 7, 7)) == -1);
  CHECK(edge_crossings(ImageEdges(plain), a, b).size() == 1);
}

TEST_CASE("edge_crossings and the sampler on anisotropic and permuted grids") {
  // Spacing (0.5, 1, 2) mm: the plane x = 10.3 mm lies in column i = 21 ([10.25, 10.75]).
  const Grid g = make_grid(48, 16, 8, {0.5, 1, 2});
  const CannyResult c = plane_edges(g, {{21, 10.3, {1, 0, 0}}});
  const std::vector<Vec3> x = edge_crossings(ImageEdges(c), {4, 5, 6}, {16, 6.5, 7});
  REQUIRE(x.size() == 1);
  CHECK(x[0].x == doctest::Approx(10.3));
  CHECK(x[0].y == doctest::Approx(5 + 1.5 * 6.3 / 12));
  // Direction with the i and j axes swapped: world x follows j, world y follows i.
  Grid p = make_grid(8, 6, 4);
  p.direction = Mat3{{0, 1, 0, 1, 0, 0, 0, 0, 1}};
  const Volume<float> h = field(p, [](double i, double j, double) { return 1 + i + 10 * j; });
  const SizingSampler s(h);
  CHECK(s({2, 3, 0}) == doctest::Approx(1 + 3 + 20));
  CHECK(s({2.5, 3.25, 1}) == doctest::Approx(1 + 3.25 + 25));
}

TEST_CASE("edge_crossings: the angle to the surface's tangent plane against alpha") {
  const Grid g = make_grid(24, 24, 16);
  const CannyResult c = plane_edges(g, {{10, 10.3, {1, 0, 0}}});
  const ImageEdges e(c);
  const Vec3 C{10.3, 11.6, 5.2};
  auto at_angle = [&](double deg) {
    const double r = deg * std::numbers::pi / 180;
    const Vec3 u{std::sin(r), std::cos(r), 0};  // angle deg to the plane x = const
    return std::make_pair(C - 6.0 * u, C + 6.0 * u);
  };
  for (double deg : {20.0, 45.0, 90.0, 11.0}) {
    CAPTURE(deg);
    const auto [a, b] = at_angle(deg);
    const std::vector<Vec3> x = edge_crossings(e, a, b);
    REQUIRE(x.size() == 1);
    CHECK(x[0].x == doctest::Approx(10.3));
    CHECK(x[0].y == doctest::Approx(C.y));
  }
  for (double deg : {8.0, 2.0}) {
    CAPTURE(deg);
    const auto [a, b] = at_angle(deg);
    CHECK(edge_crossings(e, a, b).empty());
  }
  CrossingParams loose;
  loose.alpha_deg = 5;
  const auto [a8, b8] = at_angle(8.0);
  CHECK(edge_crossings(e, a8, b8, loose).size() == 1);
  // Nearly in the plane: one long run, skipped.
  CHECK(edge_crossings(e, {10.0, 2, 5}, {10.4, 12, 5}).empty());
}

TEST_CASE("edge_crossings: one per run, runs split by the normal, two surfaces") {
  const Grid g = make_grid(24, 16, 16);
  // A thick edge (two columns, same normal): one crossing, at the representative nearest the line.
  {
    const CannyResult c = plane_edges(g, {{10, 10.3, {1, 0, 0}}, {11, 11.2, {1, 0, 0}}});
    const std::vector<Vec3> x = edge_crossings(ImageEdges(c), {4, 5, 5}, {16, 5, 5});
    REQUIRE(x.size() == 1);
    CHECK(x[0].x == doctest::Approx(10.3));
  }
  // The same columns with opposite normals: two surfaces, two crossings (gap 0.9 > 0.5).
  {
    const CannyResult c = plane_edges(g, {{10, 10.3, {1, 0, 0}}, {11, 11.2, {-1, 0, 0}}});
    CrossingParams p;
    p.min_gap_mm = 0.5;
    const std::vector<Vec3> x = edge_crossings(ImageEdges(c), {4, 5, 5}, {16, 5, 5}, p);
    REQUIRE(x.size() == 2);
    CHECK(x[0].x == doctest::Approx(10.3));
    CHECK(x[1].x == doctest::Approx(11.2));
    p.min_gap_mm = 1.5;  // closer than min_gap: the second goes
    CHECK(edge_crossings(ImageEdges(c), {4, 5, 5}, {16, 5, 5}, p).size() == 1);
  }
  // A slab between x = 10.3 and x = 14.6: two crossings in order from A.
  {
    const CannyResult c = plane_edges(g, {{10, 10.3, {1, 0, 0}}, {15, 14.6, {-1, 0, 0}}});
    const std::vector<Vec3> x = edge_crossings(ImageEdges(c), {20, 5.5, 5.5}, {4, 5.5, 5.5});
    REQUIRE(x.size() == 2);
    CHECK(x[0].x == doctest::Approx(14.6));
    CHECK(x[1].x == doctest::Approx(10.3));
  }
}

TEST_CASE("edge_crossings: the plane's intersection within reach, else the projection") {
  const Grid g = make_grid(24, 16, 16);
  // Positions 0.4 off the line y = 5: the plane of normal (0.6, 0.8, 0) through (10.3, 5.4, 5)
  // meets y = 5 at x = 10.3 + 0.8 * 0.4 / 0.6, inside the run's reach [9, 11].
  {
    const CannyResult c = plane_edges(g, {{10, 10.3, {0.6, 0.8, 0}, 0.4}});
    const std::vector<Vec3> x = edge_crossings(ImageEdges(c), {4, 5, 5}, {16, 5, 5});
    REQUIRE(x.size() == 1);
    CHECK(x[0].x == doctest::Approx(10.3 + 0.8 * 0.4 / 0.6));
  }
  // A steeper normal (angle to the plane still > 10 deg) puts it at 11.57, out of reach:
  // the projection of the sub-voxel position, x = 10.3.
  {
    const CannyResult c = plane_edges(g, {{10, 10.3, {0.3, std::sqrt(1 - 0.09), 0}, 0.4}});
    const std::vector<Vec3> x = edge_crossings(ImageEdges(c), {4, 5, 5}, {16, 5, 5});
    REQUIRE(x.size() == 1);
    CHECK(x[0].x == doctest::Approx(10.3));
    CHECK(x[0].y == doctest::Approx(5));
  }
}

TEST_CASE("split_mesh_edge and split_mesh_edges: crossings, then eq. 4.2-4.3 on each piece") {
  const Grid g = make_grid(24, 16, 16);
  const CannyResult c = plane_edges(g, {{10, 10.3, {1, 0, 0}}});
  const ImageEdges e(c);
  const Volume<float> h = field(g, [](double, double, double) { return 2.0; });
  const SizingSampler s(h);
  const Vec3 a{4, 5, 5}, b{16, 5, 5};
  const SplitPoints sp = split_mesh_edge(s, &e, a, b);
  // A P: 6.3 mm, l_H 3.15 -> 2 points; P B: 5.7 mm, l_H 2.85 -> 2 points.
  const std::vector<Vec3> left = split_edge(s, a, {10.3, 5, 5}), right = split_edge(s, {10.3, 5, 5}, b);
  REQUIRE(left.size() == 2);
  REQUIRE(right.size() == 2);
  REQUIRE(sp.points.size() == 5);
  CHECK(sp.crossing == std::vector<std::uint8_t>{0, 0, 1, 0, 0});
  CHECK(at(sp.points, 2).x == doctest::Approx(10.3));
  CHECK(at(sp.points, 0).x == left[0].x);
  CHECK(at(sp.points, 4).x == doctest::Approx(right[1].x));
  for (std::size_t i = 1; i < sp.points.size(); ++i) CHECK(sp.points.x[i] > sp.points.x[i - 1]);
  // Without the edge surface: the plain split of AB (12 mm, l_H 6 -> 5 points).
  CHECK(split_mesh_edge(s, nullptr, a, b).points.size() == 5);
  CHECK(split_mesh_edge(s, nullptr, a, b).crossing == std::vector<std::uint8_t>(5, 0));

  // Batch == the singles concatenated, for 1 and 2 threads.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.5, 14.5);
  std::vector<double> xyz;
  for (int i = 0; i < 300; ++i) {
    xyz.push_back(u(rng) * 1.5);
    xyz.push_back(u(rng));
    xyz.push_back(u(rng));
  }
  std::vector<std::pair<VertexId, VertexId>> edges;
  for (VertexId i = 0; i + 1 < 300; ++i) edges.emplace_back(i, (i * 37 + 11) % 300);
  SplitPoints expected;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const Vec3 pa{xyz[3 * edges[i].first], xyz[3 * edges[i].first + 1], xyz[3 * edges[i].first + 2]};
    const Vec3 pb{xyz[3 * edges[i].second], xyz[3 * edges[i].second + 1], xyz[3 * edges[i].second + 2]};
    const SplitPoints one = split_mesh_edge(s, &e, pa, pb);
    for (std::size_t k = 0; k < one.points.size(); ++k) {
      expected.points.push_back(one.points[k]);
      expected.crossing.push_back(one.crossing[k]);
      expected.edge.push_back(std::uint32_t(i));
    }
  }
  CHECK(expected.points.size() > 800);
  CHECK(std::count(expected.crossing.begin(), expected.crossing.end(), 1) > 50);
  for (int threads : {1, 2}) {
    CAPTURE(threads);
    const SplitPoints got = split_mesh_edges(xyz.data(), edges, s, &e, {}, threads);
    CHECK(got.points.x == expected.points.x);
    CHECK(got.points.y == expected.points.y);
    CHECK(got.points.z == expected.points.z);
    CHECK(got.crossing == expected.crossing);
    CHECK(got.edge == expected.edge);
  }
}

// ---- the filter ------------------------------------------------------------------------

namespace {

// O(n^2) twin of filter_new_points: the rule of edge_split.hpp, written out.
std::vector<std::uint32_t> filter_brute(const Points& cand, const Points& existing, const SizingSampler& h,
                                        const FilterParams& p) {
  auto too_close = [&](Vec3 a, double ha, Vec3 b, double hb) {
    return norm(b - a) < p.L_min || control_length(a, b, ha, hb) < p.min_control;
  };
  std::vector<double> hc(cand.size()), he(existing.size());
  for (std::size_t i = 0; i < cand.size(); ++i) hc[i] = h(cand[i]);
  for (std::size_t q = 0; q < existing.size(); ++q) he[q] = h(existing[q]);
  std::vector<std::uint32_t> kept;
  for (std::size_t i = 0; i < cand.size(); ++i) {
    bool ok = true;
    for (std::size_t q = 0; q < existing.size() && ok; ++q) ok = !too_close(cand[i], hc[i], existing[q], he[q]);
    for (std::size_t k = 0; k < kept.size() && ok; ++k) ok = !too_close(cand[i], hc[i], cand[kept[k]], hc[kept[k]]);
    if (ok) kept.push_back(std::uint32_t(i));
  }
  return kept;
}

}  // namespace

TEST_CASE("filter_new_points: by hand") {
  const Volume<float> h = uniform(2.0, 16);
  const SizingSampler s(h);
  Points cand;
  cand.push_back({5, 5, 5});
  cand.push_back({5.8, 5, 5});   // l_H 0.4 < 0.5 from the first: out
  cand.push_back({6.2, 5, 5});   // l_H 0.6, but 1.2 mm < L_min = 1.5: out
  cand.push_back({6.6, 5, 5});   // 1.6 mm, l_H 0.8: kept
  cand.push_back({8.9, 5, 5});   // 1.1 mm (l_H 0.55) from the existing vertex at (10, 5, 5): out
  Points existing;
  existing.push_back({10, 5, 5});
  const KdTree tree(existing);
  CHECK(filter_new_points(cand, tree, s) == std::vector<std::uint32_t>{0, 3});
  FilterParams p;
  p.L_min = 1;
  CHECK(filter_new_points(cand, tree, s, p) == std::vector<std::uint32_t>{0, 2, 4});
  CHECK(filter_new_points(cand, KdTree(), s, p) == std::vector<std::uint32_t>{0, 2, 4});
}

TEST_CASE("filter_new_points == the O(n^2) twin on random points, any thread count") {
  // h = 1.5 + x / 10 on a 32^3 grid: the control metric varies by a factor 4.
  const Volume<float> h = field(make_grid(32, 32, 32), [](double i, double, double) { return 1.5 + i / 10; });
  const SizingSampler s(h);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 31);
  Points cand, existing;
  for (int i = 0; i < 2500; ++i) cand.push_back({u(rng), u(rng), u(rng)});
  for (int i = 0; i < 400; ++i) existing.push_back({u(rng), u(rng), u(rng)});
  for (double L_min : {0.0, 1.5, 3.0}) {
    CAPTURE(L_min);
    FilterParams p;
    p.L_min = L_min;
    const std::vector<std::uint32_t> expected = filter_brute(cand, existing, s, p);
    CHECK(expected.size() > 100);
    CHECK(expected.size() < cand.size() * 9 / 10);
    for (int threads : {1, 2}) CHECK(filter_new_points(cand, KdTree(existing), s, p, threads) == expected);
  }
}

// ---- eq. 4.4 ---------------------------------------------------------------------------

namespace {

// Brute-force eq. 4.4 from a TetMesh: for every mesh point, scan all tets for it;
// circumcentre by solving 2 (p_a - p_0) . c = |p_a|^2 - |p_0|^2; boundary points (on a face
// of a single tet) keep their position.
std::vector<Vec3> odt_brute(const TetMesh& m, const SizingSampler& h) {
  const std::size_t nt = m.num_tets(), np = m.num_points();
  std::map<std::array<std::uint32_t, 3>, int> face_count;
  for (std::size_t t = 0; t < nt; ++t)
    for (int f = 0; f < 4; ++f) {
      std::array<std::uint32_t, 3> key;
      for (int k = 0, n = 0; k < 4; ++k)
        if (k != f) key[std::size_t(n++)] = m.tet[4 * t + std::size_t(k)];
      std::sort(key.begin(), key.end());
      ++face_count[key];
    }
  std::vector<char> boundary(np, 0);
  for (const auto& [key, count] : face_count)
    if (count == 1)
      for (std::uint32_t v : key) boundary[v] = 1;
  std::vector<Vec3> out(np);
  for (std::size_t v = 0; v < np; ++v) {
    out[v] = m.points[v];
    if (boundary[v]) continue;
    Vec3 num{};
    double den = 0;
    for (std::size_t t = 0; t < nt; ++t) {
      const std::uint32_t* tv = &m.tet[4 * t];
      if (std::find(tv, tv + 4, std::uint32_t(v)) == tv + 4) continue;
      const Vec3 p0 = m.points[tv[0]];
      Mat3 A;
      Vec3 rhs;
      for (int a = 0; a < 3; ++a) {
        const Vec3 pa = m.points[tv[a + 1]];
        const Vec3 r = 2.0 * (pa - p0);
        A(a, 0) = r.x;
        A(a, 1) = r.y;
        A(a, 2) = r.z;
        rhs[a] = norm2(pa) - norm2(p0);
      }
      const double vol = std::abs(determinant(A)) / 48;  // det(2 D) = 8 det(D) = 48 |T|
      const Vec3 c = inverse(A) * rhs;
      Vec3 G{};
      for (int k = 0; k < 4; ++k) G += 0.25 * m.points[tv[k]];
      const double hg = h(G), w = vol / (hg * hg * hg);
      num += w * c;
      den += w;
    }
    out[v] = num / den;
  }
  return out;
}

Points box_and_random(std::size_t n, std::uint32_t seed, double lo, double hi) {
  Points p;
  for (int c = 0; c < 8; ++c) p.push_back({c & 1 ? hi : lo, c & 2 ? hi : lo, c & 4 ? hi : lo});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(lo + 0.5, hi - 0.5);
  for (std::size_t i = 0; i < n; ++i) p.push_back({u(rng), u(rng), u(rng)});
  return p;
}

}  // namespace

TEST_CASE("eq. 4.4: odt_targets == a brute-force 1-ring scan of the TetMesh") {
  const Volume<float> h = field(make_grid(24, 24, 24), [](double i, double j, double) { return 1 + i / 6 + j / 12; });
  const SizingSampler s(h);
  const Points pts = box_and_random(300, 5, 1, 22);
  const Triangulation tri(pts);
  std::vector<VertexId> vertex_of_point;
  const TetMesh mesh = tri.to_tet_mesh(&vertex_of_point);
  const std::vector<Vec3> expected = odt_brute(mesh, s);
  const std::vector<std::uint8_t> hull = hull_vertices(tri);
  int interior = 0;
  for (int threads : {1, 2}) {
    const std::vector<double> got = odt_targets(tri, s, threads);
    REQUIRE(got.size() == 3 * tri.num_vertices());
    for (std::size_t i = 0; i < mesh.num_points(); ++i) {
      const VertexId v = vertex_of_point[i];
      CAPTURE(i);
      const Vec3 g{got[3 * v], got[3 * v + 1], got[3 * v + 2]};
      CHECK(norm(g - expected[i]) < 1e-9 * 22);
      if (!hull[v]) {
        ++interior;
        CHECK(!(g == mesh.points[i]));  // an interior vertex does move
      } else {
        CHECK(g == mesh.points[i]);
      }
    }
  }
  CHECK(interior > 2 * 250);
  CHECK(odt_targets(tri, s, 1) == odt_targets(tri, s, 2));
}

TEST_CASE("eq. 4.4: the centre of a symmetric ring is a fixed point; a graded field shifts it") {
  // Regular octahedron of radius 2 around (5, 5, 5) and its centre: 8 congruent tets.
  Points p;
  const Vec3 c{5, 5, 5};
  for (int a = 0; a < 3; ++a)
    for (double sgn : {-2.0, 2.0}) {
      Vec3 q = c;
      q[a] += sgn;
      p.push_back(q);
    }
  p.push_back(c);
  const Triangulation tri(p);
  REQUIRE(tri.num_tets() == 8);
  const VertexId centre = tri.vertex_of_input[6];
  const Volume<float> hu = uniform(1.5, 12);
  const std::vector<double> t = odt_targets(tri, SizingSampler(hu));
  CHECK(t[3 * centre] == doctest::Approx(5).epsilon(1e-14));
  CHECK(t[3 * centre + 1] == doctest::Approx(5).epsilon(1e-14));
  CHECK(t[3 * centre + 2] == doctest::Approx(5).epsilon(1e-14));
  for (int i = 0; i < 6; ++i) {  // hull vertices stay
    const VertexId v = tri.vertex_of_input[std::size_t(i)];
    CHECK(t[3 * v] == p.x[std::size_t(i)]);
  }
  // h growing with x: the tets at small x weigh more (1/h^3), the target moves to x < 5,
  // and stays on the axis by symmetry in y and z.
  const Volume<float> hg = field(make_grid(12, 12, 12), [](double i, double, double) { return 1 + i / 4; });
  const std::vector<double> tg = odt_targets(tri, SizingSampler(hg));
  CHECK(tg[3 * centre] < 5 - 0.01);
  CHECK(tg[3 * centre + 1] == doctest::Approx(5));
  CHECK(tg[3 * centre + 2] == doctest::Approx(5));
}

// ---- attraction and boundary refinement --------------------------------------------------

namespace {

// Sub-voxel edge points on x = 10.3 for j in [j0, j1], k in [k0, k1].
Points plane_points(int j0, int j1, int k0, int k1) {
  Points p;
  for (int k = k0; k <= k1; ++k)
    for (int j = j0; j <= j1; ++j) p.push_back({10.3, double(j), double(k)});
  return p;
}

}  // namespace

TEST_CASE("attraction: a vertex near a planar edge moves onto the plane") {
  Points verts;
  verts.push_back({11.0, 7.2, 8.1});  // near the plane
  verts.push_back({2, 2, 2});
  verts.push_back({2, 14, 14});
  verts.push_back({20, 2, 14});
  const Points edge = plane_points(5, 9, 6, 10);
  const Attraction acc = attraction_sums(KdTree(verts), edge, Points{});
  CHECK(acc.count[0] == 25);
  CHECK(acc.count[1] + acc.count[2] + acc.count[3] == 0);
  const Vec3 t = acc.target(0, verts[0]);
  CHECK(t.x == doctest::Approx(10.3).epsilon(1e-14));
  CHECK(t.y > 5);
  CHECK(t.y < 9);
  // Weighted by the distance (farther points pull harder): y = sum d y / sum d.
  double sw = 0, sy = 0;
  for (std::size_t i = 0; i < edge.size(); ++i) {
    const double d = norm(edge[i] - verts[0]);
    sw += d;
    sy += d * edge.y[i];
  }
  CHECK(t.y == doctest::Approx(sy / sw));
  CHECK(acc.target(1, verts[1]) == verts[1]);  // no points: stays

  // Through a Triangulation: the vertex is a boundary vertex with its target on the plane.
  Points pts = box_and_random(0, 0, 0, 20);
  pts.push_back({11.0, 7.2, 8.1});
  pts.push_back({4, 15, 5});
  const Triangulation tri(pts);
  const Volume<float> h = uniform(3.0, 21);
  const VariationalTargets vt = variational_targets(tri, SizingSampler(h), edge, Points{});
  const VertexId v = tri.vertex_of_input[8], w = tri.vertex_of_input[9];
  CHECK(vt.role[v] == VertexRole::boundary);
  CHECK(vt.xyz[3 * v] == doctest::Approx(10.3).epsilon(1e-14));
  CHECK(vt.role[w] == VertexRole::interior);
  CHECK(vt.role[tri.vertex_of_input[0]] == VertexRole::hull);
  std::vector<VertexId> ids;
  std::vector<double> nx;
  moved_vertices(tri, vt, ids, nx);
  CHECK(ids.size() == 2);  // the vertex near the plane and the interior one; the box stays
  CHECK(nx.size() == 6);
  const VariationalTargets vt1 = variational_targets(tri, SizingSampler(h), edge, Points{}, {}, 1);
  const VariationalTargets vt2 = variational_targets(tri, SizingSampler(h), edge, Points{}, {}, 2);
  CHECK(vt1.xyz == vt2.xyz);
  CHECK(vt1.xyz == vt.xyz);
}

TEST_CASE("attraction: the corner weight pulls a vertex onto the corner") {
  // Three quarter planes x = 10.3, y = 8.3, z = 6.3 meeting at C (the corner of an octant).
  const Vec3 C{10.3, 8.3, 6.3};
  Points edge;
  for (int a = 0; a < 3; ++a)
    for (int u = 0; u < 4; ++u)
      for (int v = 0; v < 4; ++v) {
        Vec3 q = C;
        q[(a + 1) % 3] += 0.5 + u;
        q[(a + 2) % 3] += 0.5 + v;
        edge.push_back(q);
      }
  Points corners;
  corners.push_back(C);
  Points verts;
  verts.push_back({11.2, 9.1, 7.0});
  verts.push_back({30, 30, 30});
  const KdTree tree(verts);
  double prev = INFINITY;
  for (double w : {0.0, 10.0, 1000.0, 1e6}) {
    CAPTURE(w);
    AttractionParams p;
    p.corner_weight = w;
    const Attraction acc = attraction_sums(tree, edge, corners, p);
    const double d = norm(acc.target(0, verts[0]) - C);
    CHECK(d < prev);
    prev = d;
    if (w == 0) CHECK(d > 1);
  }
  CHECK(prev < 0.01);
}

TEST_CASE("boundary refinement: the closest edge point of vertices not on an edge") {
  const Grid g = make_grid(24, 16, 16);
  const CannyResult c = plane_edges(g, {{10, 10.3, {1, 0, 0}}});
  Points verts;
  verts.push_back({13.0, 7.2, 8.1});  // off the edge: candidate (10.3, 7, 8)
  verts.push_back({10.2, 3.0, 3.0});  // in an edge voxel: none
  verts.push_back({16.0, 14.0, 2.0}); // off the edge: the nearest vertex of the (10.3, y > 11, z < 5) corner
  const KdTree tree(verts);
  const RefinementCandidates r = boundary_refinement_points(tree, c.position, c.edges);
  REQUIRE(r.vertex.size() == 2);
  CHECK(r.vertex[0] == 0);
  CHECK(at(r.points, 0) == Vec3{10.3, 7, 8});
  CHECK(r.distance[0] == doctest::Approx(norm(Vec3{2.7, 0.2, 0.1})));
  CHECK(r.vertex[1] == 2);
  // Its closest edge point among those whose nearest vertex it is: brute force.
  double best = INFINITY;
  for (std::size_t i = 0; i < c.position.size(); ++i) {
    const Vec3 q = c.position[i];
    if (brute_nearest(verts, q).id != 2) continue;
    best = std::min(best, norm(q - verts[2]));
  }
  CHECK(r.distance[1] == doctest::Approx(best));
  // d_max = 3: only the first.
  const RefinementCandidates r3 = boundary_refinement_points(tree, c.position, c.edges, 3.0);
  CHECK(r3.vertex == std::vector<std::uint32_t>{0});
}

TEST_CASE("surface attraction: against a brute-force twin, on two close parallel surfaces (a thin plate)") {
  // Edge points on the two faces of a plate x = 10 and x = 11.5 (opposite normals, as the
  // gradients of a bright plate have), jittered off their planes; vertices scattered around.
  std::uint64_t s = 12345;
  auto rnd = [&s] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return double(s >> 11) / double(1ull << 53);
  };
  Points edge, normals, verts;
  for (int face = 0; face < 2; ++face)
    for (int j = 0; j < 12; ++j)
      for (int k = 0; k < 12; ++k) {
        edge.push_back({(face ? 11.5 : 10.0) + 0.05 * (rnd() - 0.5), 2.0 + j + 0.3 * rnd(), 2.0 + k + 0.3 * rnd()});
        normals.push_back({face ? -1.0 : 1.0, 0, 0});
      }
  for (int i = 0; i < 40; ++i) verts.push_back({8 + 5.5 * rnd(), 2 + 11 * rnd(), 2 + 11 * rnd()});
  const KdTree vtree(verts), etree(edge);
  std::vector<Neighbor> nearest(edge.size());
  for (std::size_t i = 0; i < edge.size(); ++i) nearest[i] = vtree.nearest(edge[i]);
  SurfaceAttraction sa;
  sa.normals = &normals;
  sa.edge_tree = &etree;
  sa.slab_mm = 0.5;
  std::vector<std::uint32_t> count;
  const std::vector<Vec3> t = surface_attraction_targets(verts, edge, nearest, sa, 2, count);
  std::vector<std::uint32_t> count1;
  CHECK(surface_attraction_targets(verts, edge, nearest, sa, 1, count1) == t);  // any thread count

  std::size_t moved = 0;
  for (std::size_t j = 0; j < verts.size(); ++j) {
    // Twin: every point's nearest vertex by a scan (the tree's tie rule: smallest id), the
    // vertex's own nearest edge point by a scan, the points of its surface, their mean, projected.
    std::size_t e = 0;
    for (std::size_t i = 1; i < edge.size(); ++i)
      if (norm2(edge[i] - verts[j]) < norm2(edge[e] - verts[j])) e = i;
    Vec3 sum{0, 0, 0};
    std::size_t n = 0, mine = 0;
    for (std::size_t i = 0; i < edge.size(); ++i) {
      std::size_t best = 0;
      for (std::size_t v = 1; v < verts.size(); ++v)
        if (norm2(edge[i] - verts[v]) < norm2(edge[i] - verts[best])) best = v;
      if (best != j) continue;
      ++mine;
      if (std::fabs(dot(edge[i] - edge[e], normals[e])) <= 0.5 && dot(normals[i], normals[e]) >= 0.7) sum += edge[i], ++n;
    }
    CHECK(count[j] == mine);
    if (mine == 0) {
      CHECK(t[j] == verts[j]);
      continue;
    }
    ++moved;
    const Vec3 c = n ? sum / double(n) : verts[j];
    const Vec3 want = c - dot(c - edge[e], normals[e]) * normals[e];
    CHECK(norm(t[j] - want) < 1e-12);
    CHECK(std::fabs(t[j].x - edge[e].x) < 1e-12);  // on the plane of its nearest point: one face, not between
  }
  CHECK(moved > 10);
}
