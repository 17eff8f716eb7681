// Lab 10 tests: the student's adaptation kernels against the engine's (vseg::control_length,
// vseg::split_edge, vseg::split_mesh_edges, vseg::odt_targets) and a per-vertex twin of
// eq. 4.4 (incident tets, circumcentres by Cramer's rule); the slice against the box's area.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include "delaunay/triangulation.hpp"
#include "common/lab.hpp"
#include "lab.hpp"
#include "mesh/edge_split.hpp"
#include "mesh/sizing_sampler.hpp"
#include "mesh/variational.hpp"
#include "spatial/kdtree.hpp"

namespace {

using Rng = lab::Rng;

constexpr double L = 39;  // the box [0, 39]^3 mm, voxel centres of a 40^3 grid

// A graded control space: small near the centre plane x = 20, growing with K = 0.3.
vseg::Volume<float> graded_field(double base = 2.5, double K = 0.3) {
  vseg::Volume<float> h(40, 40, 40, 0.0f);
  for (int k = 0; k < 40; ++k)
    for (int j = 0; j < 40; ++j)
      for (int i = 0; i < 40; ++i) h(i, j, k) = float(base + K * std::fabs(i - 20.0) + 0.05 * j);
  return h;
}

vseg::Triangulation initial_mesh(std::size_t interior, std::uint64_t seed) {
  vseg::Points p;
  for (int c = 0; c < 8; ++c) p.push_back({L * (c & 1), L * ((c >> 1) & 1), L * ((c >> 2) & 1)});
  Rng r{seed};
  for (std::size_t i = 0; i < interior; ++i) p.push_back({1 + 37 * r.uniform(), 1 + 37 * r.uniform(), 1 + 37 * r.uniform()});
  return vseg::Triangulation(p);
}

vseg::Vec3 vtx(const vseg::Triangulation& t, vseg::VertexId v) { return {t.point(v)[0], t.point(v)[1], t.point(v)[2]}; }

// circumcentre by Cramer's rule on 2 (p_i - p_0) . c = |p_i|^2 - |p_0|^2
vseg::Vec3 circumcentre(vseg::Vec3 p0, vseg::Vec3 p1, vseg::Vec3 p2, vseg::Vec3 p3) {
  const vseg::Vec3 r[3] = {2.0 * (p1 - p0), 2.0 * (p2 - p0), 2.0 * (p3 - p0)};
  const double b[3] = {norm2(p1) - norm2(p0), norm2(p2) - norm2(p0), norm2(p3) - norm2(p0)};
  auto det = [](vseg::Vec3 a, vseg::Vec3 bb, vseg::Vec3 c) { return dot(a, cross(bb, c)); };
  const vseg::Vec3 cx{r[0].x, r[1].x, r[2].x}, cy{r[0].y, r[1].y, r[2].y}, cz{r[0].z, r[1].z, r[2].z}, cb{b[0], b[1], b[2]};
  const double D = det(cx, cy, cz);
  return {det(cb, cy, cz) / D, det(cx, cb, cz) / D, det(cx, cy, cb) / D};
}

std::vector<std::array<double, 3>> sorted_vertices(const vseg::Triangulation& t) {
  std::vector<std::array<double, 3>> v;
  for (std::size_t i = 0; i < t.num_vertices(); ++i)
    if (t.is_inserted(vseg::VertexId(i))) v.push_back({t.point(vseg::VertexId(i))[0], t.point(vseg::VertexId(i))[1], t.point(vseg::VertexId(i))[2]});
  std::sort(v.begin(), v.end());
  return v;
}

// The engine's round, assembled from its kernels.
void engine_round(vseg::Triangulation& tri, const vseg::SizingSampler& h) {
  const vseg::SplitPoints sp = vseg::split_mesh_edges(tri.xyz.data(), tri.edges(), h, nullptr, {}, 1);
  std::vector<vseg::VertexId> ids;
  const vseg::KdTree tree(vseg::inserted_points(tri, ids));
  const auto kept = vseg::filter_new_points(sp.points, tree, h, {}, 1);
  vseg::Points add;
  for (auto i : kept) add.push_back(sp.points[i]);
  if (add.size() > 0) tri.insert_points(add);
  auto target = vseg::odt_targets(tri, h, 1);
  for (double& c : target) c = std::clamp(c, 0.0, L);  // the box of the grid (identity direction, 1 mm)
  std::vector<vseg::VertexId> all;
  std::vector<double> xyz;
  for (std::size_t v = 0; v < tri.num_vertices(); ++v)
    if (tri.is_inserted(vseg::VertexId(v))) {
      all.push_back(vseg::VertexId(v));
      xyz.insert(xyz.end(), {target[3 * v], target[3 * v + 1], target[3 * v + 2]});
    }
  tri.relocate(all, xyz, vseg::RelocateMethod::Rebuild);
}

// share of finite edges with control length in [0.5, 2]
double share_near_unit(const vseg::Triangulation& t, const vseg::SizingSampler& h) {
  const auto e = t.edges();
  std::size_t good = 0;
  for (const auto& [a, b] : e) {
    const double l = vseg::control_length(h, vtx(t, a), vtx(t, b));
    good += l >= 0.5 && l <= 2;
  }
  return double(good) / double(e.size());
}

}  // namespace

