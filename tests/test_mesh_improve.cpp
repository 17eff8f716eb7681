// Tests of the sliver removal (src/mesh/improve, mutable_tets, move_constraints): the min
// dihedral kernel against delaunay/quality's dihedral angles, edge rings against their
// definition (closed and open), the ring dynamic programme against an enumeration of every triangulation, the
// 2-3 and 3-2 flips on hand cases, the constraints' projections, and improve_mesh on
// Delaunay meshes of random points in a box: still a conforming tessellation of the box
// (exact orientations, volumes, hull faces on the box), box vertices on their faces, vertices
// inserted on hull edges exactly on the box, the worst tet never worse and the number of tets
// below 30 degrees lower.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <utility>
#include <set>
#include <vector>

#include <omp.h>

#include "delaunay/predicates.hpp"
#include "delaunay/quality.hpp"
#include "delaunay/triangulation.hpp"
#include "mesh/improve.hpp"
#include "mesh/move_constraints.hpp"
#include "mesh/mutable_tets.hpp"
#include "mesh/region_surface.hpp"
#include "mesh/tet_adjacency.hpp"
#include "surface/surface_distance.hpp"

using namespace vseg;

namespace {

TetMesh random_box_mesh(std::size_t n, std::uint64_t seed, double side = 10) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, side);
  Points p;
  for (int c = 0; c < 8; ++c) p.push_back({side * (c & 1), side * ((c >> 1) & 1), side * ((c >> 2) & 1)});
  // a few points on each box face, so that box constraints of every kind occur
  for (int f = 0; f < 6; ++f)
    for (int i = 0; i < 6; ++i) {
      Vec3 q{u(rng), u(rng), u(rng)};
      q[f / 2] = (f & 1) ? side : 0;
      p.push_back(q);
    }
  for (int e = 0; e < 3; ++e) {
    Vec3 q{0, 0, 0};
    q[e] = u(rng);
    p.push_back(q);
  }
  for (std::size_t i = 0; i < n; ++i) p.push_back({u(rng), u(rng), u(rng)});
  Triangulation tri;
  tri.insert_points(p);
  return tri.to_tet_mesh();
}

Grid box_grid(double side) {
  Grid g;
  g.dims = {11, 11, 11};
  g.spacing = {side / 10, side / 10, side / 10};
  return g;
}

double min_of(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }
std::size_t below(const std::vector<double>& v, double t) {
  return std::size_t(std::count_if(v.begin(), v.end(), [&](double x) { return x < t; }));
}

// Every tet positive (exact), the faces conforming (tet_adjacency checks), every hull face on
// the box, volumes summing to the box's.
// The sum of the signed tet volumes.
double mesh_volume(const TetMesh& m) {
  double volume = 0;
  for (std::size_t t = 0; t < m.num_tets(); ++t)
    volume += tet_signed_volume(m.points[m.tet[4 * t]], m.points[m.tet[4 * t + 1]], m.points[m.tet[4 * t + 2]],
                                m.points[m.tet[4 * t + 3]]);
  return volume;
}

void check_box_tessellation(const TetMesh& m, double side) {
  for (std::size_t t = 0; t < m.num_tets(); ++t) {
    const double* p[4];
    double xyz[4][3];
    for (int k = 0; k < 4; ++k) {
      const Vec3 q = m.points[m.tet[4 * t + std::size_t(k)]];
      xyz[k][0] = q.x, xyz[k][1] = q.y, xyz[k][2] = q.z;
      p[k] = xyz[k];
    }
    REQUIRE(orient3d(p[0], p[1], p[2], p[3]) > 0);
  }
  CHECK(mesh_volume(m) == doctest::Approx(side * side * side).epsilon(1e-12));
  const TetAdjacency adj = tet_adjacency(m);
  for (std::size_t t = 0; t < m.num_tets(); ++t)
    for (int f = 0; f < 4; ++f) {
      if (adj(t, f) >= 0) continue;
      // the hull face lies in one box plane: some coordinate equal at its three corners, 0 or side
      bool in_plane = false;
      for (int a = 0; a < 3; ++a) {
        bool all = true;
        double c0 = m.points[m.tet[4 * t + std::size_t(kTetFace[f][0])]][a];
        for (int i = 0; i < 3; ++i) all = all && m.points[m.tet[4 * t + std::size_t(kTetFace[f][i])]][a] == c0;
        in_plane = in_plane || (all && (c0 == 0 || c0 == side));
      }
      REQUIRE(in_plane);
    }
}

// m.region[t] = label(centroid of tet t).
void label_by_centroid(TetMesh& m, const std::function<int(Vec3)>& label) {
  m.region.resize(m.num_tets());
  for (std::size_t t = 0; t < m.num_tets(); ++t) {
    Vec3 c{};
    for (int k = 0; k < 4; ++k) c += m.points[m.tet[4 * t + std::size_t(k)]];
    m.region[t] = label(c / 4.0);
  }
}

}  // namespace

TEST_CASE("tet_min_dihedral_deg: the regular tet, random tets against tet_dihedral_angles, inverted and flat tets") {
  const double s = std::sqrt(2.0);
  const double a[3] = {1, 1, 1}, b[3] = {1, -1, -1}, c[3] = {-1, 1, -1}, d[3] = {-1, -1, 1};
  const double q = orient3d(a, b, c, d) > 0 ? tet_min_dihedral_deg(a, b, c, d) : tet_min_dihedral_deg(a, c, b, d);
  CHECK(q == doctest::Approx(std::acos(1.0 / 3) * 180 / M_PI).epsilon(1e-12));
  (void)s;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 2000; ++i) {
    double p[4][3];
    for (auto& r : p)
      for (double& x : r) x = u(rng);
    if (orient3d(p[0], p[1], p[2], p[3]) < 0) std::swap(p[0], p[1]);
    const auto ang = tet_dihedral_angles({p[0][0], p[0][1], p[0][2]}, {p[1][0], p[1][1], p[1][2]},
                                         {p[2][0], p[2][1], p[2][2]}, {p[3][0], p[3][1], p[3][2]});
    CHECK(tet_min_dihedral_deg(p[0], p[1], p[2], p[3]) ==
          doctest::Approx(*std::min_element(ang.begin(), ang.end())).epsilon(1e-7));
    CHECK(tet_min_dihedral_deg(p[1], p[0], p[2], p[3]) == -1);  // inverted
  }
  const double f0[3] = {0, 0, 0}, f1[3] = {1, 0, 0}, f2[3] = {0, 1, 0}, f3[3] = {1, 1, 0};
  CHECK(tet_min_dihedral_deg(f0, f1, f2, f3) == -1);  // flat
}

