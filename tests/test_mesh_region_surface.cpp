// Tests of src/mesh/tet_adjacency and src/mesh/region_surface: face adjacency against a
// brute-force twin, region surfaces of labelled Delaunay meshes (closed, oriented outward,
// welded, interface faces twice with opposite orientations, expected Euler characteristics),
// and the manifold repair on pinched regions.
#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "core/error.hpp"
#include "core/mesh.hpp"
#include "delaunay/triangulation.hpp"
#include "mesh/region_surface.hpp"
#include "mesh/tet_adjacency.hpp"
#include "surface/mesh_topology.hpp"

using namespace vseg;

namespace {

// n random points in the unit cube plus its 8 corners: the Delaunay mesh tessellates the box.
TetMesh box_mesh(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Points p;
  for (int c = 0; c < 8; ++c) p.push_back({double(c & 1), double((c >> 1) & 1), double((c >> 2) & 1)});
  for (std::size_t i = 0; i < n; ++i) p.push_back({u(rng), u(rng), u(rng)});
  return Triangulation(p).to_tet_mesh();
}

Vec3 corner(const TetMesh& m, std::size_t t, int k) { return m.points[m.tet[4 * t + std::size_t(k)]]; }

double tet_volume(const TetMesh& m, std::size_t t) {
  const Vec3 a = corner(m, t, 0), b = corner(m, t, 1), c = corner(m, t, 2), d = corner(m, t, 3);
  const double ux = b.x - a.x, uy = b.y - a.y, uz = b.z - a.z;
  const double vx = c.x - a.x, vy = c.y - a.y, vz = c.z - a.z;
  const double wx = d.x - a.x, wy = d.y - a.y, wz = d.z - a.z;
  return (ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx)) / 6.0;
}

Vec3 centroid(const TetMesh& m, std::size_t t) {
  Vec3 s{0, 0, 0};
  for (int k = 0; k < 4; ++k) {
    const Vec3 p = corner(m, t, k);
    s.x += p.x / 4, s.y += p.y / 4, s.z += p.z / 4;
  }
  return s;
}

// Brute-force twin of tet_adjacency: O(#T^2) comparisons of vertex sets.
std::vector<std::int32_t> brute_adjacency(const TetMesh& m) {
  const std::size_t nt = m.num_tets();
  std::vector<std::int32_t> nb(4 * nt, -1);
  for (std::size_t t = 0; t < nt; ++t)
    for (std::size_t s = 0; s < nt; ++s) {
      if (s == t) continue;
      int shared = 0, missing = -1;
      for (int i = 0; i < 4; ++i) {
        bool in = false;
        for (int j = 0; j < 4; ++j) in |= m.tet[4 * t + std::size_t(i)] == m.tet[4 * s + std::size_t(j)];
        if (in) ++shared;
        else missing = i;
      }
      if (shared == 3) nb[4 * t + std::size_t(missing)] = std::int32_t(s);
    }
  return nb;
}

// The Euler characteristic of the closed region {tets labelled L} as a simplicial complex.
long long region_euler(const TetMesh& m, const std::vector<std::int32_t>& labels, std::int32_t L) {
  std::set<std::uint32_t> v;
  std::set<std::array<std::uint32_t, 2>> e;
  std::set<std::array<std::uint32_t, 3>> f;
  long long t = 0;
  for (std::size_t i = 0; i < m.num_tets(); ++i) {
    if (labels[i] != L) continue;
    ++t;
    std::array<std::uint32_t, 4> c;
    for (int k = 0; k < 4; ++k) c[std::size_t(k)] = m.tet[4 * i + std::size_t(k)];
    std::sort(c.begin(), c.end());
    for (int a = 0; a < 4; ++a) {
      v.insert(c[std::size_t(a)]);
      for (int b = a + 1; b < 4; ++b) {
        e.insert({c[std::size_t(a)], c[std::size_t(b)]});
        for (int d = b + 1; d < 4; ++d) f.insert({c[std::size_t(a)], c[std::size_t(b)], c[std::size_t(d)]});
      }
    }
  }
  return (long long)v.size() - (long long)e.size() + (long long)f.size() - t;
}

