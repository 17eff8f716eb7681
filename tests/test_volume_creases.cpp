// Crease points (volume/creases.hpp): on the crease lines of a box sampled exactly, none on a
// plane, a sphere or a thin plate, the same for any thread count; on a partial-volume box
// through the pipeline's image stages, within a hundredth of a voxel of its edges; and the
// mesher keeps the vertices it puts on them.
#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "mesh/mesher.hpp"
#include "volume/creases.hpp"
#include "volume/phantom_solids.hpp"
#include "vseg/stages.hpp"

using namespace vseg;

namespace {

Grid grid_n(std::int64_t n) {  // 1 mm voxels, the box [0, n - 1]^3
  Grid g;
  g.dims = {n, n, n};
  return g;
}

// Edge points of the faces of the box [lo, hi] on a 1 mm lattice offset by 0.5 (voxel-like),
// exact positions, outward normals; `tilt` leans the normals of points within 1.5 mm of an
// edge of the box towards the other face (as the image's gradients do there).
CannyResult box_edges(Vec3 lo, Vec3 hi, double tilt) {
  CannyResult e;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (double a = lo[u] + 0.5; a < hi[u]; a += 1)
        for (double b = lo[v] + 0.5; b < hi[v]; b += 1) {
          Vec3 p{0, 0, 0}, n{0, 0, 0};
          p[axis] = side ? hi[axis] : lo[axis];
          p[u] = a, p[v] = b;
          n[axis] = side ? 1 : -1;
          // lean towards the nearest other face within 1.5 mm
          const double du = std::min(a - lo[u], hi[u] - a), dv = std::min(b - lo[v], hi[v] - b);
          if (du < 1.5) n[u] += tilt * (a - lo[u] < hi[u] - a ? -1 : 1);
          if (dv < 1.5) n[v] += tilt * (b - lo[v] < hi[v] - b ? -1 : 1);
          e.position.push_back(p);
          e.normal.push_back(n / norm(n));
        }
    }
  return e;
}

// Distance from x to the nearest of the box's 12 edges (segments).
double edge_distance(Vec3 x, Vec3 lo, Vec3 hi) {
  double best = 1e300;
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    for (int su = 0; su < 2; ++su)
      for (int sv = 0; sv < 2; ++sv) {
        const double cu = su ? hi[u] : lo[u], cv = sv ? hi[v] : lo[v];
        const double t = std::clamp(x[axis], lo[axis], hi[axis]) - x[axis];
        best = std::min(best, std::sqrt((x[u] - cu) * (x[u] - cu) + (x[v] - cv) * (x[v] - cv) + t * t));
      }
  }
  return best;
}

}  // namespace

TEST_CASE("crease_points: on the edges of an exactly sampled box, with leaning normals too; none at its corners") {
  const Vec3 lo{10, 12, 14}, hi{40, 36, 30};
  for (double tilt : {0.0, 0.4}) {
    CAPTURE(tilt);
    const CannyResult e = box_edges(lo, hi, tilt);
    CreaseStats st;
    const Points c = crease_points(e, grid_n(50), {}, &st);
    CHECK(st.points == c.size());
    CHECK(st.edge_points == e.position.size());
    REQUIRE(c.size() > 200);
    double worst = 0, corner_gap = 1e300;
    for (std::size_t i = 0; i < c.size(); ++i) {
      worst = std::max(worst, edge_distance(c[i], lo, hi));
      for (int k = 0; k < 8; ++k) {
        const Vec3 corner{k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z};
        corner_gap = std::min(corner_gap, norm(c[i] - corner));
      }
    }
    CHECK(worst < 1e-9);       // on the edges: the planes are exact
    CHECK(corner_gap > 1.0);   // three faces within the radius: a corner, no crease point
    // every edge of the box gets points
    std::size_t per_axis[3] = {0, 0, 0};
    for (std::size_t i = 0; i < c.size(); ++i) {
      int on = 0, along = -1;
      for (int a = 0; a < 3; ++a) {
        const bool at = std::fabs(c[i][a] - lo[a]) < 1e-6 || std::fabs(c[i][a] - hi[a]) < 1e-6;
        on += at;
        if (!at) along = a;
      }
      if (on == 2 && along >= 0) ++per_axis[along];
    }
    for (int a = 0; a < 3; ++a) CHECK(per_axis[a] > 20);
  }
}

