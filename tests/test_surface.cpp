// Tests of src/surface: marching cubes, topology checks, smoothing, decimation, distances.
#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <cstdint>
#include <algorithm>
#include <array>
#include <random>
#include <utility>

#include "surface/marching_cubes.hpp"
#include "surface/mesh_topology.hpp"

using namespace vseg;

namespace {

// Ball of radius r (index units) centred in an n^3 grid: value = r - |p - c|, so the 0
// iso-surface is the sphere.
Volume<float> ball_distance(int n, double r, Vec3 spacing = {1, 1, 1}) {
  Volume<float> v(n, n, n);
  v.spacing = spacing;
  double c = (n - 1) / 2.0;
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        Vec3 d{(i - c) * spacing.x, (j - c) * spacing.y, (k - c) * spacing.z};
        v(i, j, k) = float(r - norm(d));
      }
  return v;
}

}  // namespace

TEST_CASE("marching_cubes: sphere is a closed, outward-oriented 2-manifold of genus 0") {
  auto vol = ball_distance(40, 14.0);
  TriMesh m = marching_cubes(vol, 0.0f);
  REQUIRE(m.num_faces() > 1000);
  TopologyReport t = analyze_topology(m);
  CHECK(t.closed_manifold());
  CHECK(t.components == 1);
  CHECK(t.euler == 2);
  double exact = 4.0 / 3.0 * M_PI * 14.0 * 14.0 * 14.0;
  CHECK(signed_volume(m) == doctest::Approx(exact).epsilon(0.01));  // > 0: normals point out
  for (std::size_t p = 0; p < m.num_points(); ++p) {
    Vec3 q = m.points[p] - Vec3{19.5, 19.5, 19.5};
    CHECK(std::abs(norm(q) - 14.0) < 0.05);  // linear interpolation of a distance field
  }
}

TEST_CASE("marching_cubes: anisotropic spacing and oblique direction map vertices to world mm") {
  auto vol = ball_distance(48, 9.0, {0.5, 0.75, 1.25});  // half-extent 11.75 mm in x
  double c = std::cos(0.4), s = std::sin(0.4);
  vol.direction.m = {c, -s, 0, s, c, 0, 0, 0, 1};
  vol.origin = {10, -20, 5};
  TriMesh m = marching_cubes(vol, 0.0f);
  CHECK(analyze_topology(m).closed_manifold());
  Vec3 centre = vol.index_to_world({23.5, 23.5, 23.5});
  double worst = 0;
  for (std::size_t p = 0; p < m.num_points(); ++p) worst = std::max(worst, std::abs(norm(m.points[p] - centre) - 9.0));
  CHECK(worst < 0.1);
  CHECK(signed_volume(m) == doctest::Approx(4.0 / 3.0 * M_PI * 729.0).epsilon(0.02));
}

TEST_CASE("marching_cubes: random fields with many ambiguous faces stay watertight and manifold") {
  for (std::uint32_t seed : {1u, 2u, 3u, 4u}) {
    CAPTURE(seed);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    int n = 18;
    Volume<float> v(n, n, n, -1.f);  // border stays outside, so the surface is closed
    for (int k = 1; k < n - 1; ++k)
      for (int j = 1; j < n - 1; ++j)
        for (int i = 1; i < n - 1; ++i) v(i, j, k) = u(rng);
    MarchingCubesStats st;
    TriMesh m = marching_cubes(v, 0.0f, &st);
    CHECK(st.ambiguous_faces > 100);
    TopologyReport t = analyze_topology(m);
    CHECK(t.boundary_edges == 0);
    CHECK(t.nonmanifold_edges == 0);
    CHECK(t.inconsistent_edges == 0);
    CHECK(t.nonmanifold_vertices == 0);
    CHECK(signed_volume(m) > 0);
  }
}

TEST_CASE("marching_cubes: exact iso values on grid points and a binary mask still close") {
  Volume<float> v(12, 12, 12, 0.f);
  for (int k = 3; k < 9; ++k)
    for (int j = 3; j < 9; ++j)
      for (int i = 3; i < 9; ++i) v(i, j, k) = 1.f;
  v(5, 5, 2) = 0.5f;  // exactly on the iso value: counts as outside
  TriMesh m = marching_cubes(v, 0.5f);
  CHECK(analyze_topology(m).closed_manifold());
  // 6^3 block of inside points, surface half-way between inside and outside points: 7^3 box
  // minus the corner cut-offs; the volume lies between the inner and outer cubes.
  double vol = signed_volume(m);
  CHECK(vol > 5.0 * 5 * 5);
  CHECK(vol < 6.0 * 6 * 6);
}

