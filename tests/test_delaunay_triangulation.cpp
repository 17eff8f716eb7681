// Tests of Triangulation (src/delaunay): validity on generic and degenerate families,
// duplicates, batches, canonical numbering, several threads, input checks, queries, and
// the validators themselves.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "delaunay/predicates.hpp"
#include "delaunay_test_util.hpp"

using namespace vseg;
using namespace vseg::testing;

namespace {

// 6 x the volume of the finite tets, exactly, for integer input.
i128 six_volume(const Triangulation& t) {
  i128 v = 0;
  for (TetId i = 0; i < t.num_slots(); ++i)
    if (t.is_live(i) && !t.is_ghost(i))
      v += orient_i128(t.point(t.tet_v[4 * i]), t.point(t.tet_v[4 * i + 1]), t.point(t.tet_v[4 * i + 2]),
                       t.point(t.tet_v[4 * i + 3]));
  return v;
}

}  // namespace

TEST_CASE("triangulation: uniform random points are fully valid (several seeds, 1k-50k)") {
  for (auto [n, seed] : {std::pair<std::size_t, std::uint64_t>{1000, 1}, {1000, 2}, {10000, 3}, {50000, 4}}) {
    CAPTURE(n);
    CAPTURE(seed);
    const Points p = random_points(n, seed);
    Triangulation t(p);
    CHECK(t.num_inserted() == n);
    CHECK(t.duplicates().empty());
    require_valid(t, n <= 1000);
    // uniform points in a cube: about 6.5-6.8 tets per point
    CHECK(double(t.num_tets()) / double(n) > 6.0);
    CHECK(double(t.num_tets()) / double(n) < 7.0);
  }
}

TEST_CASE("triangulation: integer grid 20^3 (every cube cospherical) is valid, no flat tet") {
  const Points p = grid_points(20);
  Triangulation t(p);
  CHECK(t.num_inserted() == p.size());
  require_valid(t, false);  // check_orientation rejects flat tets
  CHECK(six_volume(t) == i128(6) * 19 * 19 * 19);
  Triangulation small(grid_points(5));
  require_valid(small, true);
}

TEST_CASE("triangulation: sum of tet volumes equals the hull volume exactly (integer input)") {
  std::mt19937_64 rng(17);
  std::uniform_int_distribution<int> u(0, 10);
  Points p;
  for (int i = 0; i < 8; ++i) p.push_back({double(10 * (i & 1)), double(10 * ((i >> 1) & 1)), double(10 * (i >> 2))});
  for (int i = 0; i < 400; ++i) p.push_back({double(u(rng)), double(u(rng)), double(u(rng))});
  Triangulation t(p);
  require_valid(t, true);
  CHECK(six_volume(t) == 6000);  // the hull is the box [0,10]^3
  // And for a random integer cloud: the volume enclosed by the hull triangles (divergence
  // theorem, sum of det(a, b, c) / 6) equals the volume of the tets.
  Points q;
  std::uniform_int_distribution<int> w(-50, 50);
  for (int i = 0; i < 300; ++i) q.push_back({double(w(rng)), double(w(rng)), double(w(rng))});
  Triangulation s(q);
  require_valid(s, true);
  const std::vector<VertexId> hull = s.hull_faces();
  const double origin[3] = {0, 0, 0};
  i128 hv = 0;
  for (std::size_t f = 0; f < hull.size(); f += 3)
    hv += orient_i128(origin, s.point(hull[f]), s.point(hull[f + 1]), s.point(hull[f + 2]));
  CHECK(hv == six_volume(s));
  CHECK(hv > 0);
}

TEST_CASE("triangulation: points on a sphere (exactly cospherical integer points) plus centre") {
  Points p;
  const int R2 = 1105;  // 5 * 13 * 17: many representations as a sum of three squares
  for (int x = -33; x <= 33; ++x)
    for (int y = -33; y <= 33; ++y)
      for (int z = -33; z <= 33; ++z)
        if (x * x + y * y + z * z == R2) p.push_back({double(x), double(y), double(z)});
  REQUIRE(p.size() > 150);
  Triangulation hull_only(p);
  require_valid(hull_only, true);
  // The centre as a batch of its own: its cavity is every tet, with all points as corners,
  // more than fill_cavity's dense table takes (the sorted fallback links the new tets).
  const std::uint64_t large = hull_only.times.large_cavities;
  hull_only.insert_points(std::vector<double>{0, 0, 0});
  CHECK(hull_only.times.large_cavities == large + 1);
  require_valid(hull_only, true);
  p.push_back({0, 0, 0});
  Triangulation t(p);
  require_valid(t, true);
  // With the centre inside, every tet has the centre as a corner (all others on the sphere).
  for (TetId i = 0; i < t.num_slots(); ++i) {
    if (!t.is_live(i) || t.is_ghost(i)) continue;
    bool has_centre = false;
    for (int k = 0; k < 4; ++k) {
      const double* q = t.point(t.tet_v[4 * i + k]);
      has_centre |= q[0] == 0 && q[1] == 0 && q[2] == 0;
    }
    CHECK(has_centre);
  }
}

