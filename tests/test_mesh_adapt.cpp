// Tests of src/mesh/adapt (the first version of the iterative adaptation, thesis §5.2) on
// small solid phantoms: after the loop the triangulation is valid Delaunay, its tets
// tessellate the image box exactly, no tet is inverted, the mesh grew, and the boundary
// vertices lie closer to the image edges than those of the initial triangulation.
#include <doctest/doctest.h>

#include "mesh_scene.hpp"

#include <cmath>
#include <limits>

#include "core/memory.hpp"
#include "core/report.hpp"
#include "delaunay/quality.hpp"
#include "delaunay/validate.hpp"
#include "mesh/adapt.hpp"
#include "volume/canny3d.hpp"
#include "volume/phantom_solids.hpp"
#include "volume/sizing.hpp"
#include "volume/susan3d.hpp"

using namespace vseg;

namespace {

using test::Scene;
using test::solid_scene;

// Sum of the tet volumes and the count of tets with volume <= 0.
std::pair<double, std::size_t> volume_and_inverted(const TetMesh& m) {
  const TetMeshQuality q = tet_mesh_quality(m);
  double sum = 0;
  std::size_t bad = 0;
  for (double v : q.volume) sum += v, bad += v <= 0;
  return {sum, bad};
}

}  // namespace

TEST_CASE("adapt_mesh: on a box and a sphere the mesh stays a valid Delaunay tessellation of the image box") {
  for (SolidKind kind : {SolidKind::box, SolidKind::sphere}) {
    CAPTURE(solid_name(kind));
    const Scene s = solid_scene(kind, 32, 1.0, 6.0);
    MeshParams p;
    p.L_min = 1.0;
    p.T_avg = 6.0;
    p.iterations = 3;
    const AdaptResult r = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 2);
    REQUIRE(!r.iterations.empty());
    const ValidationReport v = validate(r.tri);
    CHECK_MESSAGE(v.ok(), v.summary());
    const TetMesh m = r.tri.to_tet_mesh();
    const auto [volume, inverted] = volume_and_inverted(m);
    const double box = 31.0 * 31.0 * 31.0;  // voxel centres 0..31 mm
    CHECK(std::fabs(volume - box) <= 1e-9 * box);
    CHECK(inverted == 0);
    CHECK(r.tri.num_inserted() > r.initial_vertices);
    const AdaptIteration& last = r.iterations.back();
    CHECK(last.vertices == r.tri.num_inserted());
    CHECK(last.boundary_distance_mm < 0.5);  // within half a voxel of the detected surface
  }
}

TEST_CASE("adapt_mesh: the result is the same for 1 and 2 threads, and max_vertices grows the mesh to it") {
  const Scene s = solid_scene(SolidKind::cone, 28, 1.0, 6.0);
  MeshParams p;
  p.L_min = 1.0;
  p.T_avg = 6.0;
  p.iterations = 2;
  const AdaptResult one = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 1);
  const AdaptResult two = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 2);
  CHECK(one.tri.xyz == two.tri.xyz);
  CHECK(one.tri.tet_v == two.tri.tet_v);
  CHECK(one.stop != "max_vertices");  // without a target: the sizing field decides
  CHECK(one.growth.target == 0);
  // A target (growth, tests/test_mesh_growth.cpp): the final count within 10% of it.
  p.max_vertices = 3 * one.tri.num_inserted() / 2;
  const AdaptResult grown = adapt_mesh(s.cs.h, s.edges, s.corners.corners, p, 2);
  CHECK(grown.stop == "max_vertices");
  CHECK(double(grown.tri.num_inserted()) >= 0.9 * double(p.max_vertices));
  CHECK(double(grown.tri.num_inserted()) <= 1.1 * double(p.max_vertices));
}

TEST_CASE("sizing_vertex_estimate and check_mesh_budget: the integral of max(h, L_min)^-3, refused over the ceiling") {
  Grid g;
  g.dims = {10, 10, 10};
  g.spacing = {1, 1, 2};  // 2 mm^3 voxels
  Volume<float> h(g, 2.0f);
  CHECK(sizing_vertex_estimate(h, 1.0) == doctest::Approx(1000 * 2.0 / 8));
  CHECK(sizing_vertex_estimate(h, 4.0) == doctest::Approx(1000 * 2.0 / 64));  // L_min is the floor
  h.data[0] = std::numeric_limits<float>::quiet_NaN();                         // no field: nothing
  h.data[1] = std::numeric_limits<float>::infinity();                          // no vertex asked for
  CHECK(sizing_vertex_estimate(h, 1.0) == doctest::Approx(998 * 2.0 / 8));
  const std::uint64_t before = memory_ceiling();
  set_memory_ceiling(std::uint64_t(1) << 30);  // 1 GiB: about 715k vertices at 1500 bytes
  CHECK_NOTHROW(check_mesh_budget(7e5, "sizing field", "raise L_min"));
  CHECK_THROWS_WITH(check_mesh_budget(8e5, "sizing field", "raise L_min"),
                    doctest::Contains("sizing field: about 8e+05 vertices"));
  set_memory_ceiling(0);  // no ceiling: never refused
  CHECK_NOTHROW(check_mesh_budget(1e15, "sizing field", "raise L_min"));
  set_memory_ceiling(before);
}
