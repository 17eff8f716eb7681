// vseg edges IN -o OUT [--tissue bone,soft | --window lo:hi[:gamma] ...] [--sigma --low --high]
//                      [--diffuse N]
// Tissue-selective 3-D Canny: OUT is the uint8 edge mask on the input grid, and the sub-voxel
// edge points (world mm) are written beside it as OUT-stem.xyz.
#include <cstdio>
#include <string>

#include "cli.hpp"
#include "core/report.hpp"
#include "image_stage_options.hpp"
#include "io/mesh_io.hpp"

namespace vseg {
namespace {

int run_edges(cli::Args& a) {
  const std::string in = a.positional("IN");
  const std::string out = a.take_or("-o", "");
  if (out.empty()) throw Error("edges: -o OUT is required");
  const int diffuse = int(a.take_int("--diffuse", 0));
  std::vector<TissueWindow> w = cli::take_edge_options(a);
  a.finish();
  Volume<float> v = cli::read_float_volume(in);
  if (diffuse > 0) {
    StageTimer t("diffusion");
    DiffusionParams p;
    p.iterations = diffuse;
    p.kappa = 50;
    v = anisotropic_diffusion(v, p);
  }
  CannyResult r;
  {
    StageTimer t("edges");
    r = tissue_edges(v, w);
  }
  write_volume(out, r.edges);
  write_points_xyz(cli::beside(out, ".xyz"), r.position);
  if (!is_quiet()) std::fprintf(stderr, "edges: %zu edge voxels\n", r.voxel.size());
  return 0;
}

cli::Registrar reg{{"edges", "IN -o OUT [--tissue bone,soft | --window lo:hi[:gamma] ...] [--sigma MM --low T --high T] [--diffuse N]",
                    "tissue-selective 3-D Canny edges (mask + sub-voxel .xyz beside it)", run_edges}};

}  // namespace
}  // namespace vseg