TEST_CASE("MutableTets: every edge ring chains its tets positively, and add/remove keep the incidence") {
  const TetMesh mesh = random_box_mesh(300, 3);
  MutableTets m(mesh);
  CHECK(m.num_tets() == mesh.num_tets());
  std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
  for (std::size_t t = 0; t < mesh.num_tets(); ++t)
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        std::uint32_t a = mesh.tet[4 * t + std::size_t(i)], b = mesh.tet[4 * t + std::size_t(j)];
        edges.insert({std::min(a, b), std::max(a, b)});
      }
  std::size_t closed = 0, open = 0;
  std::vector<std::uint32_t> ring, ring_tets;
  for (auto [a, b] : edges) {
    std::size_t around = 0;
    for (std::uint32_t t : m.tets_of(a))
      for (std::uint32_t v : m.tet(t)) around += v == b;
    bool is_closed = false;
    REQUIRE(m.edge_ring(a, b, ring, ring_tets, is_closed));
    CHECK(m.edge_ring(a, b, ring, ring_tets) == is_closed);
    REQUIRE(m.edge_ring(a, b, ring, ring_tets, is_closed));
    (is_closed ? closed : open) += 1;
    REQUIRE(ring_tets.size() == around);
    REQUIRE(ring.size() == around + (is_closed ? 0 : 1));
    for (std::size_t i = 0; i < ring_tets.size(); ++i) {
      const std::uint32_t c = ring[i], d = ring[(i + 1) % ring.size()];
      CHECK(orient3d(m.point(a), m.point(b), m.point(c), m.point(d)) > 0);
      std::set<std::uint32_t> expect{a, b, c, d}, got(m.tet(ring_tets[i]).begin(), m.tet(ring_tets[i]).end());
      CHECK(expect == got);
    }
  }
  CHECK(closed > 1000);
  CHECK(open > 50);  // edges on the box
  // an open ring starts and ends on hull faces: its first and last tets have no neighbour
  // across the faces (a, b, ring.front()) and (a, b, ring.back())
  // remove and re-add a tet: incidence and neighbours as before
  const MutableTets::Tet t0 = m.tet(0);
  const std::uint32_t n0 = m.neighbor(0, 0);
  m.remove_tet(0);
  CHECK(!m.alive(0));
  for (std::uint32_t v : t0)
    for (std::uint32_t t : m.tets_of(v)) CHECK(t != 0);
  CHECK(m.add_tet(t0) == 0);  // the free slot is reused
  CHECK(m.neighbor(0, 0) == n0);
}

TEST_CASE("MutableTets::edge_links + chain_ring: the six rings of a tet from three scans are edge_ring's") {
  const TetMesh mesh = random_box_mesh(300, 5);
  MutableTets m(mesh);
  const int edge[6][2] = {{0, 1}, {0, 2}, {0, 3}, {1, 2}, {1, 3}, {2, 3}};
  std::vector<std::uint32_t> ring, ring_tets, ring2, ring_tets2;
  MutableTets::EdgeLinks links;
  std::size_t open = 0, checked = 0;
  for (std::uint32_t t = 0; t < m.num_slots(); ++t) {
    const MutableTets::Tet& q = m.tet(t);
    for (const auto& e : edge) {
      const int from = e[0], slot = e[1] - e[0] - 1;
      m.edge_links(q[std::size_t(from)], q.data() + from + 1, 3 - from, links);
      bool closed = false, closed2 = false;
      const bool ok = m.edge_ring(q[std::size_t(e[0])], q[std::size_t(e[1])], ring, ring_tets, closed);
      const bool ok2 = m.chain_ring(links, slot, ring2, ring_tets2, closed2);
      REQUIRE(ok == ok2);
      REQUIRE(ok);
      CHECK(closed == closed2);
      CHECK(ring == ring2);  // the same ring, from the same start, in the same order
      CHECK(ring_tets == ring_tets2);
      open += !closed, ++checked;
    }
  }
  CHECK(checked == 6 * m.num_slots());
  CHECK(open > 50);
  // An edge that is not in the mesh: no ring either way.
  std::uint32_t a = m.tet(0)[0], far = 0;
  for (std::uint32_t v = 0; v < m.num_vertices(); ++v) {
    bool shares = false;
    for (std::uint32_t u : m.tets_of(a))
      for (std::uint32_t w : m.tet(u)) shares = shares || w == v;
    if (!shares) far = v;
  }
  const std::uint32_t bs[3] = {far, m.tet(0)[1], far};
  m.edge_links(a, bs, 3, links);
  bool closed = false;
  CHECK_FALSE(m.chain_ring(links, 0, ring, ring_tets, closed));
  CHECK(m.chain_ring(links, 1, ring, ring_tets, closed));
  CHECK_FALSE(m.chain_ring(links, 2, ring, ring_tets, closed));
}

TEST_CASE("best_ring_triangulation: the dynamic programme finds the best of every triangulation") {
  // Slow twin: every triangulation of the polygon i..j, recursively (Catalan many).
  std::function<std::vector<std::vector<std::array<int, 3>>>(int, int)> all = [&](int i, int j) {
    std::vector<std::vector<std::array<int, 3>>> out;
    if (j - i < 2) return std::vector<std::vector<std::array<int, 3>>>{{}};
    for (int k = i + 1; k < j; ++k)
      for (const auto& l : all(i, k))
        for (const auto& r : all(k, j)) {
          auto t = l;
          t.insert(t.end(), r.begin(), r.end());
          t.push_back({i, k, j});
          out.push_back(t);
        }
    return out;
  };
  std::mt19937_64 rng(11);
  for (int n = 3; n <= 8; ++n)
    for (int trial = 0; trial < 20; ++trial) {
      std::uniform_real_distribution<double> u(0, 100);
      double table[8][8][8];
      for (auto& x : table)
        for (auto& y : x)
          for (double& z : y) z = (rng() % 5 == 0) ? -std::numeric_limits<double>::infinity() : u(rng);
      const auto quality = [&](int i, int k, int j) { return table[i][k][j]; };
      double best = -std::numeric_limits<double>::infinity();
      const auto every = all(0, n - 1);
      CHECK(every.size() == std::vector<std::size_t>{1, 2, 5, 14, 42, 132}[std::size_t(n - 3)]);
      for (const auto& tri : every) {
        double w = std::numeric_limits<double>::infinity();
        for (const auto& t : tri) w = std::min(w, quality(t[0], t[1], t[2]));
        best = std::max(best, w);
      }
      const RingTriangulation r = best_ring_triangulation(n, quality);
      CHECK(r.quality == best);
      if (best > -std::numeric_limits<double>::infinity()) {
        REQUIRE(r.triangles.size() == std::size_t(n - 2));
        double w = std::numeric_limits<double>::infinity();
        for (const auto& t : r.triangles) w = std::min(w, quality(t[0], t[1], t[2]));
        CHECK(w == best);
      } else {
        CHECK(r.triangles.empty());
      }
    }
}