std::array<std::uint32_t, 3> rotate_min_first(std::uint32_t a, std::uint32_t b, std::uint32_t c) {
  if (b < a && b < c) return {b, c, a};
  if (c < a && c < b) return {c, a, b};
  return {a, b, c};
}

bool on_box(Vec3 p, int axis, double value) { return (axis == 0 ? p.x : axis == 1 ? p.y : p.z) == value; }

// Every property the header promises, for every surface of a full extraction (all labels).
void check_surfaces(const TetMesh& m, const std::vector<std::int32_t>& labels, const std::vector<RegionSurface>& surfs,
                    const TetAdjacency& adj) {
  std::set<std::int32_t> present(labels.begin(), labels.end());
  REQUIRE(surfs.size() == present.size());
  // oriented faces (mesh vertex ids, rotated min first) -> label of the surface holding them
  std::map<std::array<std::uint32_t, 3>, std::vector<std::int32_t>> oriented;
  for (const RegionSurface& rs : surfs) {
    const std::int32_t L = rs.label;
    INFO("label " << L);
    REQUIRE(present.count(L) == 1);
    const TriMesh& s = rs.mesh;
    REQUIRE(rs.mesh_vertex.size() == s.num_points());
    REQUIRE(rs.face_tet.size() == s.num_faces());
    REQUIRE(s.face_label.size() == s.num_faces());
    // the faces are exactly the tet faces of L whose other side is not L
    std::size_t expected = 0;
    double volume = 0;
    for (std::size_t t = 0; t < m.num_tets(); ++t) {
      if (labels[t] != L) continue;
      volume += tet_volume(m, t);
      for (int i = 0; i < 4; ++i) {
        const std::int32_t n = adj.neighbor[4 * t + std::size_t(i)];
        expected += n < 0 || labels[std::size_t(n)] != L;
      }
    }
    REQUIRE(s.num_faces() == expected);
    // closed, oriented, 2-manifold
    const TopologyReport r = analyze_topology(s);
    CHECK(r.boundary_edges == 0);
    CHECK(r.nonmanifold_edges == 0);
    CHECK(r.inconsistent_edges == 0);
    CHECK(r.nonmanifold_vertices == 0);
    CHECK(r.degenerate_faces == 0);
    REQUIRE(r.closed_manifold());
    CHECK(r.vertices_used == s.num_points());
    // outward: the divergence theorem gives the region's volume
    CHECK(std::abs(signed_volume(s) - volume) <= 1e-9 * volume);
    for (std::size_t q = 0; q < s.num_points(); ++q) {
      const Vec3 a = s.points[q], b = m.points[rs.mesh_vertex[q]];
      REQUIRE((a.x == b.x && a.y == b.y && a.z == b.z));
    }
    for (std::size_t f = 0; f < s.num_faces(); ++f) {
      const std::uint32_t ref = rs.face_tet[f], t = ref / 4, i = ref % 4;
      REQUIRE(labels[t] == L);
      // the face is tet t's face i in its outward order
      for (int k = 0; k < 3; ++k)
        REQUIRE(rs.mesh_vertex[s.tri[3 * f + std::size_t(k)]] == m.tet[4 * t + std::size_t(kTetFace[i][k])]);
      const std::int32_t n = adj.neighbor[ref];
      if (n < 0) {
        REQUIRE(s.face_label[f] == kHullLabel);
        bool box = false;  // a hull face of the unit box lies in one of its planes
        for (int axis = 0; axis < 3; ++axis)
          for (double value : {0.0, 1.0}) {
            bool all = true;
            for (int k = 0; k < 3; ++k) all &= on_box(s.points[s.tri[3 * f + std::size_t(k)]], axis, value);
            box |= all;
          }
        CHECK(box);
      } else {
        REQUIRE(s.face_label[f] == labels[std::size_t(n)]);
        REQUIRE(s.face_label[f] != L);
      }
      const std::uint32_t a = rs.mesh_vertex[s.tri[3 * f]], b = rs.mesh_vertex[s.tri[3 * f + 1]],
                          c = rs.mesh_vertex[s.tri[3 * f + 2]];
      oriented[rotate_min_first(a, b, c)].push_back(L);
    }
  }
  // each interface face once in each neighbouring surface, with opposite orientations
  for (const RegionSurface& rs : surfs)
    for (std::size_t f = 0; f < rs.mesh.num_faces(); ++f) {
      const std::uint32_t a = rs.mesh_vertex[rs.mesh.tri[3 * f]], b = rs.mesh_vertex[rs.mesh.tri[3 * f + 1]],
                          c = rs.mesh_vertex[rs.mesh.tri[3 * f + 2]];
      const auto& same = oriented[rotate_min_first(a, b, c)];
      REQUIRE(same.size() == 1);
      if (rs.mesh.face_label[f] == kHullLabel) {
        CHECK(oriented.count(rotate_min_first(a, c, b)) == 0);
      } else {
        const auto it = oriented.find(rotate_min_first(a, c, b));
        REQUIRE(it != oriented.end());
        REQUIRE(it->second.size() == 1);
        CHECK(it->second[0] == rs.mesh.face_label[f]);
      }
    }
}

