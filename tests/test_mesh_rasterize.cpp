// Tests of the exact tet rasterisation (src/mesh/rasterize): the tie rule level by level,
// rasterize against its brute-force twin (every voxel against every tet with voxel_in_tet)
// on random, lattice (every vertex a voxel centre), ulp-perturbed and oblique/anisotropic
// meshes, exactly-once coverage of the box, counts against volumes, thread independence,
// partial meshes, and the label helpers.
#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <tuple>
#include <vector>

#include "core/error.hpp"
#include "delaunay/predicates.hpp"
#include "delaunay/triangulation.hpp"
#include "mesh/rasterize.hpp"

using namespace vseg;

namespace {

using Dims = std::array<std::int64_t, 3>;

Grid unit_grid(std::int64_t nx, std::int64_t ny, std::int64_t nz) {
  Grid g;
  g.dims = {nx, ny, nz};
  return g;
}

// The brute-force twin: every voxel centre against every tet with the rule itself.
TetVoxels brute_force(const std::vector<double>& ijk, const std::vector<std::uint32_t>& tet, const Dims& dims) {
  TetVoxels out;
  out.dims = dims;
  const std::size_t nt = tet.size() / 4;
  out.begin.assign(nt + 1, 0);
  for (std::size_t t = 0; t < nt; ++t) {
    const double* v[4];
    for (int q = 0; q < 4; ++q) v[q] = &ijk[3 * std::size_t(tet[4 * t + std::size_t(q)])];
    for (std::int64_t k = 0; k < dims[2]; ++k)
      for (std::int64_t j = 0; j < dims[1]; ++j)
        for (std::int64_t i = 0; i < dims[0]; ++i)
          if (voxel_in_tet(v[0], v[1], v[2], v[3], i, j, k, dims))
            out.voxel.push_back(std::uint32_t(i + dims[0] * (j + dims[1] * k)));
    out.begin[t + 1] = out.voxel.size();
  }
  return out;
}

void check_same(const TetVoxels& a, const TetVoxels& b) {
  REQUIRE(a.begin.size() == b.begin.size());
  CHECK(a.begin == b.begin);
  CHECK(a.voxel == b.voxel);
}

// How many tets hold each voxel.
std::vector<int> multiplicity(const TetVoxels& tv) {
  std::vector<int> m(std::size_t(tv.dims[0] * tv.dims[1] * tv.dims[2]), 0);
  for (std::uint32_t v : tv.voxel) ++m[v];
  return m;
}

void check_exactly_once(const TetVoxels& tv) {
  const std::vector<int> m = multiplicity(tv);
  std::size_t bad = 0;
  for (int c : m) bad += c != 1;
  CHECK(bad == 0);
  CHECK(tv.begin.back() == m.size());
}

void check_ascending(const TetVoxels& tv) {
  bool ok = true;
  for (std::size_t t = 0; t < tv.num_tets(); ++t)
    for (std::uint64_t e = tv.begin[t] + 1; e < tv.begin[t + 1]; ++e) ok = ok && tv.voxel[e - 1] < tv.voxel[e];
  CHECK(ok);
}

// Delaunay mesh of points given in index space: the 8 box corners, `n_inside` uniform
// points, and `n_face` points on the box faces and edges (one or two coordinates at a
// bound), in a grid of dims.
TetMesh delaunay_box_mesh(const Dims& d, std::size_t n_inside, std::size_t n_face, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const double hx = double(d[0] - 1), hy = double(d[1] - 1), hz = double(d[2] - 1);
  std::uniform_real_distribution<double> ux(0, hx), uy(0, hy), uz(0, hz);
  std::uniform_int_distribution<int> pick(0, 1), axis(0, 2);
  Points p;
  for (int c = 0; c < 8; ++c) p.push_back({c & 1 ? hx : 0, c & 2 ? hy : 0, c & 4 ? hz : 0});
  for (std::size_t n = 0; n < n_inside; ++n) p.push_back({ux(rng), uy(rng), uz(rng)});
  const double hi[3] = {hx, hy, hz};
  for (std::size_t n = 0; n < n_face; ++n) {
    Vec3 q{ux(rng), uy(rng), uz(rng)};
    const int a = axis(rng);
    q[a] = pick(rng) ? hi[a] : 0;
    if (n % 3 == 0) {  // an edge point
      const int b = (a + 1) % 3;
      q[b] = pick(rng) ? hi[b] : 0;
    }
    p.push_back(q);
  }
  return Triangulation(p).to_tet_mesh();
}

// Delaunay mesh of every lattice point (x, y, z) with coordinates multiples of `step` in the
// box of dims (the box corners included when step divides n - 1): maximal degeneracy.
TetMesh lattice_mesh(const Dims& d, int step) {
  Points p;
  for (std::int64_t k = 0; k < d[2]; k += step)
    for (std::int64_t j = 0; j < d[1]; j += step)
      for (std::int64_t i = 0; i < d[0]; i += step) p.push_back({double(i), double(j), double(k)});
  return Triangulation(p).to_tet_mesh();
}

// Kuhn (Freudenthal) subdivision of the cubes of side s over the lattice 0, s, 2s, ...: each
// cube into the 6 tets along its main diagonal, orientation fixed afterwards.
TetMesh kuhn_mesh(int cx, int cy, int cz, double s, Vec3 origin = {0, 0, 0}) {
  TetMesh m;
  auto id = [&](int i, int j, int k) { return std::uint32_t(i + (cx + 1) * (j + (cy + 1) * k)); };
  for (int k = 0; k <= cz; ++k)
    for (int j = 0; j <= cy; ++j)
      for (int i = 0; i <= cx; ++i) m.points.push_back(origin + Vec3{s * i, s * j, s * k});
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < cz; ++k)
    for (int j = 0; j < cy; ++j)
      for (int i = 0; i < cx; ++i)
        for (const auto& pm : perms) {
          int c[3] = {i, j, k};
          std::uint32_t v[4];
          v[0] = id(c[0], c[1], c[2]);
          for (int s2 = 0; s2 < 3; ++s2) {
            ++c[pm[s2]];
            v[s2 + 1] = id(c[0], c[1], c[2]);
          }
          const Vec3 p0 = m.points[v[0]], p1 = m.points[v[1]], p2 = m.points[v[2]], p3 = m.points[v[3]];
          const double a[3] = {p0.x, p0.y, p0.z}, b[3] = {p1.x, p1.y, p1.z}, cc[3] = {p2.x, p2.y, p2.z},
                       d[3] = {p3.x, p3.y, p3.z};
          if (orient3d(a, b, cc, d) < 0) std::swap(v[2], v[3]);
          m.tet.insert(m.tet.end(), v, v + 4);
        }
  return m;
}