TEST_CASE("step1: eq. 4.1, the control length, equals the engine's") {
  const auto hv = graded_field();
  const vseg::SizingSampler h(hv);
  Rng r{1};
  for (int i = 0; i < 2000; ++i) {
    const vseg::Vec3 a{40 * r.uniform() - 1, 40 * r.uniform() - 1, 40 * r.uniform() - 1};
    const vseg::Vec3 b{40 * r.uniform() - 1, 40 * r.uniform() - 1, 40 * r.uniform() - 1};
    REQUIRE(lab10::control_length(h, a, b) == vseg::control_length(h, a, b));
  }
  const vseg::Volume<float> flat(10, 10, 10, 4.0f);
  const vseg::SizingSampler hf(flat);
  CHECK(lab10::control_length(hf, {0, 0, 0}, {3, 4, 0}) == doctest::Approx(1.25));
}

TEST_CASE("step2: eq. 4.2-4.3, points along an edge, equal the engine's split_edge") {
  const auto hv = graded_field();
  const vseg::SizingSampler h(hv);
  const vseg::Triangulation tri = initial_mesh(40, 2);
  std::size_t total = 0;
  for (double T : {0.1, 0.3})
    for (double tail : {0.5, 0.0})
      for (const auto& [a, b] : tri.edges()) {
        const auto mine = lab10::split_edge(h, vtx(tri, a), vtx(tri, b), T, tail, 20);
        vseg::SplitParams sp;
        sp.T = T, sp.min_tail = tail;
        const auto ref = vseg::split_edge(h, vtx(tri, a), vtx(tri, b), sp);
        REQUIRE(mine.size() == ref.size());
        for (std::size_t i = 0; i < ref.size(); ++i) REQUIRE(norm(mine[i] - ref[i]) <= 1e-12);
        total += mine.size();
      }
  CHECK(total > 100);
  // a uniform field: round(l_H) - 1 points, evenly spaced to the precision T
  const vseg::Volume<float> flat(40, 40, 40, 2.0f);
  const vseg::SizingSampler hf(flat);
  const auto pts = lab10::split_edge(hf, {0, 0, 0}, {20.2, 0, 0}, 0.01, 0.5, 20);  // l_H = 10.1
  CHECK(pts.size() == 9);
  for (std::size_t i = 0; i < pts.size(); ++i) CHECK(std::fabs(pts[i].x - 2.0 * double(i + 1)) <= 2 * 0.01 * 2.0);
  CHECK(lab10::split_edge(hf, {0, 0, 0}, {1.9, 0, 0}).empty());  // l_H < 1: nothing
}