TEST_CASE("improve_mesh: the 2-3 and 3-2 flips pick the better of the two tetrahedrisations of a bipyramid") {
  // A triangle 0 1 2 and two apexes 3, 4 at heights +-h over it: two tets on the triangle or
  // three around the apex edge. Starting from the worse one, with every vertex fixed (no
  // smoothing), improve_mesh must end in the better one, with its worst tet.
  for (double h : {0.08, 0.3, 0.8, 2.0, 5.0}) {
    TetMesh m;
    m.points.push_back({0, 0, 0});
    m.points.push_back({1, 0, 0});
    m.points.push_back({0.5, 0.9, 0});
    m.points.push_back({0.5, 0.3, h});
    m.points.push_back({0.5, 0.3, -h});
    const auto oriented = [&](std::array<std::uint32_t, 4> t) {
      double p[4][3];
      for (int k = 0; k < 4; ++k) {
        const Vec3 q = m.points[t[std::size_t(k)]];
        p[k][0] = q.x, p[k][1] = q.y, p[k][2] = q.z;
      }
      if (orient3d(p[0], p[1], p[2], p[3]) < 0) std::swap(t[0], t[1]);
      return t;
    };
    const std::vector<std::array<std::uint32_t, 4>> two{oriented({0, 1, 2, 3}), oriented({0, 1, 2, 4})};
    const std::vector<std::array<std::uint32_t, 4>> three{oriented({3, 4, 0, 1}), oriented({3, 4, 1, 2}),
                                                          oriented({3, 4, 2, 0})};
    const auto worst = [&](const std::vector<std::array<std::uint32_t, 4>>& ts) {
      double w = 1e9;
      for (const auto& t : ts) {
        double p[4][3];
        for (int k = 0; k < 4; ++k) {
          const Vec3 q = m.points[t[std::size_t(k)]];
          p[k][0] = q.x, p[k][1] = q.y, p[k][2] = q.z;
        }
        w = std::min(w, tet_min_dihedral_deg(p[0], p[1], p[2], p[3]));
      }
      return w;
    };
    const double q2 = worst(two), q3 = worst(three);
    REQUIRE(q2 > 0);
    REQUIRE(q3 > 0);
    const auto& start = q2 < q3 ? two : three;
    for (const auto& t : start) m.tet.insert(m.tet.end(), t.begin(), t.end());
    MoveConstraints fixed = free_constraints(5);
    for (auto& b : fixed.box) b = MoveConstraints::kFixed;
    ImproveParams ip;
    ip.target_deg = 90;  // work on every tet
    const ImproveResult r = improve_mesh(m, fixed, ip);
    CAPTURE(h);
    CAPTURE(q2);
    CAPTURE(q3);
    CHECK(m.num_tets() == (q2 < q3 ? 3u : 2u));
    CHECK(min_of(tet_mesh_quality(m).min_dihedral) == doctest::Approx(std::max(q2, q3)).epsilon(1e-12));
    REQUIRE(!r.passes.empty());
    CHECK(r.passes[0].flips23 + r.passes[0].edge_removals == 1);
    CHECK((q2 < q3 ? r.passes[0].flips23 : r.passes[0].edge_removals) == 1);
  }
}

TEST_CASE("MoveConstraints: box faces, edges and corners, surface slab and move radius") {
  TetMesh m;
  m.points.push_back({0, 0, 0});    // corner
  m.points.push_back({0, 0, 4});    // on the x=0, y=0 edge
  m.points.push_back({0, 3, 4});    // on the x=0 face
  m.points.push_back({5, 5, 5});    // inside, near the plane z = 5.1 of an edge point
  m.points.push_back({2, 2, 2});    // inside, far from edges
  Grid g = box_grid(10);
  Points ep, en;
  ep.push_back({5, 5, 5.1});
  en.push_back({0, 0, 1});
  const MoveConstraints c = move_constraints(m, g, ep, en);
  CHECK(c.box[0] == MoveConstraints::kFixed);
  CHECK(c.box[1] == MoveConstraints::kLine);
  CHECK(c.box[2] == MoveConstraints::kPlane);
  CHECK(c.box[3] == MoveConstraints::kFree);
  CHECK(c.surface[3] == 1);
  CHECK(c.surface[4] == 0);
  Vec3 x{3, 2, 1};
  CHECK(c.project(0, x));
  CHECK(x == Vec3{0, 0, 0});
  x = {3, 2, 1};
  CHECK(c.project(1, x));
  CHECK(x == Vec3{0, 0, 1});
  x = {3, 2, 1};
  CHECK(c.project(2, x));
  CHECK(x == Vec3{0, 2, 1});
  // the surface vertex (offset -0.1 at the start, within a quarter voxel): may take offsets
  // between its own and +0.02 (a fiftieth of a voxel), not farther off the plane
  x = {5.2, 5, 4};
  CHECK(c.project(3, x));
  CHECK(x.z == doctest::Approx(5.1 - 0.1));
  x = {5.3, 5.2, 5.2};
  CHECK(c.project(3, x));
  CHECK(x.z == doctest::Approx(5.1 + 0.02));
  x = {5.3, 5.2, 5.11};
  CHECK(c.project(3, x));
  CHECK(x == Vec3{5.3, 5.2, 5.11});
  x = {9, 5, 5};  // beyond the move radius (one voxel)
  CHECK(c.project(3, x));
  CHECK(norm(x - Vec3{5, 5, 5}) == doctest::Approx(1.0));
  Vec3 d = c.project_direction(2, {1, 1, 1});
  CHECK(d == Vec3{0, 1, 1});
}