std::vector<double> packed(const Points& p) {
  std::vector<double> x;
  for (std::size_t v = 0; v < p.size(); ++v) x.insert(x.end(), {p.x[v], p.y[v], p.z[v]});
  return x;
}

double tet_volume(const std::vector<double>& ijk, const std::uint32_t* t) {
  const double* a = &ijk[3 * std::size_t(t[0])];
  const double* b = &ijk[3 * std::size_t(t[1])];
  const double* c = &ijk[3 * std::size_t(t[2])];
  const double* d = &ijk[3 * std::size_t(t[3])];
  const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]},
      w{d[0] - a[0], d[1] - a[1], d[2] - a[2]};
  return std::fabs(dot(cross(u, v), w)) / 6;
}

}  // namespace

TEST_CASE("rasterize: face_sign decides at each level of the perturbation") {
  const std::array<int, 3> up{1, 1, 1};
  const double o[3] = {0, 0, 0};
  {  // strictly on one side: orient3d alone
    const double a[3] = {0, 0, 0}, b[3] = {1, 0, 0}, c[3] = {0, 1, 0}, p[3] = {3, 2, 1}, q[3] = {3, 2, -1};
    CHECK(face_sign(a, b, c, p, up) == 1);
    CHECK(face_sign(a, b, c, q, up) == -1);
  }
  {  // on the plane z = 0, n = (0, 0, 1): n . sigma = sigma_z
    const double a[3] = {0, 0, 0}, b[3] = {1, 0, 0}, c[3] = {0, 1, 0}, p[3] = {5, 7, 0};
    CHECK(face_sign(a, b, c, p, up) == 1);
    CHECK(face_sign(b, a, c, p, up) == -1);
    CHECK(face_sign(a, b, c, p, {1, 1, -1}) == -1);
  }
  {  // plane x = y, n = (-1, 1, 0): n . sigma = 0 for sigma = (1, 1, 1), then n_x = -1 decides
    const double b[3] = {0, 0, 1}, c[3] = {1, 1, 0}, p[3] = {2, 2, 2};
    CHECK(face_sign(o, b, c, p, up) == -1);
    CHECK(face_sign(b, o, c, p, up) == 1);
    CHECK(face_sign(o, b, c, p, {-1, 1, 1}) == 1);  // n . sigma = 2
  }
  {  // plane y = z through x: n = (0, -1, 1): n . sigma = 0, n_x = 0, n_y = -1 decides
    const double b[3] = {1, 0, 0}, c[3] = {0, 1, 1}, p[3] = {4, 3, 3};
    CHECK(face_sign(o, b, c, p, up) == -1);
    CHECK(face_sign(c, b, o, p, up) == 1);
  }
  {  // non-integer corners, exact zero only with exact normals: plane through 0.1-multiples
    const double a[3] = {0.5, 0.25, 0}, b[3] = {1.5, 0.25, 0}, c[3] = {0.5, 1.25, 0}, p[3] = {3, 4, 0};
    CHECK(face_sign(a, b, c, p, up) == 1);
  }
  // Antisymmetry: an odd permutation of the face flips the sign, whatever decides it.
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> small(-2, 2);
  int decided_late = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    double a[3], b[3], c[3], p[3];
    for (int x = 0; x < 3; ++x) {
      a[x] = small(rng);
      b[x] = small(rng);
      c[x] = small(rng);
      p[x] = small(rng);
    }
    if (collinear_exact(a, b, c)) continue;
    const std::array<int, 3> s{small(rng) >= 0 ? 1 : -1, small(rng) >= 0 ? 1 : -1, small(rng) >= 0 ? 1 : -1};
    const int f = face_sign(a, b, c, p, s);
    CHECK(f != 0);
    CHECK(face_sign(b, a, c, p, s) == -f);
    CHECK(face_sign(b, c, a, p, s) == f);
    CHECK(face_sign(a, c, b, p, s) == -f);
    decided_late += orient3d(a, b, c, p) == 0;
  }
  CHECK(decided_late > 100);  // the lattice makes many exact zeros
}

