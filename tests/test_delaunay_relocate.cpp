// Tests of Triangulation::relocate (src/delaunay/relocate.cpp): local repair against
// rebuild and a fresh construction, threads, degenerate links, moves onto a vertex.
#include <doctest/doctest.h>

#include <random>
#include <vector>

#include "delaunay_test_util.hpp"

using namespace vseg;
using namespace vseg::testing;

TEST_CASE("relocate: local repair and rebuild restore the Delaunay triangulation of the moved points") {
  for (double fraction : {0.02, 0.1, 0.5}) {
    CAPTURE(fraction);
    const Points p = random_points(3000, 47);
    Triangulation local(p), rebuild(p);
    std::mt19937_64 rng(53);
    std::normal_distribution<double> g(0.0, 0.003);
    std::vector<VertexId> ids;
    std::vector<double> pos;
    for (VertexId v = 0; v < local.num_vertices(); ++v)
      if (double(rng() % 1000) < 1000 * fraction) {
        ids.push_back(v);
        for (int c = 0; c < 3; ++c) pos.push_back(local.point(v)[c] + g(rng));
      }
    const RelocateResult a = local.relocate(ids, pos, RelocateMethod::Local);
    const RelocateResult b = rebuild.relocate(ids, pos, RelocateMethod::Rebuild);
    CHECK(a.used == RelocateMethod::Local);
    CHECK(b.used == RelocateMethod::Rebuild);
    require_valid(local, false);
    require_valid(rebuild, false);
    CHECK(tet_set(local) == tet_set(rebuild));
    // and both equal a fresh construction of the moved points
    Points moved(p);
    for (std::size_t i = 0; i < ids.size(); ++i)
      moved.set(local.input_id[ids[i]], {pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]});
    CHECK(tet_set(Triangulation(moved)) == tet_set(local));
  }
}

TEST_CASE("relocate: a 2-thread rebuild gives the 1-thread arrays in reproducible mode") {
  const Points p = random_points(60000, 67);
  Triangulation one, two;
  one.set_threads(1, true);
  two.set_threads(2, true);
  one.insert_points(p);
  two.insert_points(p);
  std::mt19937_64 rng(71);
  std::normal_distribution<double> g(0.0, 0.002);
  std::vector<VertexId> ids;
  std::vector<double> pos;
  for (VertexId v = 0; v < one.num_vertices(); v += 3) {
    ids.push_back(v);
    for (int c = 0; c < 3; ++c) pos.push_back(one.point(v)[c] + g(rng));
  }
  one.relocate(ids, pos, RelocateMethod::Rebuild);
  two.relocate(ids, pos, RelocateMethod::Rebuild);
  CHECK(two.times.deferred > 0);  // the rebuild ran parallel rounds
  require_valid(two, false);
  CHECK(one.tet_v == two.tet_v);
  CHECK(one.tet_adj == two.tet_adj);
}

TEST_CASE("relocate: hull vertices and grid points (degenerate links) stay valid") {
  Points p = grid_points(6);
  Triangulation t(p);
  std::vector<VertexId> ids;
  std::vector<double> pos;
  for (VertexId v = 0; v < t.num_vertices(); v += 7) {
    ids.push_back(v);
    const double* q = t.point(v);
    // an exact grid translation by a quarter cell keeps things degenerate but distinct
    pos.insert(pos.end(), {q[0] + 0.25, q[1], q[2] + 0.5});
  }
  t.relocate(ids, pos, RelocateMethod::Local);
  require_valid(t, true);
  // a move onto another vertex is a duplicate, reported
  const VertexId a = 0, b = 1;
  const double* qb = t.point(b);
  const RelocateResult r = t.relocate({a}, {qb[0], qb[1], qb[2]}, RelocateMethod::Local);
  CHECK(r.duplicates.size() == 1);
  CHECK(!t.is_inserted(a));
  require_valid(t, false);
}