TEST_CASE("MoveConstraints: a side vertex inside a thin plate may not cross or touch the plate's other face") {
  // A plate between x = 4 (normal +x) and x = 5.5 (normal -x, the gradient towards the bright
  // plate), sampled at every voxel; a vertex inside it, 0.5 mm from the first face: its
  // nearest edge point is on that face and its side constraint alone sees only that plane.
  TetMesh m;
  m.points.push_back({4.5, 5, 5});
  Grid g = box_grid(10);
  Points ep, en;
  for (int j = 1; j <= 9; ++j)
    for (int k = 1; k <= 9; ++k) {
      ep.push_back({4, double(j), double(k)}), en.push_back({1, 0, 0});
      ep.push_back({5.5, double(j), double(k)}), en.push_back({-1, 0, 0});
    }
  const MoveConstraints c = move_constraints(m, g, ep, en);
  REQUIRE(c.side[0] == 1);
  REQUIRE(c.surface[0] == 0);
  Vec3 x{4.7, 5.3, 5.2};  // deeper into the plate, along it: allowed
  CHECK(c.project(0, x));
  CHECK(x == Vec3{4.7, 5.3, 5.2});
  CHECK_FALSE(c.crosses_other_surface(0, x));
  x = {5.35, 5, 5};  // within a quarter voxel of the other face
  CHECK(c.crosses_other_surface(0, x));
  CHECK_FALSE(c.project(0, x));
  x = {6.2, 5, 5};  // through the other face
  CHECK(c.crosses_other_surface(0, x));
  CHECK_FALSE(c.project(0, x));
  // Without the edge tree (free_constraints, or remove_slivers' second stage) only the
  // vertex's own plane counts: the move through the other face is allowed.
  MoveConstraints loose = c;
  loose.edge_tree.reset();
  x = {6.2, 5, 5};
  CHECK(loose.project(0, x));
  CHECK(x == Vec3{6.2, 5, 5});
  x = {3.9, 5, 5};  // through its own face: clamped back to a quarter voxel above it, both ways
  CHECK(c.project(0, x));
  CHECK(x.x == doctest::Approx(4.25));
}

TEST_CASE("improve_mesh: Delaunay meshes of random points stay tessellations of the box and get better") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const double side = 10;
    TetMesh m = random_box_mesh(600, seed, side);
    const TetMeshQuality before = tet_mesh_quality(m);
    const MoveConstraints c = move_constraints(m, box_grid(side), {}, {});
    const ImproveResult r = improve_mesh(m, c);
    check_box_tessellation(m, side);
    const TetMeshQuality after = tet_mesh_quality(m);
    CHECK(r.initial_min_dihedral_deg == doctest::Approx(min_of(before.min_dihedral)).epsilon(1e-9));
    CHECK(min_of(after.min_dihedral) >= min_of(before.min_dihedral));
    CHECK(min_of(after.min_dihedral) > 5);
    CHECK(below(after.min_dihedral, 30) * 2 < below(before.min_dihedral, 30));
    double worst_so_far = r.initial_min_dihedral_deg;
    for (const ImprovePass& p : r.passes) {
      CHECK(p.min_dihedral_deg >= worst_so_far);
      worst_so_far = p.min_dihedral_deg;
    }
    // box vertices kept their place on the box
    REQUIRE(r.kept_vertices.size() == m.num_points());
    // insertions: within the budget (a tenth of the input's vertices), each one counted
    std::size_t inserted = 0, new_points = 0;
    for (const ImprovePass& p : r.passes) inserted += p.insertions;
    for (std::uint32_t was : r.kept_vertices) new_points += was == MutableTets::kNone;
    CHECK(inserted > 0);
    CHECK(new_points <= inserted);
    CHECK(double(inserted) <= 0.1 * double(c.size()) + 1);
    std::size_t box_vertices = 0, inserted_on_box = 0;
    for (std::size_t v = 0; v < m.num_points(); ++v) {
      const std::uint32_t was = r.kept_vertices[v];
      if (was == MutableTets::kNone) {  // inserted: inside the box or exactly on its planes
        int on = 0;
        for (int a = 0; a < 3; ++a) {
          CHECK((m.points[v][a] >= 0 && m.points[v][a] <= side));
          on += m.points[v][a] == 0 || m.points[v][a] == side;
        }
        CHECK(on < 3);  // never a second vertex at a box corner
        inserted_on_box += on > 0;
        continue;
      }
      if (c.box[was] == MoveConstraints::kFree) continue;
      ++box_vertices;
      int on = 0;
      for (int a = 0; a < 3; ++a) on += m.points[v][a] == 0 || m.points[v][a] == side;
      CHECK(on == int(c.box[was]));
      for (int a = 0; a < 3; ++a)  // on the same faces as before
        if (c.origin[was][a] == 0 || c.origin[was][a] == side) CHECK(m.points[v][a] == c.origin[was][a]);
    }
    CHECK(inserted_on_box > 0);  // hull edges are split too (on the box planes their ends share)
    // Box vertices are contracted too (into a vertex on every box plane of theirs, under the
    // link condition of the mesh closed by a ghost vertex), but never a box corner.
    const std::size_t box_before =
        std::size_t(std::count_if(c.box.begin(), c.box.end(), [](std::uint8_t b) { return b != 0; }));
    std::size_t corners = 0;
    for (std::uint32_t was : r.kept_vertices) corners += was != MutableTets::kNone && c.box[was] == MoveConstraints::kFixed;
    CHECK(corners == 8);
    CHECK(box_vertices < box_before);
    CHECK(box_vertices >= box_before / 2);
    MESSAGE("seed ", seed, ": ", inserted_on_box, " of ", new_points, " inserted vertices on the box, ", box_before - box_vertices, " of ", box_before, " box vertices contracted; min dihedral ", min_of(before.min_dihedral), " -> ", min_of(after.min_dihedral),
            ", tets below 30 deg ", below(before.min_dihedral, 30), " -> ", below(after.min_dihedral, 30), " of ",
            m.num_tets());
  }
}