TEST_CASE("rasterize: a centre on a shared face, edge or vertex belongs to exactly one tet") {
  // Two tets sharing the face (0,0,0) (4,0,0) (0,4,0) in the plane z = 0 of a 9^3 box; and
  // 6 Kuhn tets sharing the main diagonal of a cube and its corners.
  const Dims dims{9, 9, 9};
  const double a[3] = {0, 0, 0}, b[3] = {4, 0, 0}, c[3] = {0, 4, 0}, up[3] = {1, 1, 3}, dn[3] = {1, 1, -3};
  // (Centres on the edge x + y = 4 are on the boundary of the two tets' union, and sigma =
  // (1, 1, 1) points out of it there: they belong to neither, as the rule says.)
  for (std::int64_t j = 0; j <= 3; ++j)
    for (std::int64_t i = 0; i + j <= 3; ++i) {
      CAPTURE(i);
      CAPTURE(j);
      CHECK(int(voxel_in_tet(a, b, c, up, i, j, 0, dims)) + int(voxel_in_tet(a, c, b, dn, i, j, 0, dims)) == 1);
    }
  // In a 5^3 box the cube [0, 4]^3 is the whole box, so its corners (4,4,4) and (0,0,0)
  // are box corners, where sigma points inwards.
  const TetMesh m = kuhn_mesh(1, 1, 1, 4);
  const std::vector<double> x = packed(m.points);
  const Dims box{5, 5, 5};
  for (std::int64_t t = 0; t <= 4; ++t) {  // points of the shared diagonal (all vertices of the 6 tets)
    int n = 0;
    for (std::size_t q = 0; q < m.num_tets(); ++q) {
      const std::uint32_t* tv = &m.tet[4 * q];
      n += voxel_in_tet(&x[3 * tv[0]], &x[3 * tv[1]], &x[3 * tv[2]], &x[3 * tv[3]], t, t, t, box);
    }
    CAPTURE(t);
    CHECK(n == 1);
  }
}

