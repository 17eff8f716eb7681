// Evaluation commands (thesis §6):
//   vseg eval surface A B [--samples N] [--seed S]   Metro-style distance table, both directions
//   vseg eval labels A B                             per-label precision, recall, F-measure
//   vseg eval sdf MESH... --solid NAME --grid VOLUME [--samples N] [--seed S] [--both] [--ref-factor F]
//       distance of MESH to the exact surface of the phantom solid NAME placed on the grid of
//       VOLUME by default_solid (the solid `vseg phantom NAME` rasterises into that grid);
//       mean / RMS / max in mm and in voxel units (mm / spacing.x).
//       --both adds the backward direction (true surface -> mesh) and the symmetric Hausdorff.
//       The true surface is sampled through a reference mesh: marching cubes of the exact
//       signed distance sampled F times finer than VOLUME (default F = 2), its area-uniform
//       samples then projected onto the exact surface by two Newton steps
//       q <- q - d(q) grad d(q) (central differences, step 1e-4 voxel). For the convex solids
//       the projection is exact, so every backward sample lies on the true surface; the
//       sampling density deviates from area-uniform only within ~1/F voxel of sharp edges,
//       where the reference mesh cuts the edge off and the projection folds that chamfer
//       back onto the edge line.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "cli.hpp"
#include "finite_values.hpp"
#include "core/error.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "surface/marching_cubes.hpp"
#include "surface/surface_distance.hpp"
#include "volume/phantom_solids.hpp"
#include "volume/label_metrics.hpp"