TEST_CASE("improve_mesh: the smoothing's colour classes run in parallel, and 1 and 2 threads give the same mesh bit for bit") {
  // A mesh large enough for classes of more than 64 vertices (the parallel loop's threshold).
  const double side = 10;
  const TetMesh input = random_box_mesh(4000, 5, side);
  const MoveConstraints c = move_constraints(input, box_grid(side), {}, {});
  const int threads = omp_get_max_threads();
  TetMesh one = input, two = input;
  omp_set_num_threads(1);
  const ImproveResult r1 = improve_mesh(one, c);
  omp_set_num_threads(2);
  const ImproveResult r2 = improve_mesh(two, c);
  omp_set_num_threads(threads);
  REQUIRE(r1.passes.size() == r2.passes.size());
  for (std::size_t i = 0; i < r1.passes.size(); ++i) CHECK(r1.passes[i].smoothed == r2.passes[i].smoothed);
  CHECK(r1.passes.front().smoothed > 100);
  CHECK(one.tet == two.tet);
  REQUIRE(one.num_points() == two.num_points());
  for (std::size_t v = 0; v < one.num_points(); ++v)
    for (int a = 0; a < 3; ++a) CHECK(one.points[v][a] == two.points[v][a]);
  check_box_tessellation(two, side);
}

TEST_CASE("improve_mesh: an edge surface is kept: surface vertices stay in its band, near ones on their side, no new crossing tets") {
  const double side = 10;
  TetMesh m = random_box_mesh(800, 5, side);
  // the plane z = 5.05 as an edge surface, sampled every 0.5 mm, normal +z
  Points ep, en;
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; j <= 20; ++j) ep.push_back({0.5 * i, 0.5 * j, 5.05}), en.push_back({0, 0, 1});
  // a few vertices put on the surface, as the adaptation's attraction would
  for (std::size_t v = 0; v < m.num_points(); v += 7)
    if (std::fabs(m.points.z[v] - 5.05) < 1.0 && m.points.x[v] > 0 && m.points.x[v] < side && m.points.y[v] > 0 &&
        m.points.y[v] < side)
      m.points.z[v] = 5.05;
  Triangulation tri;  // re-triangulate the moved points
  tri.insert_points(m.points);
  m = tri.to_tet_mesh();
  const MoveConstraints c = move_constraints(m, box_grid(side), ep, en);
  const auto crossing = [&](const TetMesh& mesh, const std::vector<std::uint32_t>* kept) {
    std::size_t n = 0;
    for (std::size_t t = 0; t < mesh.num_tets(); ++t) {
      bool plus = false, minus = false;
      for (int k = 0; k < 4; ++k) {
        std::uint32_t v = mesh.tet[4 * t + std::size_t(k)];
        if (kept) v = (*kept)[v];
        if (v == MutableTets::kNone) continue;  // inserted: takes no side of its own here
        plus = plus || c.side[v] > 0, minus = minus || c.side[v] < 0;
      }
      n += plus && minus;
    }
    return n;
  };
  std::size_t on = 0, near = 0;
  for (std::size_t v = 0; v < c.size(); ++v) on += c.surface[v], near += c.side[v] != 0;
  REQUIRE(on > 20);
  REQUIRE(near > 100);
  const std::size_t before = crossing(m, nullptr);
  const ImproveResult r = improve_mesh(m, c);
  check_box_tessellation(m, side);
  MESSAGE("crossing tets ", before, " -> ", crossing(m, &r.kept_vertices));
  CHECK(crossing(m, &r.kept_vertices) <= before);
  for (std::size_t v = 0; v < m.num_points(); ++v) {
    const std::uint32_t was = r.kept_vertices[v];
    if (was == MutableTets::kNone) continue;  // inserted by the removal
    const double z = m.points.z[v];
    if (c.surface[was])  // no farther off the plane than a twentieth of a voxel or its start
      CHECK(std::fabs(z - 5.05) <= std::max(0.05, std::fabs(c.origin[was].z - 5.05)) + 1e-12);
    if (c.side[was] > 0) CHECK(z >= 5.05 + std::min(0.25, c.origin[was].z - 5.05) - 1e-12);
    if (c.side[was] < 0) CHECK(z <= 5.05 - std::min(0.25, 5.05 - c.origin[was].z) + 1e-12);
  }
}

namespace {

// A 21^3 grid of 1 mm around the origin: a box far around the small test meshes, no vertex
// on it.
Grid far_box() {
  Grid g;
  g.dims = {21, 21, 21};
  g.origin = {-10, -10, -10};
  return g;
}

// Edge points on the plane z = 0 (normal +z), every 1/8 mm for x, y = lo/8 .. hi/8.
void plane_edge_points(int lo, int hi, Points& ep, Points& en) {
  for (int i = lo; i <= hi; ++i)
    for (int j = lo; j <= hi; ++j) ep.push_back({0.125 * i, 0.125 * j, 0}), en.push_back({0, 0, 1});
}

}  // namespace

TEST_CASE("improve_mesh: a flip that would join vertices on the two sides of an edge surface is refused") {
  // The bipyramid of the flip test with the triangle on the surface z = 0 and the apexes 0.3
  // above and below it (near vertices, on opposite sides): the 2-3 flip is better for the
  // dihedral angles but its three tets would cross the surface.
  TetMesh m;
  m.points.push_back({0, 0, 0});
  m.points.push_back({1, 0, 0});
  m.points.push_back({0.5, 0.9, 0});
  m.points.push_back({0.5, 0.3, 0.3});
  m.points.push_back({0.5, 0.3, -0.3});
  for (const std::array<std::uint32_t, 4> t : {std::array<std::uint32_t, 4>{0, 1, 2, 3}, {1, 0, 2, 4}}) {
    double p[4][3];
    for (int k = 0; k < 4; ++k) p[k][0] = m.points.x[t[k]], p[k][1] = m.points.y[t[k]], p[k][2] = m.points.z[t[k]];
    REQUIRE(orient3d(p[0], p[1], p[2], p[3]) > 0);
    m.tet.insert(m.tet.end(), t.begin(), t.end());
  }
  const Grid g = far_box();
  Points ep, en;
  plane_edge_points(-4, 8, ep, en);
  ImproveParams ip;
  ip.target_deg = 90;
  {
    TetMesh free_mesh = m;
    MoveConstraints fixed = free_constraints(5);
    for (auto& b : fixed.box) b = MoveConstraints::kFixed;
    improve_mesh(free_mesh, fixed, ip);
    REQUIRE(free_mesh.num_tets() == 3);  // without the surface the flip is taken
  }
  MoveConstraints c = move_constraints(m, g, ep, en);
  CHECK(c.surface[0] + c.surface[1] + c.surface[2] == 3);
  CHECK(c.side[3] == 1);
  CHECK(c.side[4] == -1);
  for (auto& b : c.box) b = MoveConstraints::kFixed;  // topology only
  improve_mesh(m, c, ip);
  CHECK(m.num_tets() == 2);
}

