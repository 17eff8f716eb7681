// Step 4 of the adaptation loop, depth refinement (mesh/depth_refine.hpp): the depth of a
// point in a tet against hand-computed values, the candidates from the walk against those of
// the slow twin (every tet tested for every point), and the deep point of a chord across a
// crease found where a shallow one is not.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "delaunay/triangulation.hpp"
#include "delaunay_test_util.hpp"
#include "mesh/depth_refine.hpp"
#include "mesh/variational.hpp"

using namespace vseg;

namespace {

using testing::random_points;

bool same_points(const Points& a, const Points& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (!(a.x[i] == b.x[i] && a.y[i] == b.y[i] && a.z[i] == b.z[i])) return false;
  return true;
}

}  // namespace

TEST_CASE("depth_in_tet: the distance to the nearest face plane") {
  const double a[3] = {0, 0, 0}, b[3] = {1, 0, 0}, c[3] = {0, 1, 0}, d[3] = {0, 0, 1};
  const double p[3] = {0.1, 0.2, 0.3};  // 0.1 from x = 0; the slanted face: (1 - 0.6) / sqrt 3 = 0.2309
  CHECK(depth_in_tet(a, b, c, d, p) == doctest::Approx(0.1).epsilon(1e-12));
  const double q[3] = {0.3, 0.3, 0.3};  // the slanted face is nearest: 0.1 / sqrt 3
  CHECK(depth_in_tet(a, b, c, d, q) == doctest::Approx(0.1 / std::sqrt(3.0)).epsilon(1e-12));
  const double r = 1 / (3 + std::sqrt(3.0));  // the incentre, at the inradius from every face
  const double in[3] = {r, r, r};
  CHECK(depth_in_tet(a, b, c, d, in) == doctest::Approx(r).epsilon(1e-12));
  CHECK(depth_in_tet(a, b, c, d, a) == 0);
  const double e[3] = {2, 0, 0};  // face (a, b, e) has collinear corners: distance 0
  CHECK(depth_in_tet(a, b, c, e, q) == 0);
}

TEST_CASE("deep_edge_points: the walk's candidates equal the slow twin's, for any hint and thread count") {
  std::mt19937 rng(5);
  Triangulation tri;
  tri.insert_points(testing::cube_corners_and_random(20, 150, 1, rng));
  const Points edge_points = random_points(3000, 0.01, 19.99, rng);
  Points extra = random_points(200, 0.01, 19.99, rng);
  extra.push_back({25, 5, 5});  // outside the hull: in no finite tet
  EdgeNearest en;
  update_edge_nearest(tri, edge_points, en, 1);
  for (double depth : {0.2, 0.5}) {
    CAPTURE(depth);
    const DepthCandidates ref = deep_edge_points_reference(tri, edge_points, extra, depth);
    CHECK(ref.points.size() > 5);            // some tets give a candidate ...
    CHECK(ref.located == edge_points.size() + extra.size() - 1);
    for (int threads : {1, 2}) {
      const DepthCandidates with_hints = deep_edge_points(tri, edge_points, &en.near, extra, depth, threads);
      const DepthCandidates walk_only = deep_edge_points(tri, edge_points, nullptr, extra, depth, threads);
      CHECK(same_points(with_hints.points, ref.points));
      CHECK(same_points(walk_only.points, ref.points));
      CHECK(with_hints.located == ref.located);
      CHECK(with_hints.max_depth == ref.max_depth);
    }
    // ... each the deepest of its tet and deeper than the tolerance
    for (std::size_t i = 0; i < ref.points.size(); ++i) {
      const double q[3] = {ref.points.x[i], ref.points.y[i], ref.points.z[i]};
      const TetId t = tri.locate(q);
      const VertexId* v = &tri.tet_v[4 * std::size_t(t)];
      CHECK(depth_in_tet(tri.point(v[0]), tri.point(v[1]), tri.point(v[2]), tri.point(v[3]), q) > depth);
    }
  }
}

TEST_CASE("deep_edge_points: a chord across a crease holds the crease's points deep inside") {
  // A tet with three corners on the two faces of a 90-degree crease along the z axis (the
  // faces x = 0, y <= 0 and y = 0, x <= 0 of the quadrant x, y <= 0) and the fourth off them:
  // the crease's points lie ~1.4 inside it, the faces' points near its chord face.
  Triangulation tri;
  Points v;
  v.push_back({-4, 0, -2});  // on the face y = 0
  v.push_back({0, -4, -2});  // on the face x = 0
  v.push_back({-2, -2, 4});  // on neither: the chord's third corner ...
  v.push_back({2, 2, 0});    // ... and the one beyond the crease
  tri.insert_points(v);
  REQUIRE(tri.num_tets() == 1);
  Points crease, shallow;
  crease.push_back({-0.05, -0.05, 0});
  shallow.push_back({-1.9, -0.05, 0});
  const DepthCandidates deep = deep_edge_points(tri, crease, nullptr, Points{}, 0.5);
  CHECK(deep.points.size() == 1);
  CHECK(deep.max_depth > 0.5);
  const DepthCandidates none = deep_edge_points(tri, shallow, nullptr, Points{}, 0.5);
  CHECK(none.points.size() == 0);
  CHECK(none.located == 1);
}
