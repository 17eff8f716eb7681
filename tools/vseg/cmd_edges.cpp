// vseg edges IN -o OUT [--tissue bone,soft | --window lo:hi[:gamma] ...] [--sigma --low --high]
//                      [--diffuse N]
// Tissue-selective 3-D Canny: OUT is the uint8 edge mask on the input grid, and the sub-voxel
// edge points (world mm) are written beside it as OUT-stem.xyz.
#include <cstdio>
#include <string>

#include "cli.hpp"
#include "finite_values.hpp"
#include "core/report.hpp"
#include "image_stage_options.hpp"
#include "io/mesh_io.hpp"

namespace vseg {
namespace {

const double kEdgesKappa = 50;  // conductance of --diffuse, intensity units per mm

int run_edges(cli::Args& a) {
  const std::string in = a.positional("IN");
  const std::string out = a.take_string("--output");
  const int diffuse = int(a.take_int("--diffuse"));
  std::vector<TissueWindow> w = cli::take_edge_options(a);
  a.finish();
  Volume<float> v = cli::read_stage_volume(in);
  if (diffuse > 0) {
    StageTimer t("diffusion");
    DiffusionParams p;
    p.iterations = diffuse;
    p.kappa = kEdgesKappa;
    v = anisotropic_diffusion(v, p);
    cli::require_finite_result(v, in, "diffusion");
  }
  CannyResult r;
  {
    StageTimer t("edges");
    r = tissue_edges(v, w);
  }
  cli::require_finite_points(r.position, in, "edge detection");
  write_volume(out, r.edges);
  write_points_xyz(cli::beside(out, ".xyz"), r.position);
  if (!is_quiet()) std::fprintf(stderr, "edges: %zu edge voxels\n", r.voxel.size());
  return 0;
}

std::vector<cli::Option> edges_options() {
  std::vector<cli::Option> o = {
      cli::required("-o, --output", "FILE", "uint8 edge mask; the sub-voxel edge points go beside it as FILE-stem.xyz"),
      cli::option("--diffuse", "N", "0",
                  "first run N Perona-Malik diffusion iterations (kappa " + cli::num(kEdgesKappa) + "), ch. 5 step 1"),
  };
  for (cli::Option& e : cli::edge_options()) o.push_back(e);
  return o;
}

cli::Registrar reg{{
    .name = "edges",
    .stage = cli::Stage::image,
    .rank = 2,
    .usage = "IN",
    .summary = "tissue-selective 3-D Canny edges (mask + sub-voxel .xyz beside it), §5.1",
    .options = edges_options(),
    .run = run_edges,
}};

}  // namespace
}  // namespace vseg