namespace {

// Four tets around the edge from a = (0, 0, -1) to b = (0, 0, 1), which pierces the surface
// z = 0 (edge points on a fine grid, normal +z) inside a square ring of four vertices on it;
// `lift` raises the ring's first vertex off the surface. Positively oriented.
TetMesh pierced_ring(double lift) {
  TetMesh m;
  m.points.push_back({0, 0, -1});
  m.points.push_back({0, 0, 1});
  m.points.push_back({1, 0, lift});
  m.points.push_back({0, 1, 0});
  m.points.push_back({-1, 0, 0});
  m.points.push_back({0, -1, 0});
  for (std::uint32_t i = 0; i < 4; ++i) {
    std::array<std::uint32_t, 4> t{0, 1, 2 + i, 2 + (i + 1) % 4};
    double p[4][3];
    for (int k = 0; k < 4; ++k) p[k][0] = m.points.x[t[k]], p[k][1] = m.points.y[t[k]], p[k][2] = m.points.z[t[k]];
    if (orient3d(p[0], p[1], p[2], p[3]) < 0) std::swap(t[2], t[3]);
    m.tet.insert(m.tet.end(), t.begin(), t.end());
  }
  return m;
}

}  // namespace

TEST_CASE("improve_mesh: the conformity step removes an edge that pierces the surface inside a ring of surface vertices") {
  const Grid g = far_box();
  Points ep, en;
  plane_edge_points(-12, 12, ep, en);
  const auto straddling = [](const TetMesh& m) {
    std::size_t n = 0;
    for (std::size_t t = 0; t < m.num_tets(); ++t) {
      double lo = 1e9, hi = -1e9;
      for (int k = 0; k < 4; ++k) {
        const double z = m.points.z[m.tet[4 * t + std::size_t(k)]];
        lo = std::min(lo, z), hi = std::max(hi, z);
      }
      n += lo < -0.25 && hi > 0.25;
    }
    return n;
  };
  ImproveParams ip;
  {
    TetMesh m = pierced_ring(0);
    REQUIRE(straddling(m) == 4);
    MoveConstraints c = move_constraints(m, g, ep, en);
    REQUIRE(c.side[0] == -1);
    REQUIRE(c.side[1] == 1);
    for (std::uint32_t v = 2; v < 6; ++v) REQUIRE(c.surface[v] == 1);
    const ImproveResult r = improve_mesh(m, c, ip);
    CHECK(r.crossings.before == 1);
    CHECK(r.crossings.removed + r.crossings.split == 1);
    CHECK(r.crossings.after == 0);
    CHECK(straddling(m) == 0);
    CHECK(r.report().at("crossing_edges").at("removed").as_number() == double(r.crossings.removed));
    // the tets still fill the octahedron: volume 4/3
    double volume = 0;
    for (std::size_t t = 0; t < m.num_tets(); ++t) {
      const auto P = [&](int k) { return m.points[m.tet[4 * t + std::size_t(k)]]; };
      volume += tet_signed_volume(P(0), P(1), P(2), P(3));
    }
    CHECK(volume == doctest::Approx(4.0 / 3.0));
  }
  {
    // One ring vertex 0.6 above the surface (a side vertex): the edge is left alone.
    TetMesh m = pierced_ring(0.6);
    MoveConstraints c = move_constraints(m, g, ep, en);
    REQUIRE(c.side[2] == 1);
    const ImproveResult r = improve_mesh(m, c, ip);
    CHECK(r.crossings.before == 2);  // ab, and the edge from a to the lifted vertex (on the hull)
    CHECK(r.crossings.skipped == 1);
    CHECK(r.crossings.removed + r.crossings.split == 0);
  }
  {
    ip.conform = false;
    TetMesh m = pierced_ring(0);
    const ImproveResult r = improve_mesh(m, move_constraints(m, g, ep, en), ip);
    CHECK(r.crossings.before == 0);  // not looked at
    CHECK(straddling(m) == 4);
  }
}

TEST_CASE("improve_mesh: a labelled mesh (region per tet) keeps its labels apart: fixed interface vertices, exact per-label volumes") {
  const double side = 10;
  TetMesh m = random_box_mesh(1500, 11, side);
  // Labels by the side of the plane x + 0.3 y = 5 where the centroid lies: the interface is
  // the faces between the two sets, a jagged surface.
  const std::size_t T = m.num_tets();
  label_by_centroid(m, [](Vec3 c) { return c.x + 0.3 * c.y < 5 ? 3 : 7; });
  auto volumes = [](const TetMesh& mm) {
    double v3 = 0, v7 = 0;
    for (std::size_t t = 0; t < mm.num_tets(); ++t) {
      const double v = tet_signed_volume(mm.points[mm.tet[4 * t]], mm.points[mm.tet[4 * t + 1]], mm.points[mm.tet[4 * t + 2]],
                                         mm.points[mm.tet[4 * t + 3]]);
      (mm.region[t] == 3 ? v3 : v7) += v;
    }
    return std::array<double, 2>{v3, v7};
  };
  const auto before = volumes(m);
  // Every vertex on the interface fixed (box vertices keep their box constraints).
  MoveConstraints c = move_constraints(m, box_grid(side), {}, {});
  const TetAdjacency adj = tet_adjacency(m);
  std::size_t fixed = 0;
  for (std::size_t t = 0; t < T; ++t)
    for (int i = 0; i < 4; ++i) {
      const std::int32_t u = adj(t, i);
      if (u < 0 || m.region[std::size_t(u)] == m.region[t]) continue;
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t v = m.tet[4 * t + std::size_t(kTetFace[i][k])];
        fixed += c.box[v] != MoveConstraints::kFixed;
        c.box[v] = MoveConstraints::kFixed;
      }
    }
  REQUIRE(fixed > 50);
  const TetMeshQuality q0 = tet_mesh_quality(m);
  TetMesh unlabelled = m;
  unlabelled.region.clear();
  improve_mesh(unlabelled, c);
  const ImproveResult r = improve_mesh(m, c);
  REQUIRE(m.region.size() == m.num_tets());
  for (std::int32_t l : m.region) CHECK((l == 3 || l == 7));
  const auto after = volumes(m);
  CHECK(after[0] == doctest::Approx(before[0]).epsilon(1e-12));
  CHECK(after[1] == doctest::Approx(before[1]).epsilon(1e-12));
  check_box_tessellation(m, side);
  const TetMeshQuality q1 = tet_mesh_quality(m), qu = tet_mesh_quality(unlabelled);
  MESSAGE("min dihedral " << min_of(q0.min_dihedral) << " -> " << min_of(q1.min_dihedral) << " labelled, "
                          << min_of(qu.min_dihedral) << " unlabelled; tets " << T << " -> " << m.num_tets());
  CHECK(min_of(q1.min_dihedral) > min_of(q0.min_dihedral));
  CHECK(r.passes.size() > 0);
}

