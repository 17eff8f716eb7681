// Tests of the adaptation loop's growth to a vertex count and of the alpha_min guard
// (src/mesh/adapt, thesis §5.2), and of the read-only cavity preview they rely on
// (Triangulation::preview_insertion) against a brute-force twin.
#include <doctest/doctest.h>

#include "mesh_scene.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <set>

#include "core/report.hpp"
#include "delaunay/predicates.hpp"
#include "delaunay/quality.hpp"
#include "delaunay/validate.hpp"
#include "mesh/adapt.hpp"
#include "mesh/variational.hpp"
#include "volume/canny3d.hpp"
#include "volume/phantom_solids.hpp"
#include "volume/sizing.hpp"
#include "volume/susan3d.hpp"

using namespace vseg;

namespace {

using Face = std::array<VertexId, 3>;

using test::Scene;
using test::solid_scene;

MeshParams small_params() {
  MeshParams p;
  p.L_min = 1.0;
  p.T_avg = 6.0;
  p.iterations = 3;
  return p;
}

// A face rotated (even permutation) to put its smallest id first.
Face canonical(Face f) {
  std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
  return f;
}

bool has_ghost(const Face& f) { return f[0] == GHOST || f[1] == GHOST || f[2] == GHOST; }

// The brute-force twin of preview_insertion: every live tet tested (the conflict rule of
// triangulation.hpp with exact insphere and simulation of simplicity, p's id after all),
// the ghost tets' on-plane case settled by the finite tet found by its vertex set; the
// boundary = the faces of the cavity tets that only one cavity tet has; finite faces
// oriented so that (a, b, c, p) is positive.
struct Twin {
  std::vector<TetId> tets;
  std::vector<Face> finite;              // canonical, sorted
  std::vector<std::array<VertexId, 3>> ghost;  // sorted vertex sets, sorted
};

Twin brute_force_cavity(const Triangulation& tri, const double* p) {
  auto finite_conflict = [&](const VertexId* v) {
    return insphere_sos(tri.point(v[0]), tri.point(v[1]), tri.point(v[2]), tri.point(v[3]), p, tri.input_id[v[0]],
                        tri.input_id[v[1]], tri.input_id[v[2]], tri.input_id[v[3]], ~std::uint32_t(0)) > 0;
  };
  auto finite_with = [&](std::array<VertexId, 3> abc) -> TetId {
    std::sort(abc.begin(), abc.end());
    for (TetId t = 0; t < tri.num_slots(); ++t) {
      if (!tri.is_live(t) || tri.is_ghost(t)) continue;
      std::array<VertexId, 4> v;
      for (int k = 0; k < 4; ++k) v[std::size_t(k)] = tri.tet_v[4 * t + std::size_t(k)];
      int found = 0;
      for (VertexId x : abc) found += std::find(v.begin(), v.end(), x) != v.end();
      if (found == 3) return t;
    }
    return NO_TET;
  };
  Twin w;
  for (TetId t = 0; t < tri.num_slots(); ++t) {
    if (!tri.is_live(t)) continue;
    const VertexId* v = &tri.tet_v[4 * std::size_t(t)];
    bool in;
    if (v[3] == GHOST) {
      const int o = orient3d_exact(tri.point(v[0]), tri.point(v[1]), tri.point(v[2]), p);
      if (o != 0) in = o > 0;
      else {
        const TetId behind = finite_with({v[0], v[1], v[2]});
        REQUIRE(behind != NO_TET);
        in = finite_conflict(&tri.tet_v[4 * std::size_t(behind)]);
      }
    } else {
      in = finite_conflict(v);
    }
    if (in) w.tets.push_back(t);
  }
  std::vector<std::array<VertexId, 3>> all;  // every cavity face as a sorted vertex set
  for (TetId t : w.tets)
    for (int f = 0; f < 4; ++f) {
      std::array<VertexId, 3> s;
      for (int k = 0, m = 0; k < 4; ++k)
        if (k != f) s[std::size_t(m++)] = tri.tet_v[4 * std::size_t(t) + std::size_t(k)];
      std::sort(s.begin(), s.end());
      all.push_back(s);
    }
  for (const auto& s : all) {
    if (std::count(all.begin(), all.end(), s) != 1) continue;
    if (has_ghost(s)) {
      w.ghost.push_back(s);
      continue;
    }
    const int o = orient3d_exact(tri.point(s[0]), tri.point(s[1]), tri.point(s[2]), p);
    REQUIRE(o != 0);  // a Bowyer-Watson cavity is star-shaped from p, strictly
    w.finite.push_back(canonical(o > 0 ? s : Face{s[1], s[0], s[2]}));
  }
  std::sort(w.finite.begin(), w.finite.end());
  std::sort(w.ghost.begin(), w.ghost.end());
  return w;
}

// The finite tets around vertex v of tri as faces opposite v, oriented like the preview's.
std::vector<Face> faces_around(const Triangulation& tri, VertexId v) {
  static constexpr std::uint8_t kFace[4][3] = {{1, 3, 2}, {0, 2, 3}, {0, 3, 1}, {0, 1, 2}};
  std::vector<Face> out;
  for (TetId t : tri.incident_tets(v)) {
    if (tri.is_ghost(t)) continue;
    const VertexId* tv = &tri.tet_v[4 * std::size_t(t)];
    const int k = int(std::find(tv, tv + 4, v) - tv);
    out.push_back(canonical({tv[kFace[k][0]], tv[kFace[k][1]], tv[kFace[k][2]]}));
  }
  std::sort(out.begin(), out.end());
  return out;
}

double min_dihedral(const Triangulation& tri, const Face& f, const double* p) {
  auto v = [&](const double* q) { return Vec3{q[0], q[1], q[2]}; };
  const auto d = tet_dihedral_angles(v(tri.point(f[0])), v(tri.point(f[1])), v(tri.point(f[2])), v(p));
  return *std::min_element(d.begin(), d.end());
}

}  // namespace