const RegionSurface& surface_of(const std::vector<RegionSurface>& s, std::int32_t L) {
  for (const RegionSurface& r : s)
    if (r.label == L) return r;
  FAIL("no surface for label " << L);
  return s.front();
}

bool has_copies(const RegionSurface& r) {
  std::vector<std::uint32_t> v = r.mesh_vertex;
  std::sort(v.begin(), v.end());
  return std::adjacent_find(v.begin(), v.end()) != v.end();
}

// Surfaces of a labelling, fully checked, and the Euler relation chi(surface) = 2 chi(region)
// wherever nothing was split (then the region is a 3-manifold with boundary).
std::vector<RegionSurface> extract_and_check(const TetMesh& m, const std::vector<std::int32_t>& labels,
                                             RegionSurfaceStats* stats = nullptr) {
  const TetAdjacency adj = tet_adjacency(m);
  std::vector<RegionSurface> s = region_surfaces(m, adj, labels, {}, stats);
  check_surfaces(m, labels, s, adj);
  for (const RegionSurface& r : s)
    if (!has_copies(r)) CHECK(analyze_topology(r.mesh).euler == 2 * region_euler(m, labels, r.label));
  return s;
}

// Two tets sharing the corners listed in `shared` (indices into both), positively oriented.
TetMesh hand_mesh(const std::vector<Vec3>& pts, std::vector<std::array<std::uint32_t, 4>> tets) {
  TetMesh m;
  for (Vec3 p : pts) m.points.push_back(p);
  for (auto& t : tets) {
    m.tet.insert(m.tet.end(), t.begin(), t.end());
    if (tet_volume(m, m.num_tets() - 1) < 0) std::swap(m.tet[m.tet.size() - 1], m.tet[m.tet.size() - 2]);
  }
  return m;
}

// Two tets of a Delaunay mesh that share exactly `shared` vertices, none of them on the box.
std::pair<std::size_t, std::size_t> find_pinched_pair(const TetMesh& m, int shared) {
  auto interior = [&](std::uint32_t v) {
    const Vec3 p = m.points[v];
    return p.x > 0 && p.x < 1 && p.y > 0 && p.y < 1 && p.z > 0 && p.z < 1;
  };
  for (std::size_t t = 0; t < m.num_tets(); ++t)
    for (std::size_t s = t + 1; s < m.num_tets(); ++s) {
      int n = 0;
      bool inside = true;
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
          if (m.tet[4 * t + std::size_t(i)] == m.tet[4 * s + std::size_t(j)]) {
            ++n;
            inside &= interior(m.tet[4 * t + std::size_t(i)]);
          }
      if (n == shared && inside) return {t, s};
    }
  FAIL("no pair of tets sharing " << shared << " interior vertices");
  return {0, 0};
}

}  // namespace