TEST_CASE("rasterize: random Delaunay meshes match the brute-force twin and cover the box once") {
  for (auto [dims, n_in, n_face, seed] : {std::tuple<Dims, int, int, int>{{9, 8, 7}, 40, 30, 1},
                                          {{6, 11, 5}, 80, 20, 2},
                                          {{12, 5, 4}, 10, 60, 3},
                                          {{2, 3, 7}, 5, 5, 4},
                                          {{10, 10, 10}, 300, 100, 5}}) {
    CAPTURE(seed);
    const TetMesh m = delaunay_box_mesh(dims, std::size_t(n_in), std::size_t(n_face), std::uint64_t(seed));
    const Grid g = unit_grid(dims[0], dims[1], dims[2]);
    const TetVoxels tv = rasterize(m, g);
    check_same(tv, brute_force(index_coordinates(m.points, g), m.tet, dims));
    check_exactly_once(tv);
    check_ascending(tv);
    CHECK(tv.flat_tets == 0);
    CHECK(tv.reversed_tets == 0);
  }
}

TEST_CASE("rasterize: lattice meshes (every vertex a voxel centre) match the twin and cover once") {
  SUBCASE("Delaunay of the full 4x4x4 lattice") {
    const Dims dims{4, 4, 4};
    const TetMesh m = lattice_mesh(dims, 1);
    const TetVoxels tv = rasterize(m, unit_grid(4, 4, 4));
    check_same(tv, brute_force(packed(m.points), m.tet, dims));
    check_exactly_once(tv);
  }
  SUBCASE("Delaunay of the even points of a 7x5x9 box") {
    const Dims dims{7, 5, 9};
    const TetMesh m = lattice_mesh(dims, 2);
    const TetVoxels tv = rasterize(m, unit_grid(7, 5, 9));
    check_same(tv, brute_force(packed(m.points), m.tet, dims));
    check_exactly_once(tv);
  }
  SUBCASE("Kuhn subdivisions, cube sides 1, 2 and 3") {
    for (int s : {1, 2, 3}) {
      CAPTURE(s);
      const TetMesh m = kuhn_mesh(3, 2, 2, s);
      const Dims dims{3 * s + 1, 2 * s + 1, 2 * s + 1};
      const TetVoxels tv = rasterize(m, unit_grid(dims[0], dims[1], dims[2]));
      check_same(tv, brute_force(packed(m.points), m.tet, dims));
      check_exactly_once(tv);
    }
  }
  SUBCASE("Delaunay of the full 6x6x6 lattice") {
    const Dims dims{6, 6, 6};
    const TetMesh m = lattice_mesh(dims, 1);
    const TetVoxels tv = rasterize(m, unit_grid(6, 6, 6));
    check_same(tv, brute_force(packed(m.points), m.tet, dims));
    check_exactly_once(tv);
  }
  SUBCASE("Kuhn subdivision with half-integer vertices (cube side 1.5)") {
    const TetMesh m = kuhn_mesh(4, 4, 2, 1.5);
    const Dims dims{7, 7, 4};
    const TetVoxels tv = rasterize(m, unit_grid(7, 7, 4));
    check_same(tv, brute_force(packed(m.points), m.tet, dims));
    check_exactly_once(tv);
  }
}