TEST_CASE("preview_insertion equals its brute-force twin and the real insertion, on random and lattice points") {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(0, 8);
  std::uniform_int_distribution<int> lattice(0, 8);
  for (int round = 0; round < 2; ++round) {
    CAPTURE(round);
    // Round 0: uniform points; round 1: lattice points and lattice queries (cospherical and
    // coplanar configurations, settled by the perturbation), some on the hull.
    Points pts;
    for (int i = 0; i < 150; ++i)
      pts.push_back(round == 0 ? Vec3{u(rng), u(rng), u(rng)}
                               : Vec3{double(lattice(rng)), double(lattice(rng)), double(lattice(rng))});
    Triangulation tri;
    tri.insert_points(pts);
    CavityPreview pv;
    std::size_t with_ghost_faces = 0, duplicates = 0;
    for (int q = 0; q < 60; ++q) {
      CAPTURE(q);
      const Vec3 c = round == 0 ? Vec3{u(rng) * 1.1 - 0.4, u(rng), u(rng)}  // some outside the hull
                                : Vec3{0.5 * lattice(rng), 0.5 * lattice(rng), 0.5 * lattice(rng)};
      const double p[3] = {c.x, c.y, c.z};
      const bool inserted = tri.preview_insertion(p, pv);
      // The same answer from another start tet.
      CavityPreview other;
      const TetId hint = TetId(rng() % tri.num_slots());
      CHECK(tri.preview_insertion(p, other, tri.is_live(hint) ? hint : NO_TET) == inserted);
      CHECK(other.faces == pv.faces);
      CHECK(other.tets == pv.tets);
      if (!inserted) {  // p is a vertex: the twin would find no strict conflict cavity to compare
        ++duplicates;
        const double* e = tri.point(pv.existing);
        CHECK((e[0] == p[0] && e[1] == p[1] && e[2] == p[2]));
        continue;
      }
      const Twin w = brute_force_cavity(tri, p);
      CHECK(pv.tets == w.tets);
      std::vector<Face> finite;
      std::vector<std::array<VertexId, 3>> ghost;
      for (const Face& f : pv.faces) {
        CHECK(f == canonical(f));
        if (!has_ghost(f)) {
          finite.push_back(f);
          continue;
        }
        std::array<VertexId, 3> s = f;
        std::sort(s.begin(), s.end());
        ghost.push_back(s);
      }
      std::sort(ghost.begin(), ghost.end());
      with_ghost_faces += !ghost.empty();
      CHECK(finite == w.finite);
      CHECK(ghost == w.ghost);
      // And the triangulation with p inserted has exactly those tets around p.
      Triangulation after = tri;
      Points one;
      one.push_back(c);
      after.insert_points(one);
      const VertexId v = VertexId(after.num_vertices() - 1);
      REQUIRE(after.is_inserted(v));
      CHECK(faces_around(after, v) == finite);
    }
    CHECK(with_ghost_faces > 0);          // points outside (round 0) or on (round 1) the hull
    if (round == 1) CHECK(duplicates > 0);  // lattice queries on vertices
  }
}