TEST_CASE("tet_adjacency agrees with the brute-force twin") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const TetMesh m = box_mesh(200, seed);
    const TetAdjacency adj = tet_adjacency(m);
    REQUIRE(adj.neighbor.size() == 4 * m.num_tets());
    const std::vector<std::int32_t> brute = brute_adjacency(m);
    CHECK(std::equal(adj.neighbor.begin(), adj.neighbor.end(), brute.begin(), brute.end()));
    CHECK(adj.hull_faces + 2 * adj.interior_faces == 4 * m.num_tets());
    CHECK(adj.hull_faces == Triangulation(m.points).num_ghost_tets());
    // symmetric
    for (std::size_t t = 0; t < m.num_tets(); ++t)
      for (int i = 0; i < 4; ++i) {
        const std::int32_t n = adj(t, i);
        if (n < 0) continue;
        int back = 0;
        for (int j = 0; j < 4; ++j) back += adj(std::size_t(n), j) == std::int32_t(t);
        REQUIRE(back == 1);
      }
  }
}

TEST_CASE("tet_adjacency is the same for any thread count") {
  const TetMesh m = box_mesh(3000, 7);
  omp_set_num_threads(1);
  const TetAdjacency one = tet_adjacency(m);
  omp_set_num_threads(2);
  const TetAdjacency two = tet_adjacency(m);
  CHECK(one.neighbor == two.neighbor);
}

TEST_CASE("tet_adjacency rejects non-conforming meshes") {
  const std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, -1}, {1, 1, 1}};
  // three tets on one triangle (0, 1, 2)
  CHECK_THROWS_AS(tet_adjacency(hand_mesh(p, {{0, 1, 2, 3}, {0, 1, 2, 4}, {0, 1, 2, 5}})), Error);
  // two tets on the same side of triangle (0, 1, 2)
  CHECK_THROWS_AS(tet_adjacency(hand_mesh(p, {{0, 1, 2, 3}, {0, 1, 2, 5}})), Error);
  // vertex id out of range
  TetMesh bad = hand_mesh(p, {{0, 1, 2, 3}});
  bad.tet[3] = 6;
  CHECK_THROWS_AS(tet_adjacency(bad), Error);
  // one tet: four hull faces
  const TetAdjacency one = tet_adjacency(hand_mesh(p, {{0, 1, 2, 3}}));
  CHECK(one.hull_faces == 4);
  CHECK(std::count(one.neighbor.begin(), one.neighbor.end(), -1) == 4);
  CHECK(one.neighbor.size() == 4);
}

TEST_CASE("region surfaces: a ball, a box-touching slab, a shell") {
  const TetMesh m = box_mesh(3000, 11);
  std::vector<std::int32_t> labels(m.num_tets());
  auto r = [&](std::size_t t) {
    const Vec3 c = centroid(m, t);
    return std::sqrt((c.x - 0.5) * (c.x - 0.5) + (c.y - 0.5) * (c.y - 0.5) + (c.z - 0.5) * (c.z - 0.5));
  };

  SUBCASE("ball") {
    for (std::size_t t = 0; t < m.num_tets(); ++t) labels[t] = r(t) < 0.3 ? 1 : 0;
    RegionSurfaceStats st;
    const auto s = extract_and_check(m, labels, &st);
    const TopologyReport ball = analyze_topology(surface_of(s, 1).mesh);
    CHECK(ball.euler == 2);
    CHECK(ball.components == 1);
    CHECK(region_euler(m, labels, 1) == 1);
    const TopologyReport rest = analyze_topology(surface_of(s, 0).mesh);  // the box and the ball's cavity
    CHECK(rest.euler == 4);
    CHECK(rest.components == 2);
    CHECK(st.surfaces == 2);
    CHECK(st.hull_faces == analyze_topology(surface_of(s, 0).mesh).faces - ball.faces);
    // tets picked by their centroids pinch the ball here and there (kissing creases); those
    // are repaired without changing its topology
    CHECK(st.vertex_copies >= st.nonmanifold_vertices);
  }
  SUBCASE("slab touching the box on five sides") {
    for (std::size_t t = 0; t < m.num_tets(); ++t) labels[t] = centroid(m, t).x < 0.4 ? 5 : 9;
    const auto s = extract_and_check(m, labels);
    for (std::int32_t L : {5, 9}) {
      const TopologyReport rep = analyze_topology(surface_of(s, L).mesh);
      CHECK(rep.euler == 2);
      CHECK(rep.components == 1);
    }
    // the interface mode: exactly the surface of 5 without its box faces
    const TetAdjacency adj = tet_adjacency(m);
    const RegionSurface iface = interface_surface(m, adj, labels, 5, 9);
    const RegionSurface& five = surface_of(s, 5);
    std::vector<std::uint32_t> want;
    for (std::size_t f = 0; f < five.face_tet.size(); ++f)
      if (five.mesh.face_label[f] == 9) want.push_back(five.face_tet[f]);
    CHECK(iface.face_tet == want);
    const TopologyReport ir = analyze_topology(iface.mesh);
    CHECK(ir.boundary_edges > 0);  // open where the cut meets the box
    CHECK(ir.inconsistent_edges == 0);
    CHECK(ir.vertices_used == iface.mesh.num_points());
    for (std::size_t f = 0; f < iface.mesh.num_faces(); ++f)
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t ref = iface.face_tet[f];
        REQUIRE(iface.mesh_vertex[iface.mesh.tri[3 * f + std::size_t(k)]] ==
                m.tet[4 * (ref / 4) + std::size_t(kTetFace[ref % 4][k])]);
      }
    CHECK_THROWS_AS(interface_surface(m, adj, labels, 5, 5), Error);
  }
  SUBCASE("shell: two spheres") {
    for (std::size_t t = 0; t < m.num_tets(); ++t) labels[t] = r(t) < 0.2 ? 0 : r(t) < 0.4 ? 1 : 2;
    const auto s = extract_and_check(m, labels);
    const TopologyReport shell = analyze_topology(surface_of(s, 1).mesh);
    CHECK(shell.euler == 4);
    CHECK(shell.components == 2);
    CHECK(analyze_topology(surface_of(s, 0).mesh).euler == 2);
    CHECK(analyze_topology(surface_of(s, 2).mesh).euler == 4);
  }
}