TEST_CASE("rasterize: a non-conforming mesh (hanging vertices) still covers every centre once") {
  // [0, 6] x [0, 6] x [0, 6] in Kuhn cubes of side 6 next to [6, 12] x ... in cubes of side 2:
  // the faces on x = 6 do not match (vertices of the fine side hang on the coarse faces);
  // the rule needs only disjoint interiors.
  const TetMesh coarse = kuhn_mesh(1, 1, 1, 6), fine = kuhn_mesh(3, 3, 3, 2, {6, 0, 0});
  TetMesh m = coarse;
  const std::uint32_t off = std::uint32_t(m.num_points());
  for (std::size_t v = 0; v < fine.num_points(); ++v) m.points.push_back(fine.points[v]);
  for (std::uint32_t id : fine.tet) m.tet.push_back(id + off);
  const Dims dims{13, 7, 7};
  const TetVoxels tv = rasterize(m, unit_grid(13, 7, 7));
  check_same(tv, brute_force(packed(m.points), m.tet, dims));
  check_exactly_once(tv);
}

TEST_CASE("rasterize: vertices moved by a few ulps (floating-point filter at its limit) match the twin") {
  // Interior lattice vertices of a Kuhn mesh moved by a few units in the last place: faces
  // pass within about 1e-15 of voxel centres, so the filter cannot decide and the exact
  // path must agree with the twin. Boundary vertices stay, so the box is still covered.
  const TetMesh m = kuhn_mesh(4, 3, 3, 2);
  const Dims dims{9, 7, 7};
  for (std::uint64_t seed : {11u, 12u, 13u}) {
    CAPTURE(seed);
    std::mt19937_64 rng(seed);
    std::uniform_int_distribution<int> ulps(-3, 3);
    std::vector<double> x = packed(m.points);
    for (std::size_t v = 0; v < m.num_points(); ++v)
      for (int a = 0; a < 3; ++a) {
        double& c = x[3 * v + std::size_t(a)];
        const bool boundary = c == 0 || c == double(dims[std::size_t(a)] - 1);
        if (!boundary) c += ulps(rng) * std::ldexp(1.0, std::ilogb(c) - 52);
      }
    const TetVoxels tv = rasterize_index_space(x, m.tet, dims);
    check_same(tv, brute_force(x, m.tet, dims));
    check_exactly_once(tv);
  }
}

TEST_CASE("rasterize: oblique direction, anisotropic spacing, reflection") {
  // The mesh is made in world mm from index-space points (corners, box-face points, lattice
  // points and random ones), so the world -> index round trip and the snapping are exercised.
  for (bool reflect : {false, true}) {
    CAPTURE(reflect);
    Grid g;
    g.dims = {11, 9, 7};
    g.spacing = {0.957, 0.6, 1.5};
    g.origin = {-12.3, 45.6, 7.8};
    const double th = 0.7, ph = 0.3;
    Mat3 rz, rx;
    rz(0, 0) = std::cos(th), rz(0, 1) = -std::sin(th), rz(1, 0) = std::sin(th), rz(1, 1) = std::cos(th);
    rx(1, 1) = std::cos(ph), rx(1, 2) = -std::sin(ph), rx(2, 1) = std::sin(ph), rx(2, 2) = std::cos(ph);
    g.direction = rz * rx;
    if (reflect)
      for (int r = 0; r < 3; ++r) g.direction(r, 0) = -g.direction(r, 0);
    const Dims dims = g.dims;
    const TetMesh unit = delaunay_box_mesh(dims, 60, 40, 21);
    Points idx = unit.points;
    for (std::int64_t k = 0; k < dims[2]; k += 3)  // lattice points, several on the box faces
      for (std::int64_t j = 0; j < dims[1]; j += 4)
        for (std::int64_t i = 0; i < dims[0]; i += 5) idx.push_back({double(i), double(j), double(k)});
    Points world;
    for (std::size_t v = 0; v < idx.size(); ++v) world.push_back(g.index_to_world(idx[v]));
    const TetMesh m = Triangulation(world).to_tet_mesh();
    const TetVoxels tv = rasterize(m, g);
    const std::vector<double> ijk = index_coordinates(m.points, g);
    check_same(tv, brute_force(ijk, m.tet, dims));
    check_exactly_once(tv);
    CHECK(tv.reversed_tets == (reflect ? m.num_tets() - tv.flat_tets : 0));
    // The corners came back exactly (snapped).
    std::size_t corners = 0;
    for (std::size_t v = 0; v < m.num_points(); ++v) {
      bool c = true;
      for (int a = 0; a < 3; ++a) c = c && (ijk[3 * v + a] == 0 || ijk[3 * v + a] == double(dims[a] - 1));
      corners += c;
    }
    CHECK(corners == 8);
  }
}