TEST_CASE("alpha_min guard: rejects a point that would make a sliver, keeps a good one") {
  // The cube [0, 10]^3 with its centre; a point just inside the middle of the bottom face
  // is nearly coplanar with the bottom's triangles (flat new tets), one halfway between the
  // centre and that face is not.
  Points pts;
  for (int i = 0; i < 8; ++i) pts.push_back({10.0 * (i & 1), 10.0 * ((i >> 1) & 1), 10.0 * ((i >> 2) & 1)});
  pts.push_back({5, 5, 5});
  Triangulation tri;
  tri.insert_points(pts);
  std::vector<VertexId> ids;
  const KdTree tree(inserted_points(tri, ids));
  Points cand;
  cand.push_back({5, 5, 0.05});  // sliver
  cand.push_back({5, 5, 2.5});   // good
  const std::vector<std::uint32_t> keep = {0, 1};
  const std::vector<std::uint8_t> reject = alpha_min_rejects(tri, tree, ids, cand, keep, 5.0, 2);
  REQUIRE(reject.size() == 2);
  CHECK(reject[0] == 1);
  CHECK(reject[1] == 0);
  // The guard's verdicts are those of the real insertions.
  for (int k = 0; k < 2; ++k) {
    Triangulation after = tri;
    Points one;
    one.push_back(cand[std::size_t(k)]);
    after.insert_points(one);
    const VertexId v = VertexId(after.num_vertices() - 1);
    const double* p = after.point(v);
    double worst = 180;
    for (const Face& f : faces_around(after, v)) worst = std::min(worst, min_dihedral(after, f, p));
    CAPTURE(k);
    CHECK((worst < 5.0) == (reject[std::size_t(k)] == 1));
  }
  // A point equal to a vertex is rejected (it would not be inserted), and alpha_min = 0
  // only rejects those.
  cand.push_back({5, 5, 5});
  const std::vector<std::uint8_t> r0 = alpha_min_rejects(tri, tree, ids, cand, {0, 1, 2}, 1e-9, 1);
  CHECK(r0 == std::vector<std::uint8_t>{0, 0, 1});
}

TEST_CASE("adapt_mesh with alpha_min: valid Delaunay, the guard drops points, the same for 1 and 2 threads") {
  const Scene s = solid_scene(SolidKind::sphere, 32, 1.0, 6.0);
  MeshParams p = small_params();
  p.alpha_min = 20;
  const AdaptResult one = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 1);
  const AdaptResult two = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 2);
  CHECK(one.tri.xyz == two.tri.xyz);
  CHECK(one.tri.tet_v == two.tri.tet_v);
  const ValidationReport v = validate(one.tri);
  CHECK_MESSAGE(v.ok(), v.summary());
  std::size_t rejected = 0;
  for (const AdaptIteration& it : one.iterations) rejected += it.split_rejected_alpha_min + it.refine_rejected_alpha_min;
  CHECK(rejected > 0);
  p.alpha_min = 0;
  const AdaptResult none = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 2);
  for (const AdaptIteration& it : none.iterations) CHECK(it.split_rejected_alpha_min + it.refine_rejected_alpha_min == 0);
  CHECK(none.tri.num_inserted() > one.tri.num_inserted());
}