namespace vseg {
namespace {

void print_row(const char* dir, const DistanceStats& s) {
  std::printf("%-8s %10zu %12.6g %12.6g %12.6g %12.6g\n", dir, s.samples, s.mean, s.rms, s.max, s.area);
}

// Samples on the exact surface of `solid` (see the header comment): MC of -d on a grid
// `factor` times finer than `g` covering the same box, area-uniform samples, Newton projection.
Points sample_solid_surface(const Solid& solid, const Grid& g, int factor, std::size_t n, std::uint64_t seed) {
  Grid fine = g;
  const double f = double(factor);
  for (int a = 0; a < 3; ++a) fine.dims[std::size_t(a)] = g.dims[std::size_t(a)] * factor;
  fine.spacing = {g.spacing.x / f, g.spacing.y / f, g.spacing.z / f};
  // fine voxel 0 centre sits at coarse index -1/2 + 1/(2f): the fine voxels tile the coarse ones
  const double o = -0.5 + 0.5 / f;
  fine.origin = g.index_to_world({o, o, o});
  Volume<float> v(fine);
  const std::int64_t nz = fine.nz(), ny = fine.ny(), nx = fine.nx();
#pragma omp parallel for schedule(dynamic)
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i)
        v.data[fine.index(i, j, k)] =
            float(-signed_distance(solid, fine.index_to_world({double(i), double(j), double(k)})));
  TriMesh ref = marching_cubes_closed(v, 0.0f);
  v = Volume<float>();
  if (ref.num_faces() == 0) throw Error("the solid does not cross the grid");
  Points s = sample_surface(ref, n, seed);
  const double h = 1e-4 * std::min({g.spacing.x, g.spacing.y, g.spacing.z});
  const std::int64_t ns = std::int64_t(s.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t i = 0; i < ns; ++i) {
    Vec3 q = s[std::size_t(i)];
    for (int it = 0; it < 2; ++it) {
      double d = signed_distance(solid, q);
      Vec3 gr{signed_distance(solid, q + Vec3{h, 0, 0}) - signed_distance(solid, q - Vec3{h, 0, 0}),
              signed_distance(solid, q + Vec3{0, h, 0}) - signed_distance(solid, q - Vec3{0, h, 0}),
              signed_distance(solid, q + Vec3{0, 0, h}) - signed_distance(solid, q - Vec3{0, 0, h})};
      double len = norm(gr);
      if (!(len > 0)) break;
      q = q - (d / len) * gr;
    }
    s.set(std::size_t(i), q);
  }
  return s;
}

void print_sdf_row(const char* dir, const DistanceStats& s, double vox) {
  std::printf("%-12s %10zu %12.6g %12.6g %12.6g %12.6g %12.6g %12.6g\n", dir, s.samples, s.mean, s.rms, s.max,
              s.mean / vox, s.rms / vox, s.max / vox);
}

int run_eval_sdf(cli::Args& a, const std::string& first_mesh) {
  std::vector<std::string> meshes{first_mesh};
  while (auto p = a.positional_opt()) meshes.push_back(*p);
  std::string name = a.take_or("--solid", "");
  std::string grid_path = a.take_or("--grid", "");
  long long samples = a.take_int("--samples");
  long long seed = a.take_int("--seed");
  long long factor = a.take_int("--ref-factor");
  bool both = a.take_flag("--both");
  a.finish();
  SolidKind kind;
  if (!parse_solid_name(name, kind))
    throw Error("--solid must be one of box, cylinder, cone, hemisphere, pyramid, sphere (got '" + name + "')");
  if (grid_path.empty()) throw Error("--grid VOLUME is required (the volume the solid was rasterised into)");
  if (samples <= 0) throw Error("--samples must be positive");
  if (factor < 1 || factor > 8) throw Error("--ref-factor must be in 1..8");
  const Grid g = grid_of(read_volume(grid_path));
  const Solid solid = default_solid(kind, g);
  const double vox = g.spacing.x;
  std::printf("solid = %s on %s (voxel %.6g mm)\n", name.c_str(), grid_path.c_str(), vox);
  // the true-surface samples are the same for every mesh: computed once
  Points ref;
  if (both) ref = sample_solid_surface(solid, g, int(factor), std::size_t(samples), std::uint64_t(seed) + 7);
  for (const std::string& mesh_path : meshes) {
    TriMesh m = read_tri_mesh(mesh_path);
    if (m.num_faces() == 0) fail(mesh_path, "mesh has no faces");
    cli::require_finite_measures(mesh_path, m);
    DistanceStats fwd = sdf_distance(
        m, [&](Vec3 p) { return signed_distance(solid, p); }, std::size_t(samples), std::uint64_t(seed));
    std::printf("mesh  = %s (%zu faces)\n", mesh_path.c_str(), m.num_faces());
    std::printf("%-12s %10s %12s %12s %12s %12s %12s %12s\n", "", "samples", "mean_mm", "rms_mm", "max_mm",
                "mean_vox", "rms_vox", "max_vox");
    print_sdf_row("mesh->solid", fwd, vox);
    if (both) {
      DistanceStats bwd = sample_distance(ref, m);
      print_sdf_row("solid->mesh", bwd, vox);
      double hd = std::max(fwd.max, bwd.max);
      std::printf("hausdorff    %.6g mm  %.6g vox\n", hd, hd / vox);
    }
  }
  return 0;
}

int run_eval(cli::Args& a) {
  std::string what = a.positional("surface|labels|sdf");
  if (what == "sdf") return run_eval_sdf(a, a.positional("MESH"));
  std::string pa = a.positional("A"), pb = a.positional("B");
  if (what == "surface") {
    long long samples = a.take_int("--samples");
    long long seed = a.take_int("--seed");
    a.finish();
    if (samples <= 0) throw Error("--samples must be positive");
    TriMesh ma = read_tri_mesh(pa), mb = read_tri_mesh(pb);
    cli::require_finite_measures(pa, ma);
    cli::require_finite_measures(pb, mb);
    MetroResult r = metro_distance(ma, mb, std::size_t(samples), std::uint64_t(seed));
    std::printf("A = %s (%zu faces)\nB = %s (%zu faces)\n", pa.c_str(), ma.num_faces(), pb.c_str(), mb.num_faces());
    std::printf("%-8s %10s %12s %12s %12s %12s\n", "", "samples", "mean", "rms", "max", "area");
    print_row("A -> B", r.forward);
    print_row("B -> A", r.backward);
    std::printf("Hausdorff %.6g\n", r.hausdorff);
    return 0;
  }
  if (what == "labels") {
    a.finish();
    Volume<std::int32_t> la = convert_volume<std::int32_t>(read_volume(pa));
    Volume<std::int32_t> lb = convert_volume<std::int32_t>(read_volume(pb));
    if (la.dims != lb.dims) fail(pa, "dimensions differ from " + pb);
    std::printf("%6s %12s %12s %12s %10s %10s %10s\n", "label", "voxels A", "voxels B", "both", "precision", "recall",
                "F");
    for (const LabelScore& s : label_scores(la, lb))
      std::printf("%6d %12zu %12zu %12zu %10.4f %10.4f %10.4f\n", s.label, s.in_a, s.in_b, s.both, s.precision,
                  s.recall, s.f_measure);
    return 0;
  }
  throw Error("unknown kind '" + what + "' (surface, labels or sdf)");
}

cli::Registrar reg_eval{{
    .name = "eval",
    .stage = cli::Stage::evaluation,
    .rank = 1,
    .usage = "surface A B | labels A B | sdf MESH...",
    .summary = "compare two surfaces (Metro mean/RMS/max, Hausdorff), two label volumes (precision/recall/F), "
               "or a mesh with a phantom solid's exact surface (mm and voxels), §6",
    .options =
        {
            cli::option("--samples", "N", "1000000", "surface, sdf: area-uniform surface samples per direction"),
            cli::option("--seed", "S", "1", "surface, sdf: sampling seed"),
            cli::described("--solid", "NAME", "none; sdf needs it",
                           "sdf: the phantom solid (box cylinder cone hemisphere pyramid sphere)"),
            cli::described("--grid", "VOLUME", "none; sdf needs it",
                           "sdf: the volume the solid was rasterised into (places the solid)"),
            cli::flag("--both", "sdf: also the solid -> mesh direction and the symmetric Hausdorff distance"),
            cli::option("--ref-factor", "F", "2", "sdf --both: reference mesh F times finer than the grid (1..8)"),
        },
    .run = run_eval,
}};

}  // namespace
}  // namespace vseg
