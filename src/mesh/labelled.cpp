#include "mesh/labelled.hpp"

#include "mesh/mesher.hpp"

#include <cmath>

#include "core/error.hpp"
#include "core/report.hpp"
#include "mesh/rasterize.hpp"
#include "volume/sizing.hpp"

namespace vseg {

namespace {
// Eq. 4.5 of the labelled mode from a coarse propagation with cells of about 2 mm
// (sizing_field_eq45_coarse). On bench_mesher_labels' image (400 x 440 x 160 voxels of
// 0.5 x 0.5 x 1.25 mm, cells 4 x 4 x 2 voxels) against the exact minimum on 1500 random
// voxels: mean error 0.028 mm (full resolution: 0.0002 mm), max 0.35 mm, for a mean field
// of 22 mm; eq. 4.5 took 1.3-1.5 s instead of 10-11 s (load average 4-5).
constexpr double kLabelledSizingCellMm = 2.0;
}  // namespace

CannyResult label_interfaces(const Volume<std::int32_t>& labels) {
  const Grid& g = labels.grid();
  CannyResult r;
  r.edges = Volume<std::uint8_t>(g, 0);
  const std::int64_t n[3] = {g.nx(), g.ny(), g.nz()};
  const std::int64_t step[3] = {1, g.nx(), g.nx() * g.ny()};
  const Mat3 dir = g.direction;
  bool two_labels = false;
  for (std::int64_t k = 0; k < n[2]; ++k)
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t i = 0; i < n[0]; ++i) {
        const std::size_t v = g.index(i, j, k);
        const std::int32_t l = labels.data[v];
        const std::int64_t ijk[3] = {i, j, k};
        Vec3 face_sum{0, 0, 0}, normal{0, 0, 0}, first{0, 0, 0};
        int faces = 0;
        for (int a = 0; a < 3; ++a)
          for (int s = -1; s <= 1; s += 2) {
            const std::int64_t c = ijk[a] + s;
            if (c < 0 || c >= n[a]) continue;
            const std::int32_t m = labels.data[std::size_t(std::int64_t(v) + s * step[a])];
            if (m == l) continue;
            Vec3 d{0, 0, 0};
            d[a] = s;
            face_sum = face_sum + Vec3{double(i), double(j), double(k)} + 0.5 * d;
            // Oriented towards the larger label, so both sides of one interface agree.
            const Vec3 towards = m > l ? d : -1.0 * d;
            if (faces == 0) first = towards;
            normal = normal + towards;
            ++faces;
          }
        if (faces == 0) continue;
        two_labels = true;
        if (norm2(normal) == 0) normal = first;  // a one-voxel layer: opposite faces cancel
        const Vec3 nw = dir * normal;
        r.edges.data[v] = 1;
        r.voxel.push_back(std::uint32_t(v));
        r.position.push_back(g.index_to_world((1.0 / faces) * face_sum));
        r.normal.push_back((1.0 / norm(nw)) * nw);
        r.magnitude.push_back(1.0f);
      }
  if (!two_labels) throw Error("label image: a single label, no interface to mesh");
  return r;
}

LabelledMesh mesh_labels(const Volume<std::int32_t>& labels, const MeshParams& p, int threads) {
  LabelledMesh out;
  CannyResult edges;
  {
    StageTimer t("label interfaces");
    edges = label_interfaces(labels);
  }
  ControlSpace cs;
  {
    StageTimer t("sizing field");
    SizingParams sp;
    sp.K = p.K;
    sp.T_avg = p.T_avg;
    sp.L_min = p.L_min;
    sp.coarse_cell_mm = kLabelledSizingCellMm;
    cs = control_space(edges.edges, sp);
  }
  MesherResult r = run_mesher(nullptr, labels.grid(), cs.h, edges, Points{}, p, threads);
  out.adapt = std::move(r.adapt);
  out.slivers = std::move(r.slivers);
  out.mesh = std::move(r.mesh);
  out.mesher_rounds = r.rounds;
  StageTimer t("labels of the tets");
  const TetVoxels tv = rasterize(out.mesh, labels.grid());
  const TetLabels tl = majority_labels(tv, labels, out.mesh);
  out.mesh.region = tl.label;
  out.tets_from_nearest = tl.num_from_nearest;
  out.rasterised = labels_to_volume(tl.label, tv, labels.grid());
  out.surfaces = region_surfaces(out.mesh);
  return out;
}

}  // namespace vseg