TEST_CASE("rasterize: counts add up to the voxels and follow the volumes of large tets") {
  // The mesh covers the voxels themselves, [-1/2, n - 1/2] per axis, so the tet volumes sum
  // to the number of voxels and each tet's count should follow its volume.
  const Dims dims{41, 37, 33};
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(0.2, 0.8);
  Points p;
  for (int c = 0; c < 8; ++c) p.push_back({c & 1 ? 40.5 : -0.5, c & 2 ? 36.5 : -0.5, c & 4 ? 32.5 : -0.5});
  for (int n = 0; n < 6; ++n) p.push_back({41 * u(rng) - 0.5, 37 * u(rng) - 0.5, 33 * u(rng) - 0.5});
  const TetMesh m = Triangulation(p).to_tet_mesh();
  const Grid g = unit_grid(dims[0], dims[1], dims[2]);
  const TetVoxels tv = rasterize(m, g);
  CHECK(tv.begin.back() == g.num_voxels());
  check_exactly_once(tv);
  const std::vector<double> x = packed(m.points);
  double sum_rel = 0, sum_v = 0;
  int large = 0;
  for (std::size_t t = 0; t < m.num_tets(); ++t) sum_v += tet_volume(x, &m.tet[4 * t]);
  CHECK(sum_v == doctest::Approx(double(g.num_voxels())).epsilon(1e-9));
  for (std::size_t t = 0; t < m.num_tets(); ++t) {
    const double v = tet_volume(x, &m.tet[4 * t]);
    if (v < 2000) continue;
    // Steiner: the unit cubes of the counted centres lie in T + B(r) and cover T - B(r),
    // r = sqrt(3)/2, so |count - V| <= A r + M r^2 + 4/3 pi r^3, M <= (pi/2) sum of edges.
    const std::uint32_t* q = &m.tet[4 * t];
    double area = 0, edges = 0;
    for (int f = 0; f < 4; ++f) {
      const Vec3 a = m.points[q[(f + 1) % 4]], b = m.points[q[(f + 2) % 4]], c = m.points[q[(f + 3) % 4]];
      area += norm(cross(b - a, c - a)) / 2;
    }
    for (int e0 = 0; e0 < 4; ++e0)
      for (int e1 = e0 + 1; e1 < 4; ++e1) edges += norm(m.points[q[e1]] - m.points[q[e0]]);
    const double r = std::sqrt(3.0) / 2;
    const double bound = area * r + 1.5707963 * edges * r * r + 4.18879 * r * r * r;
    const double n = double(tv.count(t));
    CAPTURE(t);
    CHECK(std::fabs(n - v) <= bound);
    sum_rel += std::fabs(n - v) / v;
    ++large;
  }
  REQUIRE(large >= 5);
  MESSAGE("mean relative count error of ", large, " large tets: ", sum_rel / large);
  CHECK(sum_rel / large < 0.02);
}

TEST_CASE("rasterize: the same arrays for 1 and 2 threads") {
  const Dims dims{40, 36, 30};
  const TetMesh m = delaunay_box_mesh(dims, 4000, 500, 41);
  REQUIRE(m.num_tets() > 3 * 4096);  // several parallel chunks
  const Grid g = unit_grid(dims[0], dims[1], dims[2]);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const TetVoxels one = rasterize(m, g);
  const Volume<std::int32_t> tov1 = tet_of_voxel(one, g);
  omp_set_num_threads(2);
  const TetVoxels two = rasterize(m, g);
  const Volume<std::int32_t> tov2 = tet_of_voxel(two, g);
  omp_set_num_threads(saved);
  check_same(one, two);
  CHECK(tov1.data == std::vector<std::int32_t>(tov2.data.begin(), tov2.data.end()));
  check_exactly_once(one);
}

