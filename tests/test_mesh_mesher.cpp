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
    // the first round by hand: the adaptation, then the sliver removal
    TetMesh first = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 1).tri.to_tet_mesh();
    remove_slivers(first, s.image.grid(), s.edges);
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
