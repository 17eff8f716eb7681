// Tests of run_mesher (src/mesh/mesher): the adaptation and the sliver removal in one call;
// the vertex target judged on the final mesh (one round when it is within +-10 %, else a
// second whose result is no farther from the target), deterministic for 1 and 2 threads, the
// box tessellated.
#include <doctest/doctest.h>

#include "mesh_scene.hpp"

#include <cmath>

#include "core/report.hpp"
#include "delaunay/quality.hpp"
#include "mesh/mesher.hpp"
#include "volume/canny3d.hpp"
#include "volume/phantom_solids.hpp"
#include "volume/sizing.hpp"
#include "volume/susan3d.hpp"

using namespace vseg;

namespace {

test::Scene sphere_scene() { return test::solid_scene(SolidKind::sphere, 32, 1.0, 6.0); }

double box_volume(const Grid& g) {
  return double(g.dims[0] - 1) * double(g.dims[1] - 1) * double(g.dims[2] - 1);
}

}  // namespace

TEST_CASE("run_mesher: the final mesh tessellates the box, meets the vertex target, and is thread-count independent") {
  const test::Scene s = sphere_scene();
  MeshParams p;
  p.L_min = 1;
  p.T_avg = 6;
  p.iterations = 3;
  const MesherResult free_run = run_mesher(nullptr, s.image.grid(), s.cs.h, s.edges, s.corners.corners, p, 1);
  CHECK(free_run.rounds == 1);
  const std::size_t n0 = free_run.mesh.num_points();
  REQUIRE(n0 > 100);
  for (const std::uint64_t target : {std::uint64_t(n0 / 3), std::uint64_t(n0 / 2), std::uint64_t(2 * n0)}) {
    CAPTURE(target);
    p.max_vertices = target;
    const MesherResult a = run_mesher(nullptr, s.image.grid(), s.cs.h, s.edges, s.corners.corners, p, 1);
    const MesherResult b = run_mesher(nullptr, s.image.grid(), s.cs.h, s.edges, s.corners.corners, p, 2);
    CHECK(a.mesh.tet == b.mesh.tet);
    CHECK(a.mesh.points.x == b.mesh.points.x);
    CHECK(a.rounds == b.rounds);
    const auto miss = [&](std::size_t n) { return std::fabs(double(n) - double(target)) / double(target); };
    MESSAGE("target ", target, ": ", a.mesh.num_points(), " vertices in ", a.rounds, " round(s)");
    // the first round by hand: the adaptation, then the sliver removal, whose insertions
    // stop at 9% above the target
    TetMesh first = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 1).tri.to_tet_mesh();
    const std::size_t adapted = first.num_points();
    ImproveParams ip;
    ip.max_vertices = std::size_t(std::floor(1.09 * double(target)));
    remove_slivers(first, s.image.grid(), s.edges, ip);
    CHECK(first.num_points() <= std::max(adapted, ip.max_vertices));
    if (miss(first.num_points()) <= 0.1) {
      CHECK(a.rounds == 1);  // on target: no second round
      CHECK(a.mesh.tet == first.tet);
    } else {
      CHECK(a.rounds == 2);  // a second round, and the result no farther from the target
      CHECK(miss(a.mesh.num_points()) <= miss(first.num_points()));
    }
    const TetMeshQuality q = tet_mesh_quality(a.mesh);
    double v = 0;
    for (double x : q.volume) {
      CHECK(x > 0);
      v += x;
    }
    CHECK(v == doctest::Approx(box_volume(s.image.grid())).epsilon(1e-12));
  }
}

TEST_CASE("run_mesher: on an oblique grid the mesh is made in the grid's frame: the tilted box covered, no flat tets on its faces") {
  // The sphere scene's grid tilted by 8 degrees about x (a gantry tilt) and moved.
  test::Scene s = sphere_scene();
  Grid g = s.image.grid();
  const double a = 8 * 3.14159265358979323846 / 180;
  g.direction = Mat3::identity();
  g.direction(1, 1) = std::cos(a), g.direction(1, 2) = -std::sin(a);
  g.direction(2, 1) = std::sin(a), g.direction(2, 2) = std::cos(a);
  g.origin = {-7, 3, 11};
  // the same voxels on the tilted grid: positions, normals and corners rotated with it
  const Grid axis = s.image.grid();
  for (std::size_t i = 0; i < s.edges.position.size(); ++i) {
    s.edges.position.set(i, g.index_to_world(axis.world_to_index(s.edges.position[i])));
    s.edges.normal.set(i, g.direction * s.edges.normal[i]);
  }
  for (std::size_t i = 0; i < s.corners.corners.size(); ++i)
    s.corners.corners.set(i, g.index_to_world(axis.world_to_index(s.corners.corners[i])));
  static_cast<Grid&>(s.cs.h) = g;
  static_cast<Grid&>(s.edges.edges) = g;
  MeshParams p;
  p.L_min = 1;
  p.T_avg = 6;
  p.iterations = 3;
  const MesherResult r = run_mesher(nullptr, g, s.cs.h, s.edges, s.corners.corners, p, 1);
  const TetMeshQuality q = tet_mesh_quality(r.mesh);
  double v = 0, worst = 180;
  for (std::size_t t = 0; t < q.volume.size(); ++t) {
    CHECK(q.volume[t] > 0);
    v += q.volume[t];
    worst = std::min(worst, q.min_dihedral[t]);
  }
  CHECK(v == doctest::Approx(box_volume(g)).epsilon(1e-9));
  CHECK(worst > 5);  // flat tets in the faces would have ~0
  // every mesh point inside the tilted box (index space), up to rounding
  for (std::size_t i = 0; i < r.mesh.num_points(); ++i) {
    const Vec3 q3 = g.world_to_index(r.mesh.points[i]);
    for (int k = 0; k < 3; ++k) {
      CHECK(q3[k] >= -1e-9);
      CHECK(q3[k] <= double(g.dims[std::size_t(k)] - 1) + 1e-9);
    }
  }
}