TEST_CASE("surface_patches: each point's triangles; a pinned point's patch is the point itself") {
  Points p;
  p.push_back({0, 0, 0});
  p.push_back({1, 0, 0});
  p.push_back({0, 1, 0});
  p.push_back({1, 1, 0});
  SurfaceTriangles s;
  s.faces = {0, 1, 2, 1, 3, 2};
  const SurfacePatches a = surface_patches(p, s);
  REQUIRE(a.begin == std::vector<std::uint32_t>{0, 1, 3, 5, 6});
  CHECK(norm(a.nearest(0, {0.5, 0.5, 3}) - Vec3{0.5, 0.5, 0}) < 1e-12);   // on the diagonal
  CHECK(norm(a.nearest(1, {0.9, 0.9, -2}) - Vec3{0.9, 0.9, 0}) < 1e-12);  // point 1 has both
  CHECK(norm(a.nearest(0, {0.9, 0.9, -2}) - Vec3{0.5, 0.5, 0}) < 1e-12);  // point 0 only the first
  s.pinned = {0, 1, 0, 0};
  const SurfacePatches b = surface_patches(p, s);
  CHECK(norm(b.nearest(1, {0.9, 0.9, -2}) - Vec3{1, 0, 0}) < 1e-12);
  CHECK(norm(b.nearest(3, {0.9, 0.9, -2}) - Vec3{0.9, 0.9, 0}) < 1e-12);
  s.faces.push_back(7);
  CHECK_THROWS(surface_patches(p, s));
}

TEST_CASE("remove_slivers with the interfaces as patches: interface vertices stay within a tenth of a voxel of the interfaces they started on, junctions within that of their place (first two stages)") {
  const double side = 10;
  TetMesh m = random_box_mesh(1500, 23, side);
  // Three labels by where the centroid lies: below / above the plane x + 0.3 y = 5, the upper
  // part split by z = 6; the interfaces are jagged surfaces of tet faces meeting along a curve.
  label_by_centroid(m, [](Vec3 c) { return c.x + 0.3 * c.y < 5 ? 3 : c.z < 6 ? 7 : 9; });
  const TetAdjacency adj = tet_adjacency(m);
  const LabelInterfacePoints ip = label_interface_points(m, adj, m.region);
  std::size_t pinned = 0;
  for (std::uint8_t f : ip.surface.pinned) pinned += f;
  REQUIRE(pinned > 5);
  REQUIRE(ip.surface.faces.size() > 300);
  // The slow twin of "on the interface": distance to every original interface triangle.
  const auto distance_to_interface = [&](Vec3 x) {
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t f = 0; f < ip.surface.faces.size(); f += 3) {
      const Vec3 a = ip.points.position[ip.surface.faces[f]], b = ip.points.position[ip.surface.faces[f + 1]],
                 c = ip.points.position[ip.surface.faces[f + 2]];
      d = std::min(d, std::sqrt(point_triangle_distance2(x, a, b, c)));
    }
    return d;
  };
  const TetMeshQuality q0 = tet_mesh_quality(m);
  const TetMesh before = m;
  // Without the third stage, which slides on tangent planes again (improve.cpp).
  ImproveParams params;
  params.sides_below_deg = 0;
  const ImproveResult r = remove_slivers(m, box_grid(side), ip.points, params, &ip.surface);
  check_box_tessellation(m, side);
  REQUIRE(m.region.size() == m.num_tets());
  std::size_t moved = 0;
  for (std::size_t v = 0; v < m.num_points(); ++v) {
    const std::uint32_t k = r.kept_vertices[v];
    if (k == MutableTets::kNone) continue;
    const auto it = std::lower_bound(ip.vertex.begin(), ip.vertex.end(), k);
    if (it == ip.vertex.end() || *it != k) continue;  // not an interface vertex
    const Vec3 x = m.points[v], x0 = before.points[k];
    CHECK(distance_to_interface(x) <= 0.1 + 1e-9);  // the patch band: a tenth of the 1 mm voxel
    if (ip.surface.pinned[std::size_t(it - ip.vertex.begin())]) CHECK(norm(x - x0) <= 0.1 + 1e-9);  // a junction: its band
    moved += norm(x - x0) > 1e-6;
  }
  const TetMeshQuality q1 = tet_mesh_quality(m);
  MESSAGE("interface vertices moved: " << moved << "; min dihedral " << min_of(q0.min_dihedral) << " -> "
                                       << min_of(q1.min_dihedral));
  CHECK(moved > 20);
  CHECK(min_of(q1.min_dihedral) > min_of(q0.min_dihedral));
}