TEST_CASE("rasterize: a mesh that does not cover the box leaves -1 outside") {
  // Tets over x in [3, 12] of a 16-wide box: the centres with 3 <= i <= 12 are covered once
  // (on x = 3 sigma points to +x, on x = 12 to -x, both into the mesh), all others by none.
  const Dims dims{16, 6, 5};
  std::mt19937_64 rng(51);
  std::uniform_real_distribution<double> ux(3, 12), uy(0, 5), uz(0, 4);
  Points p;
  for (int c = 0; c < 8; ++c) p.push_back({c & 1 ? 12.0 : 3.0, c & 2 ? 5.0 : 0.0, c & 4 ? 4.0 : 0.0});
  for (int n = 0; n < 60; ++n) p.push_back({ux(rng), uy(rng), uz(rng)});
  const TetMesh m = Triangulation(p).to_tet_mesh();
  const Grid g = unit_grid(dims[0], dims[1], dims[2]);
  const TetVoxels tv = rasterize(m, g);
  check_same(tv, brute_force(packed(m.points), m.tet, dims));
  const Volume<std::int32_t> tov = tet_of_voxel(tv, g);
  const std::vector<int> mult = multiplicity(tv);
  std::size_t wrong = 0;
  for (std::int64_t k = 0; k < dims[2]; ++k)
    for (std::int64_t j = 0; j < dims[1]; ++j)
      for (std::int64_t i = 0; i < dims[0]; ++i) {
        const bool in = i >= 3 && i <= 12;
        const std::size_t n = g.index(i, j, k);
        wrong += in ? (mult[n] != 1 || tov.data[n] < 0) : (mult[n] != 0 || tov.data[n] != -1);
      }
  CHECK(wrong == 0);
  CHECK(tov.same_geometry(g));
}

TEST_CASE("rasterize: index_coordinates snaps to the lattice within 1e-9 only") {
  Grid g;
  g.dims = {5, 5, 5};
  g.spacing = {0.957, 0.3, 1.1};
  g.origin = {0.1, -0.2, 0.7};
  Points p;
  p.push_back(g.index_to_world({4, 0, 3}));  // a round trip that is not exact in general
  p.push_back(g.index_to_world({2 + 1e-8, 1 - 1e-8, 0.5}));
  const std::vector<double> x = index_coordinates(p, g);
  CHECK(x[0] == 4);
  CHECK(x[1] == 0);
  CHECK(x[2] == 3);
  CHECK(!std::signbit(x[1]));
  CHECK(x[3] != 2);
  CHECK(x[3] == doctest::Approx(2 + 1e-8).epsilon(1e-12));
  CHECK(x[4] != 1);
  CHECK(x[5] == doctest::Approx(0.5));
  Points bad;
  bad.push_back({NAN, 0, 0});
  CHECK_THROWS_AS(index_coordinates(bad, g), Error);
  bad.set(0, {1e13, 0, 0});
  CHECK_THROWS_AS(index_coordinates(bad, g), Error);
}

TEST_CASE("rasterize: flat tets hold nothing; bad input throws") {
  const Dims dims{5, 5, 5};
  const std::vector<double> x = {0, 0, 0, 4, 0, 0, 0, 4, 0, 2, 2, 0, 0, 0, 4};
  const TetVoxels tv = rasterize_index_space(x, {0, 1, 2, 3, 0, 1, 2, 4}, dims);
  CHECK(tv.flat_tets == 1);
  CHECK(tv.count(0) == 0);
  CHECK(tv.count(1) > 0);
  const TetVoxels none = rasterize_index_space(x, {}, dims);
  CHECK(none.num_tets() == 0);
  CHECK(none.voxel.empty());
  const Volume<std::int32_t> tov = tet_of_voxel(none, unit_grid(5, 5, 5));
  CHECK(std::all_of(tov.data.begin(), tov.data.end(), [](std::int32_t t) { return t == -1; }));
  CHECK_THROWS_AS(rasterize_index_space(x, {0, 1, 2, 7}, dims), Error);
  CHECK_THROWS_AS(rasterize_index_space({0, 0, 0, NAN, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 1, 2, 3}, dims), Error);
  CHECK_THROWS_AS(rasterize_index_space(x, {0, 1, 2, 4}, {0, 5, 5}), Error);
  CHECK_THROWS_AS(rasterize_index_space(x, {0, 1, 2, 4}, {70000, 70000, 1}), Error);
}