TEST_CASE("region surfaces: several regions and random labels") {
  const TetMesh m = box_mesh(2000, 5);
  std::vector<std::int32_t> labels(m.num_tets());
  SUBCASE("octants") {
    for (std::size_t t = 0; t < m.num_tets(); ++t) {
      const Vec3 c = centroid(m, t);
      labels[t] = (c.x < 0.5) + 2 * (c.y < 0.5) + 4 * (c.z < 0.5);
    }
    const auto s = extract_and_check(m, labels);
    CHECK(s.size() == 8);
  }
  SUBCASE("random labels: pinched everywhere, repaired") {
    std::mt19937 rng(3);
    for (auto& l : labels) l = std::int32_t(rng() % 4) - 1;  // -1 .. 2
    RegionSurfaceStats st;
    const auto s = extract_and_check(m, labels, &st);
    CHECK(s.size() == 4);
    CHECK(s.front().label == -1);
    CHECK(st.nonmanifold_edges > 0);
    CHECK(st.nonmanifold_vertices > 0);
    CHECK(st.vertex_copies >= st.nonmanifold_vertices);
    std::size_t faces = 0;
    for (const auto& r : s) faces += r.mesh.num_faces();
    CHECK(st.faces == faces);
  }
  SUBCASE("two random labels: cavities touching along edges (step 3 swaps)") {
    std::mt19937 rng(3);
    for (auto& l : labels) l = std::int32_t(rng() % 2);
    RegionSurfaceStats st;
    extract_and_check(m, labels, &st);
    CHECK(st.edge_swaps > 0);
    CHECK(st.nonmanifold_edges > 0);
  }
  SUBCASE("sparse labels (no dense table) and a chosen subset") {
    std::mt19937 rng(4);
    const std::int32_t vals[3] = {-2000000000, 7, 2000000000};
    for (auto& l : labels) l = vals[rng() % 3];
    extract_and_check(m, labels);
    RegionSurfaceOptions o;
    o.labels = {2000000000, 12345, -2000000000};
    const TetAdjacency adj = tet_adjacency(m);
    const auto sub = region_surfaces(m, adj, labels, o);
    REQUIRE(sub.size() == 3);
    CHECK(sub[0].label == 2000000000);
    CHECK(sub[1].mesh.num_faces() == 0);
    CHECK(sub[2].label == -2000000000);
    const auto all = region_surfaces(m, adj, labels);
    CHECK(sub[0].mesh.tri == surface_of(all, 2000000000).mesh.tri);
    CHECK(sub[2].face_tet == surface_of(all, -2000000000).face_tet);
    o.labels = {7, 7};
    CHECK_THROWS_AS(region_surfaces(m, adj, labels, o), Error);
  }
}