TEST_CASE("marching_cubes: 1 thread and 2 threads give identical meshes") {
  auto vol = ball_distance(36, 12.5);
  int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  TriMesh a = marching_cubes(vol, 0.0f);
  omp_set_num_threads(2);
  TriMesh b = marching_cubes(vol, 0.0f);
  omp_set_num_threads(saved);
  CHECK(a.tri == b.tri);
  CHECK(a.points.x == b.points.x);
  CHECK(a.points.z == b.points.z);
}

TEST_CASE("vertex_adjacency: a tetrahedron surface has every vertex adjacent to the other three") {
  TriMesh m;
  for (Vec3 p : {Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}}) m.points.push_back(p);
  m.tri = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  auto t = analyze_topology(m);
  CHECK(t.closed_manifold());
  CHECK(t.euler == 2);
  CHECK(signed_volume(m) == doctest::Approx(1.0 / 6.0));
  auto A = vertex_adjacency(m);
  for (int v = 0; v < 4; ++v) CHECK(A.offset[v + 1] - A.offset[v] == 3);
  m.tri[0] = 1, m.tri[2] = 0;  // flip one face
  CHECK(analyze_topology(m).inconsistent_edges == 3);
}

#include "surface/decimate.hpp"
#include "surface/smoothing.hpp"
#include "surface/surface_distance.hpp"

namespace {

// Brute-force twin of the BVH: the nearest of all triangles.
double brute_distance(const TriMesh& m, Vec3 p) {
  double best = 1e300;
  for (std::size_t f = 0; f < m.num_faces(); ++f)
    best = std::min(best, point_triangle_distance2(p, m.points[m.tri[3 * f]], m.points[m.tri[3 * f + 1]],
                                                   m.points[m.tri[3 * f + 2]]));
  return std::sqrt(best);
}

// Signed volume-preserving flip check: every face normal of `after` agrees with the
// direction from the centre (sphere-like inputs only).
std::size_t inward_faces(const TriMesh& m, Vec3 centre) {
  std::size_t bad = 0;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    Vec3 a = m.points[m.tri[3 * f]], b = m.points[m.tri[3 * f + 1]], c = m.points[m.tri[3 * f + 2]];
    if (dot(cross(b - a, c - a), (a + b + c) / 3.0 - centre) <= 0) ++bad;
  }
  return bad;
}

}  // namespace

TEST_CASE("point_triangle_distance2: every Voronoi region against dense sampling of the triangle") {
  Vec3 a{0, 0, 0}, b{2, 0, 0}, c{0.5, 1.5, 0};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2, 3);
  for (int q = 0; q < 300; ++q) {
    Vec3 p{u(rng), u(rng), u(rng) * 0.5};
    double d = std::sqrt(point_triangle_distance2(p, a, b, c));
    double best = 1e300;
    for (int s = 0; s <= 200; ++s)
      for (int t = 0; s + t <= 200; ++t) {
        Vec3 x = a + (s / 200.0) * (b - a) + (t / 200.0) * (c - a);
        best = std::min(best, norm(p - x));
      }
    CHECK(d <= best + 1e-12);
    CHECK(d >= best - 0.02);  // grid resolution
  }
}