TEST_CASE("rasterize: labels_to_volume and majority_labels") {
  Grid g;
  g.dims = {14, 12, 9};
  g.spacing = {0.8, 0.8, 1.25};
  g.origin = {5, -3, 2};
  const TetMesh unit = delaunay_box_mesh(g.dims, 400, 100, 61);  // many tets hold no centre
  TetMesh m = unit;
  for (std::size_t v = 0; v < m.num_points(); ++v) m.points.set(v, g.index_to_world(unit.points[v]));
  const TetVoxels tv = rasterize(m, g);
  const std::size_t nt = m.num_tets();

  std::vector<std::int32_t> tl(nt);
  for (std::size_t t = 0; t < nt; ++t) tl[t] = std::int32_t(t % 7) - 2;
  const Volume<std::int32_t> lv = labels_to_volume(tl, tv, g);
  const Volume<std::int32_t> tov = tet_of_voxel(tv, g);
  const Volume<std::int32_t> lv2 = labels_to_volume(tl, tov);
  CHECK(lv.same_geometry(g));
  CHECK(lv.data == std::vector<std::int32_t>(lv2.data.begin(), lv2.data.end()));
  for (std::size_t n = 0; n < lv.data.size(); ++n) REQUIRE(lv.data[n] == tl[std::size_t(tov.data[n])]);
  CHECK_THROWS_AS(labels_to_volume(std::vector<std::int32_t>(nt + 1, 0), tv, g), Error);

  // A label volume: three slabs along i with a sphere in the middle.
  Volume<std::int32_t> labels(g, 0);
  for (std::int64_t k = 0; k < g.nz(); ++k)
    for (std::int64_t j = 0; j < g.ny(); ++j)
      for (std::int64_t i = 0; i < g.nx(); ++i) {
        const double r2 = (i - 7.0) * (i - 7.0) + (j - 6.0) * (j - 6.0) + (k - 4.0) * (k - 4.0);
        labels(i, j, k) = r2 < 10 ? 9 : std::int32_t(i / 5);
      }
  const TetLabels ml = majority_labels(tv, labels, m);
  REQUIRE(ml.label.size() == nt);
  std::size_t from_nearest = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    CAPTURE(t);
    if (tv.count(t) == 0) {
      CHECK(ml.from_nearest[t] == 1);
      ++from_nearest;
      Vec3 c{0, 0, 0};
      for (int q = 0; q < 4; ++q) c += unit.points[unit.tet[4 * t + std::size_t(q)]];
      c = 0.25 * c;
      std::int64_t ii[3];
      for (int a = 0; a < 3; ++a)
        ii[a] = std::clamp<std::int64_t>(std::int64_t(std::floor(c[a] + 0.5)), 0, g.dims[std::size_t(a)] - 1);
      CHECK(ml.label[t] == labels(ii[0], ii[1], ii[2]));
      continue;
    }
    CHECK(ml.from_nearest[t] == 0);
    std::vector<int> hist(10, 0);
    for (std::uint64_t e = tv.begin[t]; e < tv.begin[t + 1]; ++e) ++hist[std::size_t(labels.data[tv.voxel[e]])];
    const int best = int(std::max_element(hist.begin(), hist.end()) - hist.begin());  // first max: smallest label
    CHECK(ml.label[t] == best);
  }
  CHECK(from_nearest == ml.num_from_nearest);
  CHECK(from_nearest > 0);
  // Labels constant on every tet come back unchanged through the volume.
  const TetLabels back = majority_labels(tv, lv, m);
  std::size_t differ = 0;
  for (std::size_t t = 0; t < nt; ++t) differ += tv.count(t) > 0 && back.label[t] != tl[t];
  CHECK(differ == 0);
}