TEST_CASE("step3: eq. 4.4 targets equal the engine's odt_targets and a per-vertex twin; hull vertices stay") {
  const auto hv = graded_field();
  const vseg::SizingSampler h(hv);
  const vseg::Triangulation tri = initial_mesh(300, 3);
  const auto mine = lab10::odt_targets(tri, h);
  const auto ref = vseg::odt_targets(tri, h, 1);
  REQUIRE(mine.size() == ref.size());
  for (std::size_t q = 0; q < ref.size(); ++q) REQUIRE(std::fabs(mine[q] - ref[q]) <= 1e-9 * L);
  const auto hull = vseg::hull_vertices(tri);
  std::size_t interior = 0;
  for (std::size_t v = 0; v < tri.num_vertices(); ++v) {
    const vseg::Vec3 t{mine[3 * v], mine[3 * v + 1], mine[3 * v + 2]};
    if (hull[v]) {
      REQUIRE(t == vtx(tri, vseg::VertexId(v)));
      continue;
    }
    ++interior;
    // twin: the 1-ring sum of eq. 4.4 vertex by vertex
    double sw = 0;
    vseg::Vec3 swc{0, 0, 0};
    for (vseg::TetId k : tri.incident_tets(vseg::VertexId(v))) {
      if (tri.is_ghost(k)) continue;
      const vseg::Vec3 p0 = vtx(tri, tri.tet_v[4 * k]), p1 = vtx(tri, tri.tet_v[4 * k + 1]), p2 = vtx(tri, tri.tet_v[4 * k + 2]),
                       p3 = vtx(tri, tri.tet_v[4 * k + 3]);
      const double vol = dot(p1 - p0, cross(p2 - p0, p3 - p0)) / 6;
      const double hg = h(0.25 * (p0 + p1 + p2 + p3));
      const double w = vol / (hg * hg * hg);
      sw += w;
      swc = swc + w * circumcentre(p0, p1, p2, p3);
    }
    REQUIRE(norm(t - swc / sw) <= 1e-7 * L);
  }
  CHECK(interior == 300);
}

TEST_CASE("step4: one adaptation round: the engine's kernels' vertices, edges nearer unit control length") {
  const auto hv = graded_field();
  const vseg::SizingSampler h(hv);
  vseg::Triangulation mine = initial_mesh(30, 4), ref = initial_mesh(30, 4);
  const double share0 = share_near_unit(mine, h);
  for (int round = 0; round < 2; ++round) {
    const std::size_t before = mine.num_inserted();
    const std::size_t added = lab10::adaptation_round(mine, h);
    engine_round(ref, h);
    CHECK(mine.num_inserted() == before + added);
    REQUIRE(mine.num_inserted() == ref.num_inserted());
    const auto a = sorted_vertices(mine), b = sorted_vertices(ref);
    for (std::size_t i = 0; i < a.size(); ++i)
      for (int c = 0; c < 3; ++c) REQUIRE(std::fabs(a[i][std::size_t(c)] - b[i][std::size_t(c)]) <= 1e-7);
  }
  const double share2 = share_near_unit(mine, h);
  MESSAGE("edges with control length in [0.5, 2]: " << 100 * share0 << "% -> " << 100 * share2 << "% after two rounds ("
          << mine.num_inserted() << " vertices)");
  CHECK(share2 > share0 + 0.2);
}

TEST_CASE("step5: the slice z = z0: convex polygons on the plane covering the box's section; an SVG") {
  const auto hv = graded_field();
  const vseg::SizingSampler h(hv);
  vseg::Triangulation tri = initial_mesh(200, 5);
  lab10::adaptation_round(tri, h);
  for (double z0 : {0.37 * L, 0.81 * L}) {
    const auto polys = lab10::slice_polygons(tri, z0);
    double area = 0;
    for (const auto& p : polys) {
      REQUIRE(p.size() >= 3);
      REQUIRE(p.size() <= 4);
      double a = 0;
      for (std::size_t i = 0; i < p.size(); ++i) {
        REQUIRE(p[i].z == z0);
        const auto& u = p[i];
        const auto& v = p[(i + 1) % p.size()];
        a += 0.5 * (u.x * v.y - v.x * u.y);
      }
      REQUIRE(a > 0);  // counter-clockwise seen from +z
      area += a;
    }
    CHECK(area == doctest::Approx(L * L).epsilon(1e-9));
  }
  std::vector<vseg::TetId> cut;
  const auto polys = lab10::slice_polygons(tri, 0.5 * L + 0.123, &cut);
  REQUIRE(cut.size() == polys.size());
  for (vseg::TetId t : cut) REQUIRE((tri.is_live(t) && !tri.is_ghost(t)));
  const std::string path = "lab10_test_slice.svg";
  lab10::write_slice_svg(path, polys, std::vector<double>(polys.size(), 1.0));
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string svg = ss.str();
  std::size_t count = 0;
  for (std::size_t at = svg.find("<polygon"); at != std::string::npos; at = svg.find("<polygon", at + 1)) ++count;
  CHECK(count == polys.size());
  CHECK(svg.find("<svg") == 0);
  std::remove(path.c_str());
  CHECK_THROWS(lab10::write_slice_svg("/nonexistent-dir/x.svg", polys, std::vector<double>(polys.size(), 1.0)));
}