TEST_CASE("triangulation: points on a few planes and collinear runs") {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(0, 1);
  Points p;
  for (int i = 0; i < 600; ++i) {
    const double a = u(rng), b = u(rng);
    switch (i % 3) {
      case 0: p.push_back({a, b, 0.0}); break;
      case 1: p.push_back({a, b, 1.0}); break;
      default: p.push_back({0.5, a, b}); break;
    }
  }
  for (int line = 0; line < 5; ++line)
    for (int k = 0; k < 40; ++k) p.push_back({0.125 * k / 8.0, 0.25 * line + 0.0625 * k / 8.0, 0.5});
  for (int k = 0; k < 50; ++k) p.push_back({double(k) / 64.0, double(k) / 32.0, double(k) / 128.0});
  Triangulation t(p);
  CHECK(t.num_inserted() == p.size());
  require_valid(t, true);
}

TEST_CASE("triangulation: grid perturbed by one ulp is valid and matches the brute-force oracle") {
  std::mt19937_64 rng(29);
  Points p = grid_points(7);
  for (std::size_t i = 0; i < p.size(); ++i) {
    double* c[3] = {&p.x[i], &p.y[i], &p.z[i]};
    for (double* v : c) {
      *v += 1.0;  // keep clear of 0, whose one-ulp neighbours are denormal (outside the exact range)
      const unsigned r = unsigned(rng() % 3);
      if (r == 1) *v = std::nextafter(*v, 1e9);
      if (r == 2) *v = std::nextafter(*v, -1e9);
    }
  }
  Triangulation t(p);
  require_valid(t, true);
}

TEST_CASE("triangulation: duplicates are reported and never inserted twice") {
  Points p = random_points(3000, 31);
  const std::size_t unique = p.size();
  for (std::size_t i = 0; i < 500; ++i) p.push_back(p[(i * 7) % unique]);
  p.push_back(p[0]);
  Triangulation t(p);
  CHECK(t.num_inserted() == unique);
  CHECK(t.duplicates().size() == 501);
  std::set<std::uint32_t> dup_inputs;
  for (const Duplicate& d : t.duplicates()) {
    CHECK(!t.is_inserted(d.vertex));
    CHECK(t.is_inserted(d.existing));
    for (int c = 0; c < 3; ++c) CHECK(t.point(d.vertex)[c] == t.point(d.existing)[c]);
    CHECK(t.vertex_of_input[d.input] == d.existing);
    dup_inputs.insert(d.input);
  }
  CHECK(dup_inputs.size() == 501);
  for (std::uint32_t i = 0; i < p.size(); ++i) {
    const double* q = t.point(t.vertex_of_input[i]);
    CHECK((q[0] == p.x[i] && q[1] == p.y[i] && q[2] == p.z[i]));
  }
  require_valid(t, false);
  // A batch made only of existing points changes nothing.
  const std::size_t tets = t.num_tets();
  Points again;
  for (std::size_t i = 0; i < 100; ++i) again.push_back(p[i]);
  CHECK(t.insert_points(again).size() == 100);
  CHECK(t.num_tets() == tets);
}

