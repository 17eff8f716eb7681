// The edge points' nearest vertices kept across insertions (update_edge_nearest,
// mesh/variational.hpp) against the brute-force nearest over all inserted vertices (its slow
// twin), and the variational step and the boundary refinement given those nearest vertices
// against the same without them.
#include <doctest/doctest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "delaunay/triangulation.hpp"
#include "delaunay_test_util.hpp"
#include "mesh/variational.hpp"
#include "spatial/kdtree.hpp"

using namespace vseg;

namespace {

using testing::random_points;

// Slow twin: every edge point against every inserted vertex, (d2, id) lexicographic.
std::vector<Neighbor> brute(const Triangulation& tri, const Points& edge_points) {
  std::vector<VertexId> ids;
  const Points v = inserted_points(tri, ids);
  std::vector<Neighbor> out(edge_points.size());
  for (std::size_t i = 0; i < edge_points.size(); ++i) {
    const Neighbor n = brute_nearest(v, edge_points[i]);
    out[i] = {PointId(ids[n.id]), n.d2};
  }
  return out;
}

std::size_t mismatches(const std::vector<Neighbor>& a, const std::vector<Neighbor>& b) {
  if (a.size() != b.size()) return a.size() + b.size();
  std::size_t bad = 0;
  for (std::size_t i = 0; i < a.size(); ++i) bad += !(a[i].id == b[i].id && a[i].d2 == b[i].d2);
  return bad;
}

}  // namespace

TEST_CASE("update_edge_nearest: equal to the brute-force nearest after insertions, moves and ties") {
  std::mt19937 rng(17);
  Triangulation tri;
  // A box of 8 corners and random interior points.
  const Points init = testing::cube_corners_and_random(10, 300, 0.5, rng);
  tri.insert_points(init);
  Points edge_points = random_points(2000, 0, 10, rng);
  // Ties: edge points at the same distance from two vertices (the midpoint of two inserted
  // points), and edge points on vertices.
  edge_points.push_back(0.5 * (init[9] + init[10]));
  edge_points.push_back(init[12]);
  EdgeNearest en;
  update_edge_nearest(tri, edge_points, en, 2);
  REQUIRE(en.valid);
  CHECK(mismatches(en.near, brute(tri, edge_points)) == 0);
  for (int round = 0; round < 3; ++round) {
    CAPTURE(round);
    // A few vertices (the incremental path), among them one at the tie midpoint's mirror.
    Points add = random_points(20, 0.5, 9.5, rng);
    add.push_back(edge_points[edge_points.size() - 2] + Vec3{0.0, 0.0, 0.0} + (init[10] - init[9]));
    tri.insert_points(add);
    update_edge_nearest(tri, edge_points, en, round % 2 ? 1 : 2);
    CHECK(mismatches(en.near, brute(tri, edge_points)) == 0);
  }
  // Many vertices at once (more than a quarter: the full query).
  tri.insert_points(random_points(400, 0.5, 9.5, rng));
  update_edge_nearest(tri, edge_points, en, 2);
  CHECK(mismatches(en.near, brute(tri, edge_points)) == 0);
  // Nothing added: unchanged and still right.
  update_edge_nearest(tri, edge_points, en, 2);
  CHECK(mismatches(en.near, brute(tri, edge_points)) == 0);
  // Vertices moved: the caller invalidates, the next update queries all.
  std::vector<VertexId> ids;
  std::vector<double> to;
  for (VertexId v = 20; v < 60; ++v)
    if (tri.is_inserted(v)) {
      const double* p = tri.point(v);
      ids.push_back(v);
      to.insert(to.end(), {p[0] + 0.05, p[1] - 0.03, p[2] + 0.02});
    }
  tri.relocate(ids, to);
  en.valid = false;
  update_edge_nearest(tri, edge_points, en, 2);
  CHECK(mismatches(en.near, brute(tri, edge_points)) == 0);
}

TEST_CASE("variational_targets and boundary_refinement_points: the edge points' nearest vertices given or queried, the same") {
  std::mt19937 rng(29);
  Triangulation tri;
  Points init;
  for (int c = 0; c < 8; ++c) init.push_back({c & 1 ? 12.0 : 0.0, c & 2 ? 12.0 : 0.0, c & 4 ? 12.0 : 0.0});
  const Points inner = random_points(400, 0.5, 11.5, rng);
  for (std::size_t i = 0; i < inner.size(); ++i) init.push_back(inner[i]);
  tri.insert_points(init);
  Grid g;
  g.dims = {13, 13, 13};
  Volume<float> hv(g, 2.0f);
  const SizingSampler h(hv);
  const Points edge_points = random_points(1500, 0, 12, rng);
  Volume<std::uint8_t> mask(g, 0);
  for (std::size_t n = 0; n < mask.data.size(); n += 7) mask.data[n] = 1;
  for (bool with_corners : {false, true}) {
    CAPTURE(with_corners);
    const Points corners = with_corners ? random_points(5, 1, 11, rng) : Points{};
    std::vector<Neighbor> nearest;
    const RefinementCandidates a = boundary_refinement_points(tri, edge_points, mask, 1e300, 2, &nearest);
    CHECK(mismatches(nearest, brute(tri, edge_points)) == 0);
    const RefinementCandidates b = boundary_refinement_points(tri, edge_points, mask, 1e300, 2);
    CHECK(a.vertex == b.vertex);
    CHECK(a.distance == b.distance);
    const VariationalTargets t0 = variational_targets(tri, h, edge_points, corners, {}, 2);
    const VariationalTargets t1 = variational_targets(tri, h, edge_points, corners, {}, 2, &nearest);
    CHECK(t0.xyz == t1.xyz);
    CHECK(t0.role == t1.role);
  }
}
