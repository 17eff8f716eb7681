// vseg filter diffuse|gauss IN -o OUT: edge-preserving diffusion or Gaussian smoothing.
//
//   diffuse [--scheme pm|curvature] [--conductance exp|quad] [--kappa K (intensity/mm)]
//           [--dt MM2 (0 = largest stable)] [--iterations N]
//   gauss   [--sigma MM | --sigma SX,SY,SZ]
// OUT is a float32 volume on the input grid.
#include <cstdio>
#include <string>

#include "cli.hpp"
#include "finite_values.hpp"
#include "core/report.hpp"
#include "image_stage_options.hpp"
#include "volume/diffusion.hpp"
#include "volume/gaussian.hpp"

namespace vseg {
namespace {

int run_filter(cli::Args& a) {
  const std::string mode = a.positional("diffuse|gauss");
  const std::string in = a.positional("IN");
  const std::string out = a.take_string("--output");
  if (mode == "diffuse") {
    DiffusionParams p;
    const std::string scheme = a.take_string("--scheme");
    const std::string cond = a.take_string("--conductance");
    if (scheme == "pm") p.scheme = DiffusionScheme::perona_malik;
    else if (scheme == "curvature") p.scheme = DiffusionScheme::curvature;
    else throw Error("--scheme must be pm or curvature, got '" + scheme + "'");
    if (cond == "exp") p.conductance = Conductance::exponential;
    else if (cond == "quad") p.conductance = Conductance::quadratic;
    else throw Error("--conductance must be exp or quad, got '" + cond + "'");
    p.kappa = a.take_double("--kappa");
    p.time_step = a.take_double("--dt");
    p.iterations = int(a.take_int("--iterations"));
    a.finish();
    Volume<float> v = cli::read_stage_volume(in);
    Volume<float> r;
    {
      StageTimer t("diffusion");
      r = anisotropic_diffusion(v, p);
    }
    cli::require_finite_result(r, in, "diffusion");
    write_volume(out, r);
  } else if (mode == "gauss") {
    const std::string s = a.take_string("--sigma");
    a.finish();
    std::vector<double> sv = cli::parse_numbers(s, "--sigma");
    if (sv.size() == 1) sv = {sv[0], sv[0], sv[0]};
    if (sv.size() != 3) throw Error("--sigma expects one value or three (mm)");
    Volume<float> v = cli::read_stage_volume(in);
    Volume<float> r;
    {
      StageTimer t("gaussian");
      r = gaussian_filter(v, {sv[0], sv[1], sv[2]});
    }
    cli::require_finite_result(r, in, "Gaussian smoothing");
    write_volume(out, r);
  } else {
    throw Error("mode must be diffuse or gauss, got '" + mode + "'");
  }
  return 0;
}

const DiffusionParams kDiffusion{};

cli::Registrar reg{{
    .name = "filter",
    .stage = cli::Stage::image,
    .rank = 1,
    .usage = "diffuse|gauss IN",
    .summary = "edge-preserving diffusion (ch. 5, step 1) or Gaussian smoothing of a volume",
    .options =
        {
            cli::required("-o, --output", "FILE", "float32 volume on the input grid"),
            cli::option("--scheme", "pm|curvature", "pm", "diffuse: Perona-Malik or curvature-limited scheme"),
            cli::option("--conductance", "exp|quad", "exp",
                        "diffuse: conductance exp(-(|grad|/kappa)^2) or 1/(1 + (|grad|/kappa)^2)"),
            cli::option("--kappa", "K", cli::num(kDiffusion.kappa), "diffuse: conductance parameter, intensity units per mm"),
            cli::option("--dt", "MM2", cli::num(kDiffusion.time_step),
                        "diffuse: time step in mm^2 (0 = the largest stable step; larger is refused)"),
            cli::option("--iterations", "N", cli::num(kDiffusion.iterations), "diffuse: explicit time steps"),
            cli::option("--sigma", "MM|SX,SY,SZ", "1", "gauss: Gaussian sigma in mm, one value or one per axis"),
        },
    .run = run_filter,
}};

}  // namespace
}  // namespace vseg