TEST_CASE("point_triangle_distance2 on random and flat triangles agrees with its slow twin (plane projection if inside, else the nearest of three segments)") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  // The slow twin: the foot of the perpendicular on the plane when its barycentric coordinates
  // are all >= 0 (solved from the 2x2 normal equations), else the best clamped segment point.
  const auto twin = [](Vec3 p, Vec3 a, Vec3 b, Vec3 c) {
    const Vec3 e1 = b - a, e2 = c - a, w = p - a;
    const double g11 = dot(e1, e1), g12 = dot(e1, e2), g22 = dot(e2, e2), det = g11 * g22 - g12 * g12;
    if (det > 1e-12 * g11 * g22) {
      const double s = (g22 * dot(w, e1) - g12 * dot(w, e2)) / det, t = (g11 * dot(w, e2) - g12 * dot(w, e1)) / det;
      if (s >= 0 && t >= 0 && s + t <= 1) return a + e1 * s + e2 * t;
    }
    Vec3 best = a;
    for (const auto& [x, y] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) {
      const Vec3 e = y - x;
      const double l2 = dot(e, e);
      const Vec3 q = l2 > 0 ? x + e * std::clamp(dot(p - x, e) / l2, 0.0, 1.0) : x;
      if (norm2(q - p) < norm2(best - p)) best = q;
    }
    return best;
  };
  int inside = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 a{u(rng), u(rng), u(rng)}, b{u(rng), u(rng), u(rng)};
    // Every fifth triangle degenerate (c on the line ab, or c == a).
    const Vec3 c = i % 5 == 0 ? (i % 10 == 0 ? a : a + (b - a) * 0.3) : Vec3{u(rng), u(rng), u(rng)};
    const Vec3 p{u(rng), u(rng), u(rng)};
    Vec3 q;
    point_triangle_distance2(p, a, b, c, &q);
    const Vec3 r = twin(p, a, b, c);
    REQUIRE(norm(q - p) == doctest::Approx(norm(r - p)).epsilon(1e-9));
    CHECK(norm(q - r) < 1e-9 * (1 + norm(r - p)) + 1e-9);
    inside += norm(q - a) > 1e-9 && norm(q - b) > 1e-9 && norm(q - c) > 1e-9;
  }
  CHECK(inside > 1000);
}

TEST_CASE("TriangleBvh: distances equal the brute-force twin on a marching-cubes mesh") {
  auto vol = ball_distance(20, 6.3);
  TriMesh m = marching_cubes(vol, 0.0f);
  TriangleBvh bvh(m);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3, 23);
  for (int q = 0; q < 400; ++q) {
    Vec3 p{u(rng), u(rng), u(rng)};
    CHECK(std::sqrt(bvh.distance2(p)) == doctest::Approx(brute_distance(m, p)).epsilon(1e-12));
  }
}

TEST_CASE("metro_distance: identical meshes are at distance zero, a shifted copy at the shift") {
  auto vol = ball_distance(24, 8.0);
  TriMesh a = marching_cubes(vol, 0.0f);
  MetroResult same = metro_distance(a, a, 20000);
  CHECK(same.hausdorff < 1e-12);
  CHECK(same.forward.samples == doctest::Approx(20000).epsilon(0.02));
  // a sphere of radius 8 against concentric radius 8.5 (distance field iso 0.5 -> r = 7.5)
  TriMesh inner = marching_cubes(vol, 0.5f);
  MetroResult r = metro_distance(a, inner, 20000);
  CHECK(r.forward.mean == doctest::Approx(0.5).epsilon(0.05));
  CHECK(r.backward.mean == doctest::Approx(0.5).epsilon(0.05));
  CHECK(r.hausdorff < 0.6);
  std::size_t hist_total = 0;
  for (auto c : r.forward.histogram) hist_total += c;
  CHECK(hist_total == r.forward.samples);
}

TEST_CASE("sdf_distance: the exact sphere SDF matches the analytic distance of sampled points") {
  // Triangles of an octahedron inscribed in the unit sphere: the sampled distance of a
  // point q on a face to the sphere is 1 - |q|; the mean over area equals a closed-form value
  // that we check against a direct high-sample estimate.
  TriMesh m;
  for (Vec3 p : {Vec3{1, 0, 0}, Vec3{-1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, -1, 0}, Vec3{0, 0, 1}, Vec3{0, 0, -1}})
    m.points.push_back(p);
  m.tri = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
  auto sdf = [](Vec3 p) { return norm(p) - 1.0; };
  DistanceStats s = sdf_distance(m, sdf, 200000, 3);
  // vertices touch the sphere; face centres are at 1/sqrt(3) from the origin
  CHECK(s.max == doctest::Approx(1 - 1 / std::sqrt(3.0)).epsilon(0.01));
  CHECK(s.area == doctest::Approx(8 * std::sqrt(3.0) / 2).epsilon(1e-12));
  Points pts = sample_surface(m, 50000, 9);
  double mean = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) mean += 1 - norm(pts[i]);
  mean /= double(pts.size());
  CHECK(s.mean == doctest::Approx(mean).epsilon(0.01));
}

