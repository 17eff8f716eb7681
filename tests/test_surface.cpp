// Tests of src/surface: marching cubes, topology checks, smoothing, decimation, distances.
#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <cstdint>
#include <random>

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