TEST_CASE("triangulation: batch insertion gives the same tet set as bulk construction") {
  SUBCASE("random points") {
    const Points p = random_points(6000, 37);
    Triangulation bulk(p);
    Triangulation batched;
    for (std::size_t b = 0; b < 4; ++b) {
      Points part;
      for (std::size_t i = b * 1500; i < (b + 1) * 1500; ++i) part.push_back(p[i]);
      batched.insert_points(part);
    }
    require_valid(batched, false);
    CHECK(tet_set(bulk) == tet_set(batched));
  }
  SUBCASE("integer grid: the symbolic perturbation does not depend on insertion order") {
    const Points p = grid_points(9);
    Triangulation bulk(p);
    Triangulation batched;
    // interleaved batches: every third point
    for (int b = 0; b < 3; ++b) {
      // keep input ids aligned with bulk: pass the points in input order, batch by batch
      Points part;
      for (std::size_t i = std::size_t(b) * p.size() / 3; i < std::size_t(b + 1) * p.size() / 3; ++i)
        part.push_back(p[i]);
      batched.insert_points(part);
    }
    require_valid(batched, false);
    CHECK(tet_set(bulk) == tet_set(batched));
  }
}

TEST_CASE("canonicalize: a valid triangulation whose arrays depend only on the tet set") {
  const Points p = random_points(3000, 41);
  Triangulation a(p);
  Triangulation b(p);
  // Another slot history, same vertex ids: remove and re-insert 50 vertices in place.
  std::vector<VertexId> ids;
  std::vector<double> same;
  for (VertexId v = 0; v < 3000; v += 60) {
    ids.push_back(v);
    for (int c = 0; c < 3; ++c) same.push_back(b.point(v)[c]);
  }
  b.relocate(ids, same, RelocateMethod::Local);
  const auto set_before = tet_set(a);
  CHECK(a.tet_v != b.tet_v);  // different histories, different slot numbering
  a.canonicalize();
  b.canonicalize();
  require_valid(a, false);
  CHECK(tet_set(a) == set_before);
  CHECK(a.tet_v == b.tet_v);
  CHECK(a.tet_adj == b.tet_adj);
  CHECK(a.num_slots() == a.num_tets() + a.num_ghost_tets());  // free slots dropped
  for (TetId t = 0; t < a.num_slots(); ++t) {  // the canonical rotation, sorted
    const VertexId* v = &a.tet_v[4 * t];
    CHECK_MESSAGE(v[0] > v[1], t);
    if (a.is_ghost(t)) {
      CHECK(v[0] > v[2]);
    } else {
      CHECK(v[1] > std::max(v[2], v[3]));
    }
    if (t > 0) CHECK(!std::lexicographical_compare(v, v + 4, v - 4, v));
  }
  const auto copy = a.tet_v;
  a.canonicalize();
  CHECK(a.tet_v == copy);  // idempotent
}

TEST_CASE("triangulation: 2-thread construction gives the 1-thread arrays in reproducible mode") {
  // 70k points: the last two BRIO rounds (17k, 35k points) are inserted in parallel.
  for (int family = 0; family < 3; ++family) {
    CAPTURE(family);
    Points p = family == 1 ? grid_points(42) : random_points(70000, 43);  // grid: 74,088 points
    if (family == 2)  // every 20th point repeated later: duplicates found by both threads
      for (std::size_t i = 0; i < 70000; i += 20) p.push_back(p[i]);
    Triangulation one, two;
    one.set_threads(1, true);
    two.set_threads(2, true);
    one.insert_points(p);
    two.insert_points(p);
    CHECK(two.times.deferred > 0);                 // some cavities met the other slab
    CHECK(two.times.deferred < p.size() / 2);      // but most points went in parallel
    require_valid(two, false);
    auto dup_set = [](const Triangulation& t) {
      std::set<std::pair<std::uint32_t, std::uint32_t>> d;
      for (const Duplicate& x : t.duplicates()) d.insert({x.input, t.input_id[x.existing]});
      return d;
    };
    CHECK(dup_set(one) == dup_set(two));
    CHECK(two.duplicates().size() == (family == 2 ? 3500u : 0u));
    CHECK(one.vertex_of_input == two.vertex_of_input);
    CHECK(one.tet_v == two.tet_v);
    CHECK(one.tet_adj == two.tet_adj);
    CHECK(one.vertex_tet == two.vertex_tet);
    // A further batch into the parallel-built triangulation, also in parallel.
    Points more = random_points(40000, 44);
    if (family == 1)
      for (std::size_t i = 0; i < more.size(); ++i) more.x[i] = more.x[i] * 41, more.y[i] *= 41, more.z[i] *= 41;
    one.insert_points(more);
    two.insert_points(more);
    require_valid(two, false);
    CHECK(one.tet_v == two.tet_v);
  }
}

