// vseg corners IN -o OUT.xyz [--radius MM] [--brightness-threshold T] [--geometric-threshold F]
//                            [--compactness C] [--verbose]
// 3-D SUSAN corners (volume/susan3d.hpp), written as world-mm points; strengths are printed
// with --verbose.
#include <cstdio>
#include <string>

#include "cli.hpp"
#include "finite_values.hpp"
#include "core/report.hpp"
#include "image_stage_options.hpp"
#include "io/mesh_io.hpp"
#include "volume/susan3d.hpp"

namespace vseg {
namespace {

int run_corners(cli::Args& a) {
  const std::string in = a.positional("IN");
  const std::string out = a.take_string("--output");
  SusanParams p;
  p.radius_mm = a.take_double("--radius");
  p.t = a.take_double("--brightness-threshold");
  p.g_fraction = a.take_double("--geometric-threshold");
  p.min_compactness = a.take_double("--compactness");
  const bool verbose = a.take_flag("--verbose");
  a.finish();
  Volume<float> v = cli::read_stage_volume(in);
  SusanResult r;
  {
    StageTimer t("corners");
    r = susan_3d(v, p);
  }
  cli::require_finite_points(r.corners, in, "corner detection");
  write_points_xyz(out, r.corners);
  if (!is_quiet()) std::fprintf(stderr, "corners: %zu corners (mask %u voxels)\n", r.corners.size(), r.mask_size);
  if (verbose)
    for (std::size_t c = 0; c < r.corners.size(); ++c)
      std::printf("%.4f %.4f %.4f %.4f\n", r.corners.x[c], r.corners.y[c], r.corners.z[c], double(r.strength[c]));
  return 0;
}

const SusanParams kSusan{};

cli::Registrar reg{{
    .name = "corners",
    .stage = cli::Stage::image,
    .rank = 3,
    .usage = "IN",
    .summary = "3-D SUSAN corner points (world mm), §5.1",
    .options =
        {
            cli::required("-o, --output", "FILE.xyz", "corner points, one 'x y z' line each (world mm)"),
            cli::option("--radius", "MM", cli::num(kSusan.radius_mm), "radius r of the spherical SUSAN mask"),
            cli::option("--brightness-threshold", "T", cli::num(kSusan.t),
                        "brightness threshold t: similarity exp(-((I - I0)/t)^6), intensity units"),
            cli::option("--geometric-threshold", "FRACTION", cli::num(kSusan.g_fraction),
                        "geometric threshold g as a fraction of the mask size N: a corner has USAN < g N"),
            cli::option("--compactness", "C", cli::num(kSusan.min_compactness),
                        "USAN shape test: min eigenvalue ratio of its covariance (0 = off)"),
            cli::flag("--verbose", "print every corner with its strength on stdout"),
        },
    .run = run_corners,
}};

}  // namespace
}  // namespace vseg