TEST_CASE("region surfaces are the same for any thread count") {
  const TetMesh m = box_mesh(4000, 9);
  std::vector<std::int32_t> labels(m.num_tets());
  std::mt19937 rng(8);
  for (auto& l : labels) l = std::int32_t(rng() % 3);
  const TetAdjacency adj = tet_adjacency(m);
  omp_set_num_threads(1);
  RegionSurfaceStats s1, s2;
  const auto one = region_surfaces(m, adj, labels, {}, &s1);
  omp_set_num_threads(2);
  const auto two = region_surfaces(m, adj, labels, {}, &s2);
  REQUIRE(one.size() == two.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    CHECK(one[i].mesh.tri == two[i].mesh.tri);
    CHECK(one[i].mesh_vertex == two[i].mesh_vertex);
    CHECK(one[i].face_tet == two[i].face_tet);
  }
  CHECK(s1.vertex_copies == s2.vertex_copies);
  CHECK(s1.edge_swaps == s2.edge_swaps);
}

TEST_CASE("bowties: two tets sharing only an edge or a vertex (hand-built)") {
  SUBCASE("edge") {
    const TetMesh m = hand_mesh({{0, 0, 0}, {0, 0, 1}, {1, 0, 0.5}, {1, 1, 0.5}, {-1, 0, 0.5}, {-1, -1, 0.5}},
                                {{0, 1, 2, 3}, {0, 1, 4, 5}});
    RegionSurfaceStats st;
    const auto s = region_surfaces(m, tet_adjacency(m), std::vector<std::int32_t>{1, 1}, {}, &st);
    REQUIRE(s.size() == 1);
    const TopologyReport r = analyze_topology(s[0].mesh);
    CHECK(r.closed_manifold());
    CHECK(r.components == 2);
    CHECK(r.euler == 4);
    CHECK(s[0].mesh.num_points() == 8);  // vertices 0 and 1 twice
    CHECK(st.nonmanifold_edges == 1);
    CHECK(st.nonmanifold_vertices == 2);
    CHECK(st.vertex_copies == 2);
    CHECK(std::abs(signed_volume(s[0].mesh) - tet_volume(m, 0) - tet_volume(m, 1)) <= 1e-12);
    // without the repair the same faces would be non-manifold
    TriMesh raw = s[0].mesh;
    for (auto& v : raw.tri) v = s[0].mesh_vertex[v];
    raw.points = m.points;
    CHECK(analyze_topology(raw).nonmanifold_edges == 1);
  }
  SUBCASE("vertex") {
    const TetMesh m = hand_mesh({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {-1, 0, 0}, {0, -1, 0}, {0, 0, -1}},
                                {{0, 1, 2, 3}, {0, 4, 5, 6}});
    RegionSurfaceStats st;
    const auto s = region_surfaces(m, tet_adjacency(m), std::vector<std::int32_t>{3, 3}, {}, &st);
    REQUIRE(s.size() == 1);
    const TopologyReport r = analyze_topology(s[0].mesh);
    CHECK(r.closed_manifold());
    CHECK(r.components == 2);
    CHECK(s[0].mesh.num_points() == 8);
    CHECK(st.nonmanifold_edges == 0);
    CHECK(st.nonmanifold_vertices == 1);
    CHECK(st.vertex_copies == 1);
  }
}

