// Tests of the read-only cavity preview (Triangulation::preview_insertion) that the
// adaptation loop's alpha_min guard will rely on (thesis §5.2), against a brute-force twin.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "delaunay/predicates.hpp"
#include "delaunay/triangulation.hpp"

using namespace vseg;

namespace {

using Face = std::array<VertexId, 3>;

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
  }
}
