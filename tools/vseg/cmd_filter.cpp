// vseg filter diffuse|gauss IN -o OUT: edge-preserving diffusion or Gaussian smoothing.
//
//   diffuse [--scheme pm|curvature] [--conductance exp|quad] [--kappa K (intensity/mm)]
//           [--dt MM2 (0 = largest stable)] [--iterations N]
//   gauss   [--sigma MM | --sigma SX,SY,SZ]
// OUT is a float32 volume on the input grid.
#include <cstdio>
#include <string>

#include "cli.hpp"
#include "core/report.hpp"
#include "image_stage_options.hpp"
#include "volume/diffusion.hpp"
#include "volume/gaussian.hpp"

namespace vseg {
namespace {

int run_filter(cli::Args& a) {
  const std::string mode = a.positional("diffuse|gauss");
  const std::string in = a.positional("IN");
  const std::string out = a.take_or("-o", "");
  if (out.empty()) throw Error("filter: -o OUT is required");
  if (mode == "diffuse") {
    DiffusionParams p;
    const std::string scheme = a.take_or("--scheme", "pm");
    const std::string cond = a.take_or("--conductance", "exp");
    if (scheme == "pm") p.scheme = DiffusionScheme::perona_malik;
    else if (scheme == "curvature") p.scheme = DiffusionScheme::curvature;
    else throw Error("filter: --scheme must be pm or curvature, got '" + scheme + "'");
    if (cond == "exp") p.conductance = Conductance::exponential;
    else if (cond == "quad") p.conductance = Conductance::quadratic;
    else throw Error("filter: --conductance must be exp or quad, got '" + cond + "'");
    p.kappa = a.take_double("--kappa", p.kappa);
    p.time_step = a.take_double("--dt", 0);
    p.iterations = int(a.take_int("--iterations", p.iterations));
    a.finish();
    Volume<float> v = cli::read_float_volume(in);
    Volume<float> r;
    {
      StageTimer t("diffusion");
      r = anisotropic_diffusion(v, p);
    }
    write_volume(out, r);
  } else if (mode == "gauss") {
    const std::string s = a.take_or("--sigma", "1");
    a.finish();
    std::vector<double> sv = cli::parse_numbers(s, "--sigma");
    if (sv.size() == 1) sv = {sv[0], sv[0], sv[0]};
    if (sv.size() != 3) throw Error("filter: --sigma expects one value or three (mm)");
    Volume<float> v = cli::read_float_volume(in);
    Volume<float> r;
    {
      StageTimer t("gaussian");
      r = gaussian_filter(v, {sv[0], sv[1], sv[2]});
    }
    write_volume(out, r);
  } else {
    throw Error("filter: mode must be diffuse or gauss, got '" + mode + "'");
  }
  return 0;
}

cli::Registrar reg{{"filter", "diffuse|gauss IN -o OUT [--scheme pm|curvature --conductance exp|quad --kappa K --dt T "
                              "--iterations N | --sigma MM]",
                    "edge-preserving diffusion or Gaussian smoothing of a volume", run_filter}};

}  // namespace
}  // namespace vseg