TEST_CASE("bowties inside a Delaunay mesh: the pinched pair and its complement") {
  const TetMesh m = box_mesh(300, 21);
  std::vector<std::int32_t> labels(m.num_tets(), 0);
  SUBCASE("sharing an edge") {
    const auto [t1, t2] = find_pinched_pair(m, 2);
    labels[t1] = labels[t2] = 1;
    RegionSurfaceStats st;
    const auto s = extract_and_check(m, labels, &st);
    const TopologyReport pair = analyze_topology(surface_of(s, 1).mesh);
    CHECK(pair.components == 2);
    CHECK(pair.euler == 4);
    CHECK(surface_of(s, 1).mesh.num_points() == 8);
    // label 0 wraps two cavities touching along the edge: its gluing needed the swap (step 3)
    const TopologyReport rest = analyze_topology(surface_of(s, 0).mesh);
    CHECK(rest.components == 3);  // the box and the two cavities
    CHECK(rest.euler == 6);
    CHECK(st.edge_swaps == 1);
    CHECK(st.nonmanifold_edges == 2);     // the edge, once per surface
    CHECK(st.nonmanifold_vertices == 4);  // its two ends, in both surfaces
    CHECK(st.vertex_copies == 4);
  }
  SUBCASE("sharing a vertex") {
    const auto [t1, t2] = find_pinched_pair(m, 1);
    labels[t1] = labels[t2] = 1;
    RegionSurfaceStats st;
    const auto s = extract_and_check(m, labels, &st);
    CHECK(analyze_topology(surface_of(s, 1).mesh).components == 2);
    CHECK(analyze_topology(surface_of(s, 0).mesh).components == 3);
    CHECK(st.edge_swaps == 0);
    CHECK(st.nonmanifold_edges == 0);
    CHECK(st.nonmanifold_vertices == 2);
    CHECK(st.vertex_copies == 2);
  }
}

TEST_CASE("region_surfaces from mesh.region, and input errors") {
  TetMesh m = box_mesh(500, 2);
  CHECK_THROWS_AS(region_surfaces(m), Error);  // no region labels
  m.region.assign(m.num_tets(), 4);
  RegionSurfaceStats st;
  const auto s = region_surfaces(m, {}, &st);
  REQUIRE(s.size() == 1);
  CHECK(s[0].label == 4);
  CHECK(st.hull_faces == s[0].mesh.num_faces());  // the whole box
  CHECK(analyze_topology(s[0].mesh).euler == 2);
  CHECK(std::abs(signed_volume(s[0].mesh) - 1.0) < 1e-12);
  const TetAdjacency adj = tet_adjacency(m);
  CHECK_THROWS_AS(region_surfaces(m, adj, std::vector<std::int32_t>(3, 0)), Error);
}

TEST_CASE("label_interface_points: the vertices of the faces between labels, normals towards the larger label") {
  // Two tets sharing the face (0, 1, 2) in the plane z = 0: apex 3 above (label 5), 4 below (label 2).
  TetMesh m;
  m.points.push_back({0, 0, 0});
  m.points.push_back({1, 0, 0});
  m.points.push_back({0, 1, 0});
  m.points.push_back({0.2, 0.2, 1});
  m.points.push_back({0.2, 0.2, -1});
  m.tet = {0, 1, 2, 3, 0, 2, 1, 4};
  const TetAdjacency adj = tet_adjacency(m);
  std::vector<std::int32_t> labels{5, 2};
  const LabelInterfacePoints ip = label_interface_points(m, adj, labels);
  REQUIRE(ip.vertex == std::vector<std::uint32_t>{0, 1, 2});
  // The interface as one triangle of point ids, none pinned (one label pair).
  REQUIRE(ip.surface.faces.size() == 3);
  CHECK(std::set<std::uint32_t>(ip.surface.faces.begin(), ip.surface.faces.end()) == std::set<std::uint32_t>{0, 1, 2});
  CHECK(ip.surface.pinned == std::vector<std::uint8_t>{0, 0, 0});
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(ip.points.position[i] == m.points[ip.vertex[i]]);
    CHECK(ip.points.normal[i].z == doctest::Approx(1.0));  // up, into the tet of label 5
  }
  labels = {1, 2};
  const LabelInterfacePoints down = label_interface_points(m, adj, labels);
  for (std::size_t i = 0; i < 3; ++i) CHECK(down.points.normal[i].z == doctest::Approx(-1.0));
  labels = {4, 4};
  CHECK(label_interface_points(m, adj, labels).vertex.empty());
  labels = {4};
  CHECK_THROWS(label_interface_points(m, adj, labels));
}
