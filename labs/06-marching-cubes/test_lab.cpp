// Lab 06 tests: the student's table-driven marching cubes against the engine's
// vseg::marching_cubes / marching_cubes_closed (loop tracing with the asymptotic decider):
// the same vertices always, the same faces where no face is ambiguous, and closed, oriented
// 2-manifolds whatever the rule.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"
#include "surface/marching_cubes.hpp"

namespace {

using Rng = lab::Rng;

// v = R - |p - c| over an anisotropic grid (inside: v > 0), p in mm
vseg::Volume<float> ball(int nx, int ny, int nz, vseg::Vec3 sp, vseg::Vec3 c, vseg::Vec3 radii) {
  vseg::Volume<float> v(nx, ny, nz, 0.0f);
  v.spacing = sp;
  v.origin = {-3.5, 2.25, 10};
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const double x = (i * sp.x - c.x) / radii.x, y = (j * sp.y - c.y) / radii.y, z = (k * sp.z - c.z) / radii.z;
        v(i, j, k) = float(1.0 - std::sqrt(x * x + y * y + z * z));
      }
  return v;
}

vseg::Volume<float> noise(int n, std::uint64_t seed) {
  vseg::Volume<float> v(n, n, n, 0.0f);
  Rng r{seed};
  for (auto& x : v.data) x = float(r.uniform() - 0.5);
  return v;
}

// Closed and consistently oriented: every directed edge as often as its reverse (with
// `manifold`, exactly once each way).
bool closed_oriented(const vseg::TriMesh& m, bool manifold = false) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> count;
  for (std::size_t f = 0; f < m.num_faces(); ++f)
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = m.tri[3 * f + std::size_t(e)], b = m.tri[3 * f + std::size_t((e + 1) % 3)];
      if (a == b) return false;
      ++count[{a, b}];
    }
  for (const auto& [e, n] : count) {
    const auto r = count.find({e.second, e.first});
    if (r == count.end() || r->second != n || (manifold && n != 1)) return false;
  }
  return true;
}

double enclosed_volume(const vseg::TriMesh& m) {
  double v = 0;
  for (std::size_t f = 0; f < m.num_faces(); ++f) {
    const vseg::Vec3 a = m.points[m.tri[3 * f]], b = m.points[m.tri[3 * f + 1]], c = m.points[m.tri[3 * f + 2]];
    v += dot(a, cross(b, c)) / 6;
  }
  return v;
}

std::vector<std::array<double, 3>> sorted_points(const vseg::TriMesh& m) {
  std::vector<std::array<double, 3>> p(m.num_points());
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = {m.points.x[i], m.points.y[i], m.points.z[i]};
  std::sort(p.begin(), p.end());
  return p;
}

// Every point of a is a point of b (b may have more).
bool points_within(const vseg::TriMesh& a, const vseg::TriMesh& b) {
  const auto p = sorted_points(a), q = sorted_points(b);
  for (const auto& x : p) {
    auto it = std::lower_bound(q.begin(), q.end(), std::array<double, 3>{x[0] - 1e-9, -1e300, -1e300});
    bool found = false;
    for (; it != q.end() && (*it)[0] <= x[0] + 1e-9 && !found; ++it)
      found = std::fabs((*it)[1] - x[1]) <= 1e-9 && std::fabs((*it)[2] - x[2]) <= 1e-9;
    if (!found) return false;
  }
  return true;
}

bool same_points(const vseg::TriMesh& a, const vseg::TriMesh& b) {
  const auto p = sorted_points(a), q = sorted_points(b);
  if (p.size() != q.size()) return false;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int c = 0; c < 3; ++c)
      if (std::fabs(p[i][std::size_t(c)] - q[i][std::size_t(c)]) > 1e-9) return false;
  return true;
}

}  // namespace

TEST_CASE("step1: the case table: the crossed edges of each case, oriented outwards, fixed counts") {
  const lab06::CaseTable t = lab06::build_case_table();
  CHECK(t.triangles[0].empty());
  CHECK(t.triangles[255].empty());
  for (int cs = 0; cs < 256; ++cs) {
    bool crossed[12], used[12] = {};
    for (int e = 0; e < 12; ++e) crossed[e] = ((cs >> lab06::kEdgeCorners[e][0]) & 1) != ((cs >> lab06::kEdgeCorners[e][1]) & 1);
    for (const auto& tri : t.triangles[std::size_t(cs)]) {
      double n[3], mid[3][3], out = 0;
      for (int v = 0; v < 3; ++v) {
        const int e = tri[std::size_t(v)];
        REQUIRE(e < 12);
        REQUIRE(crossed[e]);
        used[e] = true;
        for (int a = 0; a < 3; ++a)
          mid[v][a] = 0.5 * (((lab06::kEdgeCorners[e][0] >> a) & 1) + ((lab06::kEdgeCorners[e][1] >> a) & 1));
      }
      const double u[3] = {mid[1][0] - mid[0][0], mid[1][1] - mid[0][1], mid[1][2] - mid[0][2]};
      const double w[3] = {mid[2][0] - mid[0][0], mid[2][1] - mid[0][1], mid[2][2] - mid[0][2]};
      n[0] = u[1] * w[2] - u[2] * w[1], n[1] = u[2] * w[0] - u[0] * w[2], n[2] = u[0] * w[1] - u[1] * w[0];
      // the normal points from the inside corner of each of its edges to the outside one
      for (int v = 0; v < 3; ++v) {
        const int e = tri[std::size_t(v)];
        int cin = lab06::kEdgeCorners[e][0], cout = lab06::kEdgeCorners[e][1];
        if (!((cs >> cin) & 1)) std::swap(cin, cout);
        for (int a = 0; a < 3; ++a) out += n[a] * (((cout >> a) & 1) - ((cin >> a) & 1));
      }
      REQUIRE(out >= 0);  // 0: a fan triangle containing the edge directions
    }
    for (int e = 0; e < 12; ++e) REQUIRE(used[e] == crossed[e]);
  }
  CHECK(t.triangles[1].size() == 1);     // one corner
  CHECK(t.triangles[3].size() == 2);     // an edge: a quad
  CHECK(t.triangles[9].size() == 2);     // two corners diagonal on a face: separated
  CHECK(t.triangles[0x81].size() == 2);  // opposite corners of the cube
  CHECK(t.triangles[0x0f].size() == 2);  // a face: a quad
  CHECK(t.triangles[0xfe].size() == 1);  // all but one corner
  std::size_t total = 0;
  for (const auto& l : t.triangles) total += l.size();
  MESSAGE("triangles in the table: " << total);
}