TEST_CASE("MoveConstraints::project on a patch: within its band of the umbrella and the move radius; on a box face along the umbrella's line") {
  // Two triangles folded along the x axis (a ridge): z = |y| for y in [-1, 1], x in [0, 2].
  Points p;
  p.push_back({0, 0, 0});   // 0: on the ridge, the vertex that moves
  p.push_back({2, 0, 0});   // 1
  p.push_back({1, 1, 1});   // 2
  p.push_back({1, -1, 1});  // 3
  SurfaceTriangles s;
  s.faces = {0, 1, 2, 0, 3, 1};
  MoveConstraints c = free_constraints(1);
  c.patches = std::make_shared<const SurfacePatches>(surface_patches(p, s));
  c.surface[0] = 1, c.surface_id = {0};
  c.origin[0] = p[0];
  c.move_radius_mm = 1.5, c.patch_band_mm = 0.05;
  const auto off_patch = [&](Vec3 x) {
    return std::sqrt(std::min(point_triangle_distance2(x, p[0], p[1], p[2]), point_triangle_distance2(x, p[0], p[3], p[1])));
  };
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int i = 0; i < 2000; ++i) {
    Vec3 x{u(rng), u(rng), u(rng)};
    REQUIRE(c.project(0, x));
    CHECK(off_patch(x) <= 0.05 + 1e-12);
    CHECK(norm(x - p[0]) <= 1.5 * (1 + 1e-9));
  }
  // A point above the ridge goes to the band's edge over the nearer face (z = y): from
  // (1, 0, 0.5) the foot is (1, 0.25, 0.25), then 0.05 back towards the point.
  Vec3 x{1, 0, 0.5};
  REQUIRE(c.project(0, x));
  CHECK(norm(x - (Vec3{1, 0.25, 0.25} + Vec3{0, -1, 1} * (0.05 / std::sqrt(2.0)))) < 1e-12);
  // On the box face y = 0, which holds the umbrella's edge 0-1 (the ridge line z = 0).
  c.set_box_planes(0, 1 << 2);  // index axis 1 at 0: the plane y = 0
  for (int i = 0; i < 200; ++i) {
    Vec3 y{u(rng), u(rng), u(rng)};
    REQUIRE(c.project(0, y));
    CHECK(y.y == 0);
    CHECK(std::fabs(y.z) <= 0.05 + 1e-12);  // within the band of the ridge line z = 0
    CHECK(y.x >= -0.05 - 1e-12);
  }
  c.set_box_planes(0, 1 | 1 << 2 | 1 << 4);  // a box corner: stays
  Vec3 z{0.5, 0.5, 0.5};
  REQUIRE(c.project(0, z));
  CHECK(z == p[0]);
}

TEST_CASE("improve_mesh: a mesh whose hull is not the box keeps its hull: hull vertices off the box stay, the volume stays") {
  // Random points in a ball, every vertex free: the hull's vertices lie on no box plane, and
  // moving one outward (or contracting it) would change the domain.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  Points p;
  while (p.size() < 800) {
    const Vec3 q{u(rng), u(rng), u(rng)};
    if (norm2(q) <= 1) p.push_back(q * 5.0);
  }
  Triangulation tri;
  tri.insert_points(p);
  TetMesh m = tri.to_tet_mesh();
  const double v0 = mesh_volume(m);
  // The hull's vertices and where they are.
  std::set<std::uint32_t> hull;
  {
    const TetAdjacency adj = tet_adjacency(m);
    for (std::size_t t = 0; t < m.num_tets(); ++t)
      for (int f = 0; f < 4; ++f)
        if (adj(t, f) < 0)
          for (int i = 0; i < 3; ++i) hull.insert(m.tet[4 * t + std::size_t(kTetFace[f][i])]);
  }
  const Points before = m.points;
  const ImproveResult r = improve_mesh(m, free_constraints(m.num_points()));
  CHECK(mesh_volume(m) == doctest::Approx(v0).epsilon(1e-12));
  std::size_t kept = 0;
  for (std::size_t v = 0; v < m.num_points(); ++v) {
    const std::uint32_t was = r.kept_vertices[v];
    if (was == MutableTets::kNone || !hull.count(was)) continue;
    ++kept;
    CHECK(m.points[v].x == before[was].x);
    CHECK(m.points[v].y == before[was].y);
    CHECK(m.points[v].z == before[was].z);
  }
  CHECK(kept == hull.size());  // none contracted away
  CHECK(r.passes.size() > 0);
  MESSAGE(hull.size(), " hull vertices kept; min dihedral ", r.initial_min_dihedral_deg, " -> ",
          r.passes.back().min_dihedral_deg);
}

TEST_CASE("remove_slivers: after its repeated second stage (some undone), the mesh is what the last kept pass reports") {
  // The second stage repeated up to 12 times whatever it gains, so that a run that leaves more
  // tets below 30 deg and no better worst tet happens and is undone: the mesh, its vertex map
  // and the reported passes must then be those from before that run.
  const double side = 10;
  std::size_t undone = 0;
  for (std::uint64_t seed : {3, 11, 19, 27}) {
    TetMesh m = random_box_mesh(900, seed, side);
    CannyResult edges;  // the plane z = 4.3 as an edge surface, every 0.5 mm, normal +z
    for (int i = 0; i <= 20; ++i)
      for (int j = 0; j <= 20; ++j) edges.position.push_back({0.5 * i, 0.5 * j, 4.3}), edges.normal.push_back({0, 0, 1});
    ImproveParams params;
    params.release_stages = 12;
    params.release_gain = -1e9;
    params.max_passes = 3;
    const std::size_t points_before = m.num_points();
    const ImproveResult r = remove_slivers(m, box_grid(side), edges, params);
    check_box_tessellation(m, side);
    REQUIRE(!r.passes.empty());
    REQUIRE(r.kept_vertices.size() == m.num_points());
    for (std::uint32_t k : r.kept_vertices) CHECK((k == MutableTets::kNone || k < points_before));
    const TetMeshQuality q = tet_mesh_quality(m);
    std::size_t below = 0;
    for (double a : q.min_dihedral) below += a < 30;
    CHECK(r.passes.back().below_30 == below);
    CHECK(r.passes.back().tets == m.num_tets());
    CHECK(r.passes.back().min_dihedral_deg == doctest::Approx(min_of(q.min_dihedral)).epsilon(1e-12));
    undone += r.undone_passes;
  }
  MESSAGE("passes undone over the four meshes: " << undone);
  CHECK(undone > 0);
}
