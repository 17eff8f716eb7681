// Tests of src/delaunay/quality: closed-form angles and ratios of known tets, identities
// (Gram's relation between solid and dihedral angles, sum of face normals, invariance under
// permutation, reflection and scaling), and histogram / summary bookkeeping.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "core/error.hpp"
#include "delaunay/quality.hpp"

using namespace vseg;

namespace {

constexpr double PI = std::numbers::pi;
const double REGULAR_DIHEDRAL = std::acos(1.0 / 3.0) * 180.0 / PI;  // 70.528779...

// Regular tet with edge length `s`, positively oriented.
std::array<Vec3, 4> regular_tet(double s) {
  std::array<Vec3, 4> p = {Vec3{1, 1, 1}, Vec3{1, -1, -1}, Vec3{-1, 1, -1}, Vec3{-1, -1, 1}};
  for (Vec3& v : p) v = (s / std::sqrt(8.0)) * v;
  if (tet_signed_volume(p[0], p[1], p[2], p[3]) < 0) std::swap(p[2], p[3]);
  return p;
}

std::array<Vec3, 4> random_tet(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::array<Vec3, 4> p;
  for (Vec3& v : p) v = {u(rng), u(rng), u(rng)};
  return p;
}

}  // namespace

TEST_CASE("quality: regular tet has dihedral acos(1/3), radius ratio 1, solid angles equal") {
  for (double s : {1.0, 1e-3, 250.0}) {
    CAPTURE(s);
    auto p = regular_tet(s);
    double v = tet_signed_volume(p[0], p[1], p[2], p[3]);
    CHECK(v == doctest::Approx(s * s * s / (6 * std::sqrt(2.0))));
    for (double d : tet_dihedral_angles(p[0], p[1], p[2], p[3]))
      CHECK(d == doctest::Approx(REGULAR_DIHEDRAL).epsilon(1e-12));
    CHECK(tet_radius_ratio(p[0], p[1], p[2], p[3]) == doctest::Approx(1.0).epsilon(1e-12));
    CHECK(tet_edge_ratio(p[0], p[1], p[2], p[3]) == doctest::Approx(1.0));
    CHECK(tet_circumradius(p[0], p[1], p[2], p[3]) == doctest::Approx(s * std::sqrt(6.0) / 4));
    CHECK(tet_inradius(p[0], p[1], p[2], p[3]) == doctest::Approx(s * std::sqrt(6.0) / 12));
    // Solid angle of the regular tet: acos(23/27) sr.
    for (double w : tet_solid_angles(p[0], p[1], p[2], p[3]))
      CHECK(w == doctest::Approx(std::acos(23.0 / 27.0)));
  }
}

TEST_CASE("quality: right-corner tet has 90 and acos(1/sqrt 3) dihedrals, rho = sqrt 3 - 1") {
  Vec3 o{0, 0, 0}, x{1, 0, 0}, y{0, 1, 0}, z{0, 0, 1};
  CHECK(tet_signed_volume(o, x, y, z) == doctest::Approx(1.0 / 6));
  CHECK(tet_signed_volume(o, y, x, z) == doctest::Approx(-1.0 / 6));
  auto d = tet_dihedral_angles(o, x, y, z);
  const double slanted = std::acos(1.0 / std::sqrt(3.0)) * 180 / PI;  // 54.7356
  // edges (0,1) (0,2) (0,3) lie on the axes: right angles; the others touch the slanted face.
  for (int e = 0; e < 3; ++e) CHECK(d[e] == doctest::Approx(90.0));
  for (int e = 3; e < 6; ++e) CHECK(d[e] == doctest::Approx(slanted));
  CHECK(tet_radius_ratio(o, x, y, z) == doctest::Approx(std::sqrt(3.0) - 1));
  CHECK(tet_edge_ratio(o, x, y, z) == doctest::Approx(1 / std::sqrt(2.0)));
  auto w = tet_solid_angles(o, x, y, z);
  CHECK(w[0] == doctest::Approx(PI / 2));  // one octant of the sphere
  TetQuality q = tet_quality(o, x, y, z);
  CHECK(q.min_dihedral == doctest::Approx(slanted));
  CHECK(q.max_dihedral == doctest::Approx(90.0));
  // Scaled and mirrored copies: same angles and ratios, volume scales and flips sign.
  TetQuality m = tet_quality(-3.0 * o, -3.0 * x, -3.0 * y, -3.0 * z);
  CHECK(m.volume == doctest::Approx(-27.0 / 6));  // point reflection flips orientation
  CHECK(m.min_dihedral == doctest::Approx(q.min_dihedral));
  CHECK(m.radius_ratio == doctest::Approx(q.radius_ratio));
}