TEST_CASE("triangulation: coordinates outside the exact range are rejected") {
  Points p = random_points(10, 61);
  p.x[3] = 1e-200;
  CHECK_THROWS_WITH_AS(Triangulation{p}, doctest::Contains("point 3"), Error);
  p.x[3] = 0.0;  // zero is fine
  CHECK_NOTHROW(Triangulation{p});
  p.y[4] = 1e120;
  CHECK_THROWS_AS(Triangulation{p}, Error);
}

TEST_CASE("triangulation: all points coplanar is an error naming the problem") {
  Points p;
  for (int i = 0; i < 50; ++i) p.push_back({double(i % 7), double(i / 7), 2.0});
  CHECK_THROWS_WITH_AS(Triangulation{p}, doctest::Contains("coplanar"), Error);
  p.z.pop_back();
  CHECK_THROWS_WITH_AS(Triangulation{p}, doctest::Contains("differ in length"), Error);
}

TEST_CASE("triangulation: incident tets, 1-ring, edges, hull faces and TetMesh export agree") {
  const Points p = random_points(2000, 41);
  Triangulation t(p);
  const auto edges = t.edges();
  std::size_t ring_sum = 0, incident_sum = 0;
  for (VertexId v = 0; v < t.num_vertices(); ++v) {
    const auto ring = t.vertex_ring(v);
    ring_sum += ring.size();
    for (VertexId u : ring) {
      const auto e = std::minmax(u, v);
      CHECK(std::binary_search(edges.begin(), edges.end(), std::make_pair(e.first, e.second)));
    }
    for (TetId i : t.incident_tets(v)) {
      bool has = false;
      for (int k = 0; k < 4; ++k) has |= t.tet_v[4 * i + k] == v;
      CHECK(has);
      incident_sum += !t.is_ghost(i);
    }
  }
  CHECK(ring_sum == 2 * edges.size());
  CHECK(incident_sum == 4 * t.num_tets());
  CHECK(t.hull_faces().size() == 3 * t.num_ghost_tets());
  std::vector<VertexId> map;
  const TetMesh mesh = t.to_tet_mesh(&map);
  CHECK(mesh.num_tets() == t.num_tets());
  CHECK(mesh.num_points() == 2000);
  CHECK(map.size() == 2000);
  for (std::size_t i = 0; i < mesh.num_tets(); ++i) {
    const double a[3] = {mesh.points.x[mesh.tet[4 * i]], mesh.points.y[mesh.tet[4 * i]], mesh.points.z[mesh.tet[4 * i]]};
    const double b[3] = {mesh.points.x[mesh.tet[4 * i + 1]], mesh.points.y[mesh.tet[4 * i + 1]],
                         mesh.points.z[mesh.tet[4 * i + 1]]};
    const double c[3] = {mesh.points.x[mesh.tet[4 * i + 2]], mesh.points.y[mesh.tet[4 * i + 2]],
                         mesh.points.z[mesh.tet[4 * i + 2]]};
    const double d[3] = {mesh.points.x[mesh.tet[4 * i + 3]], mesh.points.y[mesh.tet[4 * i + 3]],
                         mesh.points.z[mesh.tet[4 * i + 3]]};
    REQUIRE(orient3d(a, b, c, d) > 0);
  }
}

TEST_CASE("validators: a corrupted triangulation is rejected") {
  Triangulation t(random_points(500, 43));
  REQUIRE(validate(t).ok());
  TetId i = 0;
  while (t.is_ghost(i)) ++i;
  SUBCASE("swapped corners (negative orientation)") {
    std::swap(t.tet_v[4 * i], t.tet_v[4 * i + 1]);
    CHECK(!check_orientation(t).ok());
    CHECK(!check_combinatorics(t).ok());  // the neighbours now see other triangles
  }
  SUBCASE("broken adjacency") {
    t.tet_adj[4 * i] = t.tet_adj[4 * i + 1];
    CHECK(!check_combinatorics(t).ok());
  }
  SUBCASE("a vertex moved inside a circumsphere") {
    // Move a vertex a little: the combinatorics stay valid, Delaunay or orientation breaks.
    std::mt19937_64 rng(3);
    bool broke = false;
    for (int it = 0; it < 50 && !broke; ++it) {
      const VertexId v = VertexId(rng() % t.num_vertices());
      for (int c = 0; c < 3; ++c) t.xyz[3 * v + c] += 0.05;
      broke = !check_delaunay(t).ok() || !check_orientation(t).ok();
    }
    CHECK(broke);
  }
}
