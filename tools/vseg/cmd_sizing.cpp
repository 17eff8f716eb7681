// vseg sizing IN -o OUT [--K 0.8] [--T_avg 50] [--L_min 1.5] [--mask] [edge options of `edges`]
// The control space: edges (or IN itself with --mask) -> distance transform -> medial axis ->
// lfs -> sizing field (eq. 4.5) normalised to T_avg (eq. 5.1) and clamped to L_min.
// OUT is a float32 volume in mm. Intermediate products on request: --medial FILE (uint8
// medial-axis mask), --raw FILE (eq. 4.5 before normalisation), --distance FILE (edge distance).
#include <cstdio>
#include <string>

#include "cli.hpp"
#include "finite_values.hpp"
#include "core/report.hpp"
#include "image_stage_options.hpp"
#include "volume/sizing.hpp"

namespace vseg {
namespace {

int run_sizing(cli::Args& a) {
  const std::string in = a.positional("IN");
  const std::string out = a.take_string("--output");
  SizingParams p;
  p.K = a.take_double("--K");
  p.T_avg = a.take_double("--T_avg");
  p.L_min = a.take_double("--L_min");
  const bool is_mask = a.take_flag("--mask");
  const std::string medial_out = a.take_or("--medial", "");
  const std::string raw_out = a.take_or("--raw", "");
  const std::string dist_out = a.take_or("--distance", "");
  std::vector<TissueWindow> w = cli::take_edge_options(a);
  a.finish();
  Volume<float> v = cli::read_stage_volume(in);
  Volume<std::uint8_t> edges;
  if (is_mask) {
    static_cast<Grid&>(edges) = v.grid();
    edges.data.resize(v.num_voxels());
    for (std::size_t n = 0; n < v.data.size(); ++n) edges.data[n] = v.data[n] != 0;
  } else {
    StageTimer t("edges");
    edges = tissue_edges(v, w).edges;
  }
  ControlSpace cs;
  {
    StageTimer t("sizing");
    cs = control_space(edges, p);
  }
  cli::require_finite_result(cs.h, in, "the sizing field");
  write_volume(out, cs.h);
  if (!medial_out.empty()) write_volume(medial_out, cs.medial);
  if (!raw_out.empty()) write_volume(raw_out, cs.h_raw);
  if (!dist_out.empty()) write_volume(dist_out, cs.edge_distance);
  if (!is_quiet())
    std::fprintf(stderr, "sizing: %zu edge voxels, mean raw h %.3f mm, %llu queue insertions\n", cs.edge_voxels.size(),
                 cs.stats.mean_raw, (unsigned long long)cs.stats.pushes);
  return 0;
}

std::vector<cli::Option> sizing_options() {
  const SizingParams d{};
  std::vector<cli::Option> o = {
      cli::required("-o, --output", "FILE", "float32 sizing field h on the input grid, mm"),
      cli::option("--K", "FACTOR", cli::num(d.K), "gradation of the field, eq. 4.5 (0 = uniform)"),
      cli::option("--T_avg", "MM", cli::num(d.T_avg), "desired mean edge length, eq. 5.1 (<= 0: keep the raw field)"),
      cli::option("--L_min", "MM", cli::num(d.L_min), "minimal edge length, eq. 5.1"),
      cli::flag("--mask", "IN is already an edge mask (non-zero = edge): skip the edge detection"),
      cli::described("--medial", "FILE", "not written", "also write the uint8 medial-axis mask"),
      cli::described("--raw", "FILE", "not written", "also write the field of eq. 4.5 before normalisation"),
      cli::described("--distance", "FILE", "not written", "also write the distance to the nearest edge voxel, mm"),
  };
  for (cli::Option& e : cli::edge_options()) o.push_back(e);
  return o;
}

cli::Registrar reg{{
    .name = "sizing",
    .stage = cli::Stage::image,
    .rank = 5,
    .usage = "IN",
    .summary = "sizing field (control space) from image edges, eq. 4.5 and 5.1",
    .options = sizing_options(),
    .run = run_sizing,
}};

}  // namespace
}  // namespace vseg