TEST_CASE("growth: max_vertices above the sizing field's count is reached within 10%, the same for 1 and 2 threads") {
  const Scene s = solid_scene(SolidKind::sphere, 32, 1.0, 6.0);
  MeshParams p = small_params();
  const AdaptResult plain = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 2);
  CHECK(plain.growth.target == 0);
  CHECK(plain.report().find("growth") == nullptr);
  p.max_vertices = 2 * plain.tri.num_inserted();
  const AdaptResult one = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 1);
  const AdaptResult two = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 2);
  CHECK(one.stop == "max_vertices");
  const double n = double(one.tri.num_inserted());
  CHECK(n >= 0.9 * double(p.max_vertices));
  CHECK(n <= 1.1 * double(p.max_vertices));
  CHECK(one.growth.scale < 1);  // a finer field
  REQUIRE(!one.growth.trials.empty());
  // The first trial runs at a probed scale (the probes start at s = 1), from that probe's
  // candidates: its initial mesh is the one initial_mesh gives for the scaled field.
  REQUIRE(!one.growth.probes.empty());
  CHECK(one.growth.probes.front().scale == 1);
  const double s0 = one.growth.trials.front().scale;
  const auto probe = std::find_if(one.growth.probes.begin(), one.growth.probes.end(),
                                  [&](const GrowthProbe& x) { return x.scale == s0; });
  REQUIRE(probe != one.growth.probes.end());
  CHECK(one.growth.trials.front().initial_vertices ==
        initial_mesh(scaled_sizing(s.cs.h, s0, p.L_min), s.edges, s.corners.corners, p.L_min, 2).tri.num_inserted());
  CHECK(one.report().at("growth").at("probes").size() == one.growth.probes.size());
  CHECK(one.growth.trials.back().vertices == one.tri.num_inserted());
  CHECK(one.tri.xyz == two.tri.xyz);
  CHECK(one.tri.tet_v == two.tri.tet_v);
  CHECK(validate(one.tri).ok());
  // The overload from a given initial triangulation (the pipeline's) gives the same mesh.
  const AdaptResult given = adapt_mesh(initial_mesh(s.cs.h, s.edges, s.corners.corners, p.L_min, 2).tri, s.cs.h,
                                       s.edges, s.corners.corners, p, 2);
  CHECK(given.tri.xyz == one.tri.xyz);
  CHECK(given.tri.tet_v == one.tri.tet_v);
}

TEST_CASE("growth: below the initial count the field is coarsened; below the coarsest mesh it says so") {
  const Scene s = solid_scene(SolidKind::sphere, 32, 1.0, 6.0);
  MeshParams p = small_params();
  const InitialMesh initial = initial_mesh(s.cs.h, s.edges, s.corners.corners, p.L_min, 2);
  const std::size_t n0 = initial.tri.num_inserted();
  p.max_vertices = n0 / 3;
  const AdaptResult r = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 2);
  CHECK(r.stop == "max_vertices");
  CHECK(double(r.tri.num_inserted()) >= 0.9 * double(p.max_vertices));
  CHECK(double(r.tri.num_inserted()) <= 1.1 * double(p.max_vertices));
  CHECK(r.growth.scale > 1);
  CHECK(r.initial_vertices < n0);  // the initial candidates were thinned by the coarser field
  // 5 vertices: fewer than the 8 box corners every mesh keeps.
  p.max_vertices = 5;
  const AdaptResult tiny = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 2);
  CHECK(tiny.stop == "coarsest_field");
  CHECK(tiny.tri.num_inserted() >= 8);
  CHECK(tiny.tri.num_inserted() < r.tri.num_inserted());
  CHECK(validate(tiny.tri).ok());
}

TEST_CASE("growth: a target beyond what L_min allows stops at the finest field, with l_min_bound") {
  const Scene s = solid_scene(SolidKind::box, 20, 1.0, 6.0);
  MeshParams p = small_params();
  p.L_min = 2.0;
  p.max_vertices = 20 * 20 * 20;  // a vertex per voxel: impossible with edges >= 2 mm
  const AdaptResult r = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 2);
  CHECK(r.stop == "l_min_bound");
  CHECK(double(r.tri.num_inserted()) < 0.9 * double(p.max_vertices));
  REQUIRE(!r.growth.trials.empty());
  CHECK(r.growth.trials.back().vertices == r.tri.num_inserted());
  CHECK(r.growth.scale == doctest::Approx(2.0 / double(*std::max_element(s.cs.h.data.begin(), s.cs.h.data.end()))));
  CHECK(r.report().at("growth").at("target").as_number() == 8000);
}