TEST_CASE("taubin_smooth: keeps the volume of a noisy sphere while reducing its roughness") {
  auto vol = ball_distance(40, 14.0);
  TriMesh m = marching_cubes(vol, 0.0f);
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, 0.15);
  for (std::size_t p = 0; p < m.num_points(); ++p) m.points.set(p, m.points[p] + Vec3{g(rng), g(rng), g(rng)});
  auto radial_error = [](const TriMesh& x) {
    double e = 0;
    for (std::size_t p = 0; p < x.num_points(); ++p) e += std::abs(norm(x.points[p] - Vec3{19.5, 19.5, 19.5}) - 14.0);
    return e / double(x.num_points());
  };
  double before = radial_error(m), vol_before = signed_volume(m);
  TriMesh lap = m;
  laplacian_smooth(lap, 0.5, 20);
  taubin_smooth(m);
  CHECK(radial_error(m) < 0.5 * before);
  CHECK(signed_volume(m) == doctest::Approx(vol_before).epsilon(0.01));
  CHECK(signed_volume(lap) < 0.98 * vol_before);  // plain Laplacian shrinks; Taubin does not
}

TEST_CASE("hc_smooth: one step lowers the noise and keeps the sphere's volume within 1%") {
  auto vol = ball_distance(40, 14.0);
  TriMesh m = marching_cubes(vol, 0.0f);
  std::mt19937 rng(6);
  std::normal_distribution<double> g(0, 0.15);
  for (std::size_t p = 0; p < m.num_points(); ++p) m.points.set(p, m.points[p] + Vec3{g(rng), g(rng), g(rng)});
  double vol_before = signed_volume(m);
  double rough_before = 0, rough_after = 0;
  for (std::size_t p = 0; p < m.num_points(); ++p) rough_before += std::abs(norm(m.points[p] - Vec3{19.5, 19.5, 19.5}) - 14.0);
  hc_smooth(m, {0.0, 0.5, 2});
  for (std::size_t p = 0; p < m.num_points(); ++p) rough_after += std::abs(norm(m.points[p] - Vec3{19.5, 19.5, 19.5}) - 14.0);
  CHECK(rough_after < 0.7 * rough_before);
  CHECK(signed_volume(m) == doctest::Approx(vol_before).epsilon(0.01));
}

TEST_CASE("decimate_qem: a closed sphere stays a closed outward manifold at the target face count") {
  auto vol = ball_distance(48, 18.0);
  TriMesh m = marching_cubes(vol, 0.0f);
  REQUIRE(m.num_faces() > 10000);
  for (std::size_t target : {4000u, 1000u, 200u}) {
    CAPTURE(target);
    TriMesh d = m;
    DecimateParams p;
    p.target_faces = target;
    DecimateStats st;
    decimate_qem(d, p, &st);
    CHECK(std::abs(double(d.num_faces()) - double(target)) <= 0.01 * double(target) + 1);
    TopologyReport t = analyze_topology(d);
    CHECK(t.closed_manifold());
    CHECK(t.euler == 2);
    CHECK(inward_faces(d, {23.5, 23.5, 23.5}) == 0);
    // quadric placement keeps the surface on the sphere
    MetroResult r = metro_distance(d, m, 20000);
    CHECK(r.forward.mean < (target >= 1000 ? 0.05 : 0.2));
  }
}

TEST_CASE("decimate_qem: a flat open square keeps its boundary and its plane") {
  TriMesh m;
  int n = 30;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.points.push_back({double(i), double(j), 0});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      std::uint32_t a = std::uint32_t(j * (n + 1) + i), b = a + 1, c = a + std::uint32_t(n + 1), d = c + 1;
      m.tri.insert(m.tri.end(), {a, b, d, a, d, c});
    }
  DecimateParams p;
  p.target_faces = 300;
  decimate_qem(m, p);
  CHECK(m.num_faces() <= 302);
  double zmax = 0, area = 0;
  for (std::size_t v = 0; v < m.num_points(); ++v) zmax = std::max(zmax, std::abs(m.points.z[v]));
  CHECK(zmax == 0);
  area = surface_area(m);
  CHECK(area == doctest::Approx(double(n * n)).epsilon(1e-9));
  CHECK(analyze_topology(m).boundary_edges == 4 * std::size_t(n));  // boundary untouched
}