TEST_CASE("quality: a sliver has dihedrals near 0 and 180 and radius ratio near 0") {
  for (double eps : {1e-2, 1e-5, 1e-9}) {
    CAPTURE(eps);
    // Four corners of a square lifted alternately by +-eps: good edges, no volume.
    Vec3 a{1, 0, eps}, b{-1, 0, eps}, c{0, 1, -eps}, e{0, -1, -eps};
    TetQuality q = tet_quality(a, b, c, e);
    // The two diagonals make angles of about 4 eps radians = 229 eps degrees.
    CHECK(q.min_dihedral < 300 * eps);
    CHECK(q.max_dihedral > 180 - 300 * eps);
    CHECK(q.radius_ratio < 10 * eps);
    CHECK(q.radius_ratio > 0);
    CHECK(q.edge_ratio == doctest::Approx(std::sqrt(2 + 4 * eps * eps) / 2));  // blind to slivers
  }
  // Exactly flat: ratio 0, angles exactly 0 and 180.
  Vec3 a{1, 0, 0}, b{-1, 0, 0}, c{0, 1, 0}, e{0, -1, 0};
  TetQuality f = tet_quality(a, b, c, e);
  CHECK(f.volume == 0.0);
  CHECK(f.radius_ratio == 0.0);
  CHECK(f.min_dihedral == doctest::Approx(0.0));
  CHECK(f.max_dihedral == doctest::Approx(180.0));
  CHECK(std::isinf(tet_circumradius(a, b, c, e)));
  // Coincident points: everything 0, nothing NaN.
  TetQuality z = tet_quality(a, a, a, a);
  CHECK(z.radius_ratio == 0.0);
  CHECK(z.edge_ratio == 0.0);
  CHECK(z.min_dihedral == 0.0);
  CHECK_FALSE(std::isnan(z.max_dihedral));
}

TEST_CASE("quality: identities on random tets (Gram, permutations, circumcentre oracle)") {
  std::mt19937_64 rng(2024);
  for (int it = 0; it < 500; ++it) {
    CAPTURE(it);
    auto p = random_tet(rng);
    auto d = tet_dihedral_angles(p[0], p[1], p[2], p[3]);
    auto w = tet_solid_angles(p[0], p[1], p[2], p[3]);
    // Gram: Omega_i = (sum of the dihedral angles at the three edges through i) - pi.
    const int edges_at[4][3] = {{0, 1, 2}, {0, 3, 4}, {1, 3, 5}, {2, 4, 5}};
    for (int i = 0; i < 4; ++i) {
      double s = 0;
      for (int e : edges_at[i]) s += d[e] * PI / 180;
      CHECK(w[i] == doctest::Approx(s - PI).epsilon(1e-9).scale(1.0));
    }
    // Sum of dihedral angles of a tet lies strictly between 2 pi and 3 pi.
    double sum = 0;
    for (double x : d) sum += x;
    CHECK(sum > 360.0);
    CHECK(sum < 540.0);
    // Odd permutation: same multiset of angles, same ratio, opposite volume.
    auto d2 = tet_dihedral_angles(p[1], p[0], p[2], p[3]);
    std::array<double, 6> s1 = d, s2 = d2;
    std::sort(s1.begin(), s1.end());
    std::sort(s2.begin(), s2.end());
    for (int e = 0; e < 6; ++e) CHECK(s1[e] == doctest::Approx(s2[e]));
    CHECK(tet_signed_volume(p[1], p[0], p[2], p[3]) ==
          doctest::Approx(-tet_signed_volume(p[0], p[1], p[2], p[3])));
    double rho = tet_radius_ratio(p[0], p[1], p[2], p[3]);
    CHECK(rho == doctest::Approx(tet_radius_ratio(p[2], p[0], p[3], p[1])));
    CHECK(rho > 0);
    CHECK(rho <= 1);
    // Circumradius against an independent solve of 2 (p_i - p_0) . c = |p_i|^2 - |p_0|^2.
    Mat3 a;
    Vec3 rhs;
    for (int i = 0; i < 3; ++i) {
      Vec3 r = 2.0 * (p[i + 1] - p[0]);
      a(i, 0) = r.x; a(i, 1) = r.y; a(i, 2) = r.z;
      rhs[i] = norm2(p[i + 1]) - norm2(p[0]);
    }
    Vec3 c = inverse(a) * rhs;
    double rad = tet_circumradius(p[0], p[1], p[2], p[3]);
    for (int i = 0; i < 4; ++i) CHECK(norm(c - p[i]) == doctest::Approx(rad).epsilon(1e-7));
    // Radius ratio from its definition 3 r_in / R.
    CHECK(rho == doctest::Approx(3 * tet_inradius(p[0], p[1], p[2], p[3]) / rad).epsilon(1e-9));
  }
}