TEST_CASE("crease_points: none on a plane, a sphere or a thin plate; the same points on 1 and 2 threads") {
  // a plane
  CannyResult plane;
  for (double a = 0.5; a < 40; a += 1)
    for (double b = 0.5; b < 40; b += 1) plane.position.push_back({a, b, 20.3}), plane.normal.push_back({0, 0, 1});
  CHECK(crease_points(plane, grid_n(50)).size() == 0);
  // a sphere of radius 15 (normals radial)
  CannyResult sphere;
  const double pi = 3.14159265358979323846;
  for (int i = 0; i <= 48; ++i)
    for (int j = 0; j < 96; ++j) {
      const double th = pi * i / 48, ph = 2 * pi * j / 96;
      const Vec3 n{std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)};
      sphere.position.push_back(Vec3{25, 25, 25} + 15.0 * n), sphere.normal.push_back(n);
    }
  CHECK(crease_points(sphere, grid_n(50)).size() == 0);
  // a plate 1 mm thick: its faces' normals are opposite
  CannyResult plate;
  for (double a = 0.5; a < 40; a += 1)
    for (double b = 0.5; b < 40; b += 1) {
      plate.position.push_back({a, b, 20}), plate.normal.push_back({0, 0, -1});
      plate.position.push_back({a, b, 21}), plate.normal.push_back({0, 0, 1});
    }
  CHECK(crease_points(plate, grid_n(50)).size() == 0);
  // threads
  const CannyResult e = box_edges({10, 12, 14}, {40, 36, 30}, 0.4);
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const Points one = crease_points(e, grid_n(50));
  omp_set_num_threads(2);
  const Points two = crease_points(e, grid_n(50));
  omp_set_num_threads(before);
  CHECK(one.x == two.x);
  CHECK(one.y == two.y);
  CHECK(one.z == two.z);
  // bad parameters
  CreaseParams bad;
  bad.max_angle_deg = 200;
  CHECK_THROWS_AS(crease_points(e, grid_n(50), bad), Error);
}

TEST_CASE("crease_points on a partial-volume box through the image stages; the mesher keeps its crease vertices") {
  Grid g = grid_n(56);
  for (int a = 0; a < 3; ++a) g.origin[a] = -27.5;
  Solid box = default_solid(SolidKind::box, g);  // 39.2 x 33.6 x 28 mm
  RasterOptions ro;
  ro.supersample = 4;
  ro.inside = 1000.0f;
  ro.outside = 0.0f;
  const Volume<float> image = rasterize_solid(box, g, ro);
  PipelineParams p;
  TissueWindow w;
  w.name = "solid";
  w.window = {0.0, 1000.0, 1.0};
  p.windows = {w};
  p.K = 1.6, p.T_avg = 12, p.L_min = 1;
  p.creases = true;  // opt-in
  const FilterStage filtered = filter_stage(image, p);
  const FeatureStage features = feature_stage(filtered.filtered, p);
  const Points& c = features.edges.creases;
  REQUIRE(c.size() > 100);
  CHECK(features.creases.points == c.size());
  const Vec3 half = 0.5 * box.size;
  double worst = 0;
  for (std::size_t i = 0; i < c.size(); ++i) worst = std::max(worst, edge_distance(c[i], -1.0 * half, half));
  CHECK(worst < 0.01);  // a hundredth of a voxel from the box's edges
  // the mesher: vertices at crease points, still exactly there after the adaptation and the
  // sliver removal
  const SizingStage sizing = sizing_stage(features.edges.edges, p);
  const InitialMeshStage initial = initial_mesh_stage(sizing, features, p);
  const AdaptedMeshStage adapted = adapted_mesh_stage(initial, sizing, features, p);
  std::size_t initial_on = 0, final_on = 0;
  const auto on_crease = [&](Vec3 x) {
    for (std::size_t i = 0; i < c.size(); ++i)
      if (c[i] == x) return true;
    return false;
  };
  for (std::size_t v = 0; v < initial.mesh.num_points(); ++v) initial_on += on_crease(initial.mesh.points[v]);
  for (std::size_t v = 0; v < adapted.mesh.num_points(); ++v) final_on += on_crease(adapted.mesh.points[v]);
  CHECK(initial_on > 20);
  CHECK(final_on >= initial_on);  // none moved off its crease point or was merged away
  // without crease points the mesh has (almost) no vertex on the box's edges
  PipelineParams q = p;
  q.creases = false;
  const FeatureStage plain = feature_stage(filtered.filtered, q);
  CHECK(plain.edges.creases.size() == 0);
  const InitialMeshStage initial_plain = initial_mesh_stage(sizing, plain, q);
  const AdaptedMeshStage adapted_plain = adapted_mesh_stage(initial_plain, sizing, plain, q);
  std::size_t near_plain = 0, near_creases = 0;
  for (std::size_t v = 0; v < adapted_plain.mesh.num_points(); ++v)
    near_plain += edge_distance(adapted_plain.mesh.points[v], -1.0 * half, half) < 0.05;
  for (std::size_t v = 0; v < adapted.mesh.num_points(); ++v)
    near_creases += edge_distance(adapted.mesh.points[v], -1.0 * half, half) < 0.05;
  CHECK(near_creases > near_plain + 20);
}