TEST_CASE("marching_cubes_closed: an object cut by the volume border is capped and closed") {
  // a ball centred on a corner of the grid: only an eighth lies inside the volume
  Volume<float> v(20, 20, 20);
  v.spacing = {0.5, 0.5, 0.5};
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 20; ++i) v(i, j, k) = float(6.0 - 0.5 * std::sqrt(double(i * i + j * j + k * k)));
  CHECK_FALSE(analyze_topology(marching_cubes(v, 0.0f)).closed_manifold());
  TriMesh m = marching_cubes_closed(v, 0.0f);
  TopologyReport t = analyze_topology(m);
  CHECK(t.closed_manifold());
  CHECK(t.components == 1);
  // the cap lies on the border voxel centres: the solid is the eighth-ball, volume pi r^3 / 6
  CHECK(signed_volume(m) == doctest::Approx(M_PI * 216.0 / 6.0).epsilon(0.03));
  double lo = 1e9;
  for (std::size_t p = 0; p < m.num_points(); ++p) lo = std::min({lo, m.points.x[p], m.points.y[p], m.points.z[p]});
  CHECK(std::abs(lo) <= 0.5 * 1e-3 + 1e-12);  // the cap: border voxel centres, within the edge clamp
}

TEST_CASE("marching_cubes: values exactly at iso never put two vertices at one position") {
  // A binary mask at iso 0.5 with plateaus at exactly 0.5: without the edge clamp, the
  // vertices of several edges would meet at the grid points valued 0.5.
  Volume<float> v(10, 10, 10, 0.f);
  for (int k = 2; k < 8; ++k)
    for (int j = 2; j < 8; ++j)
      for (int i = 2; i < 8; ++i) v(i, j, k) = (i + j + k) % 3 == 0 ? 0.5f : 1.f;
  for (TriMesh m : {marching_cubes(v, 0.5f), marching_cubes_closed(v, 0.5f)}) {
    std::vector<std::array<double, 3>> pos;
    for (std::size_t p = 0; p < m.num_points(); ++p) pos.push_back({m.points.x[p], m.points.y[p], m.points.z[p]});
    std::sort(pos.begin(), pos.end());
    CHECK(std::adjacent_find(pos.begin(), pos.end()) == pos.end());
    CHECK(analyze_topology(m).closed_manifold());
  }
}

TEST_CASE("metro distances equal the analytic distance to a box and between parallel squares") {
  // closed unit cube [0,1]^3, 12 triangles, outward
  TriMesh cube;
  for (int c = 0; c < 8; ++c) cube.points.push_back({double(c & 1), double((c >> 1) & 1), double((c >> 2) & 1)});
  cube.tri = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  REQUIRE(analyze_topology(cube).closed_manifold());
  CHECK(signed_volume(cube) == doctest::Approx(1.0));
  auto box_distance = [](Vec3 p) {  // exact unsigned distance to the surface of [0,1]^3
    Vec3 q{std::abs(p.x - 0.5) - 0.5, std::abs(p.y - 0.5) - 0.5, std::abs(p.z - 0.5) - 0.5};
    Vec3 o{std::max(q.x, 0.0), std::max(q.y, 0.0), std::max(q.z, 0.0)};
    double inside = std::min(std::max({q.x, q.y, q.z}), 0.0);
    return std::abs(norm(o) + inside);
  };
  TriangleBvh bvh(cube);
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1, 2);
  for (int q = 0; q < 2000; ++q) {
    Vec3 p{u(rng), u(rng), u(rng)};
    CHECK(std::sqrt(bvh.distance2(p)) == doctest::Approx(box_distance(p)).epsilon(1e-12));
  }
  // two unit squares 0.3 apart: every sample of one is exactly 0.3 from the other
  TriMesh a, b;
  for (Vec3 p : {Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{1, 1, 0}}) {
    a.points.push_back(p);
    b.points.push_back(p + Vec3{0, 0, 0.3});
  }
  a.tri = b.tri = {0, 1, 3, 0, 3, 2};
  MetroResult r = metro_distance(a, b, 10000);
  CHECK(r.forward.mean == doctest::Approx(0.3).epsilon(1e-12));
  CHECK(r.backward.rms == doctest::Approx(0.3).epsilon(1e-12));
  CHECK(r.hausdorff == doctest::Approx(0.3).epsilon(1e-12));
}