TEST_CASE("quality: triangle angles sum to 180; equilateral and right triangles") {
  auto eq = triangle_angles({0, 0, 0}, {1, 0, 0}, {0.5, std::sqrt(3.0) / 2, 0});
  for (double a : eq) CHECK(a == doctest::Approx(60.0));
  auto rt = triangle_angles({0, 0, 0}, {3, 0, 0}, {0, 4, 0});
  CHECK(rt[0] == doctest::Approx(90.0));
  CHECK(rt[1] == doctest::Approx(std::atan2(4.0, 3.0) * 180 / PI));
  CHECK(triangle_min_angle({0, 0, 0}, {3, 0, 0}, {0, 4, 0}) == doctest::Approx(std::atan2(3.0, 4.0) * 180 / PI));
  std::mt19937_64 rng(7);
  for (int it = 0; it < 200; ++it) {
    auto p = random_tet(rng);
    auto t = triangle_angles(p[0], p[1], p[2]);
    CHECK(t[0] + t[1] + t[2] == doctest::Approx(180.0));
  }
  // A needle: min angle near 0.
  CHECK(triangle_min_angle({0, 0, 0}, {1, 0, 0}, {0.5, 1e-6, 0}) < 1e-3);
}

TEST_CASE("quality: Kuhn cube decomposition: volumes sum to 1, histogram counts sum to #T") {
  // The 6 path simplices of the unit cube: (0, e_a, e_a + e_b, 1,1,1) for permutations.
  TetMesh m;
  for (int i = 0; i < 8; ++i) m.points.push_back({double(i & 1), double((i >> 1) & 1), double((i >> 2) & 1)});
  int perm[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (auto& pm : perm) {
    std::uint32_t v0 = 0, v1 = 1u << pm[0], v2 = v1 | (1u << pm[1]), v3 = 7;
    if (tet_signed_volume(m.points[v0], m.points[v1], m.points[v2], m.points[v3]) < 0) std::swap(v1, v2);
    m.tet.insert(m.tet.end(), {v0, v1, v2, v3});
  }
  TetMeshQuality q = tet_mesh_quality(m);
  REQUIRE(q.volume.size() == 6);
  double vol = 0;
  for (double v : q.volume) {
    CHECK(v > 0);
    vol += v;
  }
  CHECK(vol == doctest::Approx(1.0));
  // All six are congruent orthoschemes; for (0,0,0) (1,0,0) (1,1,0) (1,1,1) the faces lie in
  // x=1, x=y, y=z, z=0: 45 at the two end edges of the path, 60 at the body diagonal, 90
  // at the other three.
  const double want[6] = {45, 45, 60, 90, 90, 90};
  for (int t = 0; t < 6; ++t) {
    CAPTURE(t);
    std::vector<double> d(q.dihedral.begin() + 6 * t, q.dihedral.begin() + 6 * t + 6);
    std::sort(d.begin(), d.end());
    for (int e = 0; e < 6; ++e) CHECK(d[e] == doctest::Approx(want[e]));
    CHECK(q.min_dihedral[t] == doctest::Approx(45.0));
    CHECK(q.max_dihedral[t] == doctest::Approx(90.0));
    CHECK(q.radius_ratio[t] == doctest::Approx(q.radius_ratio[0]));
  }
  Histogram h = make_histogram(q.min_dihedral, 0, 180, 180);
  CHECK(h.total() == 6);
  std::uint64_t inside = 0;
  for (auto c : h.counts) inside += c;
  CHECK(inside == 6);
  CHECK(h.counts[45] == 6);  // 45 deg falls in bin [45, 46)
  Histogram all = make_histogram(q.dihedral, 0, 180, 36);
  CHECK(all.total() == 36);
  // Quality fields attached to the mesh, replaced (not duplicated) on a second call.
  add_quality_fields(m);
  add_quality_fields(m);
  REQUIRE(m.cell_scalars.size() == 5);
  CHECK(m.cell_scalars[1].name == "min_dihedral");
  CHECK(m.cell_scalars[1].values == q.min_dihedral);
  // Bad index is an error naming the element.
  m.tet.back() = 99;
  CHECK_THROWS_AS(tet_mesh_quality(m), Error);
}

TEST_CASE("quality: tri mesh angles of a unit square split in two") {
  TriMesh s;
  s.points.push_back({0, 0, 0});
  s.points.push_back({1, 0, 0});
  s.points.push_back({1, 1, 0});
  s.points.push_back({0, 1, 0});
  s.tri = {0, 1, 2, 0, 2, 3};
  auto a = tri_mesh_angles(s);
  REQUIRE(a.size() == 6);
  CHECK(a[0] == doctest::Approx(45.0));
  CHECK(a[1] == doctest::Approx(90.0));
  auto mn = tri_mesh_min_angles(s);
  CHECK(mn[0] == doctest::Approx(45.0));
  CHECK(mn[1] == doctest::Approx(45.0));
  s.tri.push_back(7);
  s.tri.push_back(0);
  s.tri.push_back(1);
  CHECK_THROWS_AS(tri_mesh_angles(s), Error);
}

TEST_CASE("quality: histogram bins, out-of-range and NaN bookkeeping; summary percentiles") {
  Histogram h(0, 10, 5);
  h.add({-1.0, 0.0, 1.99, 2.0, 9.99, 10.0, 10.5, std::nan("")});
  CHECK(h.below == 1);
  CHECK(h.above == 1);
  CHECK(h.nan == 1);
  CHECK(h.counts == std::vector<std::uint64_t>{2, 1, 0, 0, 2});
  CHECK(h.total() == 8);
  CHECK(h.bin_lo(2) == doctest::Approx(4.0));
  CHECK_THROWS_AS(Histogram(1, 1, 3), Error);
  CHECK_THROWS_AS(Histogram(0, 1, 0), Error);

  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(double(i));
  v.push_back(std::nan(""));
  QualitySummary s = summarize(v, {10.0, 50.5, 1000.0});
  CHECK(s.count == 100);
  CHECK(s.min == 1.0);
  CHECK(s.max == 100.0);
  CHECK(s.mean == doctest::Approx(50.5));
  CHECK(s.p50 == doctest::Approx(50.5));
  CHECK(s.p1 == doctest::Approx(1.99));
  CHECK(s.p99 == doctest::Approx(99.01));
  CHECK(s.below == std::vector<std::size_t>{9, 50, 100});
  QualitySummary e = summarize({});
  CHECK(e.count == 0);
  CHECK(e.below == std::vector<std::size_t>{0, 0, 0, 0});
}
