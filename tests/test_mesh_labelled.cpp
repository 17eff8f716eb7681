// Tests of src/mesh/labelled: label interfaces as edges, and the labelled-mode round trip
// (label image -> adapted mesh -> per-tet labels -> rasterised labels) on phantoms.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "core/error.hpp"
#include "core/report.hpp"
#include "delaunay/validate.hpp"
#include "mesh/labelled.hpp"
#include "surface/mesh_topology.hpp"
#include "volume/label_metrics.hpp"
#include "volume/phantom_head.hpp"
#include "volume/phantom_solids.hpp"

using namespace vseg;

TEST_CASE("label_interfaces: two labels split by a plane give the voxel faces between them") {
  Grid g;
  g.dims = {10, 6, 5};
  g.spacing = {1.0, 2.0, 1.5};
  g.origin = {3, -1, 2};
  Volume<std::int32_t> l(g, 0);
  for (std::int64_t k = 0; k < 5; ++k)
    for (std::int64_t j = 0; j < 6; ++j)
      for (std::int64_t i = 5; i < 10; ++i) l(i, j, k) = 7;
  const CannyResult e = label_interfaces(l);
  REQUIRE(e.voxel.size() == 2 * 6 * 5);  // the layers i = 4 and i = 5
  for (std::size_t n = 0; n < e.voxel.size(); ++n) {
    CHECK(e.position[n].x == 3 + 4.5);  // origin + spacing * 4.5: the face between the layers
    CHECK(e.normal[n].x == 1.0);        // towards the larger label, on both sides
    CHECK(e.normal[n].y == 0.0);
    CHECK(e.edges.data[e.voxel[n]] == 1);
  }
  for (std::size_t n = 1; n < e.voxel.size(); ++n) CHECK(e.voxel[n - 1] < e.voxel[n]);
  CHECK_THROWS_AS(label_interfaces(Volume<std::int32_t>(g, 3)), Error);
}

namespace {

// Slow twin of label_interfaces: one plain scan in index order, each interface voxel
// appended as it is met (its position the mean of the faces it shares with other labels,
// its normal the normalised sum of the directions to them, towards the larger label).
CannyResult interfaces_brute(const Volume<std::int32_t>& l) {
  CannyResult r;
  r.edges = Volume<std::uint8_t>(l.grid(), 0);
  for (std::int64_t k = 0; k < l.nz(); ++k)
    for (std::int64_t j = 0; j < l.ny(); ++j)
      for (std::int64_t i = 0; i < l.nx(); ++i) {
        Vec3 sum{0, 0, 0}, dir{0, 0, 0}, first{0, 0, 0};
        int faces = 0;
        for (int a = 0; a < 3; ++a)
          for (int s : {-1, 1}) {
            std::int64_t q[3] = {i, j, k};
            q[a] += s;
            if (q[a] < 0 || q[a] >= l.grid().dims[std::size_t(a)]) continue;
            const std::int32_t m = l(q[0], q[1], q[2]);
            if (m == l(i, j, k)) continue;
            Vec3 d{0, 0, 0};
            d[a] = s;
            sum = sum + Vec3{double(i), double(j), double(k)} + 0.5 * d;
            const Vec3 t = m > l(i, j, k) ? d : -1.0 * d;
            if (faces++ == 0) first = t;
            dir = dir + t;
          }
        if (faces == 0) continue;
        if (norm2(dir) == 0) dir = first;
        const Vec3 w = l.grid().direction * dir;
        r.edges(i, j, k) = 1;
        r.voxel.push_back(std::uint32_t(l.grid().index(i, j, k)));
        r.position.push_back(l.grid().index_to_world((1.0 / faces) * sum));
        r.normal.push_back((1.0 / norm(w)) * w);
        r.magnitude.push_back(1.0f);
      }
  return r;
}

}  // namespace

TEST_CASE("label_interfaces: random labels with one-voxel layers equal the plain scan, bit for bit") {
  const unsigned seed = 3;
  CAPTURE(seed);
  Grid g;
  g.dims = {13, 9, 11};
  g.spacing = {0.5, 0.5, 1.25};
  g.origin = {-2, 1, 0.5};
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> label(0, 3), coin(0, 7);
  Volume<std::int32_t> l(g, 0);
  // Blocks of one label with a few single voxels of another (one-voxel layers included).
  for (std::int64_t k = 0; k < g.nz(); ++k)
    for (std::int64_t j = 0; j < g.ny(); ++j)
      for (std::int64_t i = 0; i < g.nx(); ++i) l(i, j, k) = coin(rng) == 0 ? label(rng) : int(i / 4 + k / 5) % 3;
  const CannyResult ref = interfaces_brute(l);
  REQUIRE(ref.voxel.size() > 100);
  const CannyResult e = label_interfaces(l);
  CHECK(e.edges.data == ref.edges.data);
  CHECK(e.voxel == ref.voxel);
  CHECK(e.position.x == ref.position.x);
  CHECK(e.position.y == ref.position.y);
  CHECK(e.position.z == ref.position.z);
  CHECK(e.normal.x == ref.normal.x);
  CHECK(e.normal.y == ref.normal.y);
  CHECK(e.normal.z == ref.normal.z);
  CHECK(e.magnitude == ref.magnitude);
}

TEST_CASE("mesh_labels: a sphere's labels come back from the mesh with F >= 0.95, surfaces closed") {
  set_quiet(true);
  Grid g;
  g.dims = {40, 40, 40};
  g.spacing = {1, 1, 1};
  const Volume<float> f = rasterize_solid_fraction(default_solid(SolidKind::sphere, g), g, 1);
  Volume<std::int32_t> labels(g, 0);
  for (std::size_t v = 0; v < f.data.size(); ++v) labels.data[v] = f.data[v] >= 0.5f ? 1 : 0;
  MeshParams p;
  p.L_min = 1.0;
  p.T_avg = 8;
  p.iterations = 4;
  const LabelledMesh m = mesh_labels(labels, p, 2);
  CHECK(validate(m.adapt.tri).ok());
  REQUIRE(m.rasterised.data.size() == labels.data.size());
  for (const LabelScore& s : label_scores(m.rasterised, labels)) {
    CAPTURE(s.label);
    CHECK(s.f_measure >= 0.95);
  }
  REQUIRE(m.surfaces.size() == 2);
  for (const RegionSurface& s : m.surfaces) {
    CAPTURE(s.label);
    CHECK(analyze_topology(s.mesh).closed_manifold());
  }
}

TEST_CASE("mesh_labels: the head phantom's tissues at 64^3 (several labels, thin layers)") {
  set_quiet(true);
  HeadPhantomParams hp;
  hp.dims = {64, 64, 64};
  hp.noise_sigma_hu = 0;
  const HeadPhantom h = make_head_phantom(hp);
  const Volume<std::int32_t> labels = convert_volume<std::int32_t>(h.labels);
  MeshParams p;
  p.iterations = 4;
  p.T_avg = 20;
  const LabelledMesh m = mesh_labels(labels, p, 2);
  const std::vector<LabelScore> s = label_scores(m.rasterised, labels);
  double weighted = 0, total = 0;
  for (const LabelScore& x : s) weighted += x.f_measure * double(x.in_b), total += double(x.in_b);
  MESSAGE("voxel-weighted F " << weighted / total << ", " << m.mesh.num_points() << " vertices, "
                              << m.tets_from_nearest << " tets labelled by their nearest voxel");
  CHECK(weighted / total >= 0.93);
  for (const RegionSurface& r : m.surfaces) CHECK(analyze_topology(r.mesh).closed_manifold());
}