TEST_CASE("step2: marching cubes with the table: the engine's vertices and faces, closed, the right volume") {
  const lab06::CaseTable t = lab06::build_case_table();
  struct Case {
    vseg::Vec3 sp, c, r;
  };
  for (const Case& cs : {Case{{1, 1, 1}, {20, 17, 15}, {11, 11, 11}}, Case{{0.7, 1.3, 0.9}, {14, 23, 14}, {9.5, 14, 8}},
                         Case{{1, 1, 1}, {19.5, 17.3, 15.1}, {5.1, 4.2, 6.7}}}) {
    const auto v = ball(40, 36, 32, cs.sp, cs.c, cs.r);
    vseg::MarchingCubesStats st;
    const vseg::TriMesh ref = vseg::marching_cubes(v, 0.0f, &st);
    REQUIRE(st.ambiguous_faces == 0);  // smooth: the two rules agree
    const vseg::TriMesh m = lab06::marching_cubes_table(v, 0.0f, t);
    CHECK(m.num_points() == ref.num_points());
    CHECK(m.num_faces() == ref.num_faces());
    CHECK(same_points(m, ref));
    CHECK(closed_oriented(m, true));
    const double vol = enclosed_volume(m), vol_ref = enclosed_volume(ref);
    const double exact = 4.0 / 3.0 * M_PI * cs.r.x * cs.r.y * cs.r.z;
    CHECK(vol > 0);
    CHECK(std::fabs(vol - vol_ref) <= 2e-3 * vol_ref);
    CHECK(std::fabs(vol - exact) <= 0.03 * exact);
  }
  // noise: ambiguous faces everywhere. The engine's decider differs from the table's rule and
  // adds a centre vertex to some loops, so: your vertices are among the engine's (one per
  // crossed grid edge), and the surface is closed (fans may share a diagonal across a face)
  for (std::uint64_t seed : {1, 2}) {
    const auto v = noise(14, seed);
    vseg::MarchingCubesStats st;
    const vseg::TriMesh ref = vseg::marching_cubes_closed(v, 0.0f, &st);
    const vseg::TriMesh m = lab06::marching_cubes_table_closed(v, 0.0f, t);
    MESSAGE("noise " << seed << ": " << st.ambiguous_faces << " ambiguous faces, faces " << m.num_faces()
            << " (engine " << ref.num_faces() << ")");
    CHECK(st.ambiguous_faces > 0);
    CHECK(points_within(m, ref));
    CHECK(closed_oriented(m));
    CHECK(enclosed_volume(m) > 0);
  }
}

TEST_CASE("step3: closing at the border: objects cut by the volume's border give closed surfaces") {
  const lab06::CaseTable t = lab06::build_case_table();
  // a ball centred near a corner: cut by three faces of the volume
  const auto v = ball(30, 28, 26, {1, 1, 1}, {3, 4, 20}, {9, 9, 9});
  const vseg::TriMesh open = lab06::marching_cubes_table(v, 0.0f, t);
  CHECK(!closed_oriented(open));
  const vseg::TriMesh m = lab06::marching_cubes_table_closed(v, 0.0f, t);
  const vseg::TriMesh ref = vseg::marching_cubes_closed(v, 0.0f);
  CHECK(closed_oriented(m, true));
  CHECK(same_points(m, ref));
  CHECK(m.num_faces() == ref.num_faces());
  CHECK(std::fabs(enclosed_volume(m) - enclosed_volume(ref)) <= 2e-3 * enclosed_volume(ref));
  // the cap lies on the border voxels' centres (within the 1e-3 voxel clamp)
  double min_z = 1e300;
  for (std::size_t i = 0; i < m.num_points(); ++i) min_z = std::min(min_z, m.points.y[i]);
  CHECK(min_z >= v.origin.y - 1e-3);
  CHECK(min_z <= v.origin.y + 1e-3 + 1e-9);
  // a volume entirely inside: one closed box-like surface
  vseg::Volume<float> full(5, 4, 3, 1.0f);
  const vseg::TriMesh box = lab06::marching_cubes_table_closed(full, 0.0f, t);
  CHECK(closed_oriented(box));
  CHECK(box.num_points() == vseg::marching_cubes_closed(full, 0.0f).num_points());
}
