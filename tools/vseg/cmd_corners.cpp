// vseg corners IN -o OUT.xyz [--radius MM] [--t T] [--g FRACTION] [--compactness C]
// 3-D SUSAN corners, written as world-mm points; strengths are printed with --verbose.
#include <cstdio>
#include <string>

#include "cli.hpp"
#include "core/report.hpp"
#include "image_stage_options.hpp"
#include "io/mesh_io.hpp"
#include "volume/susan3d.hpp"

namespace vseg {
namespace {

int run_corners(cli::Args& a) {
  const std::string in = a.positional("IN");
  const std::string out = a.take_or("-o", "");
  if (out.empty()) throw Error("corners: -o OUT.xyz is required");
  SusanParams p;
  p.radius_mm = a.take_double("--radius", p.radius_mm);
  p.t = a.take_double("--t", p.t);
  p.g_fraction = a.take_double("--g", p.g_fraction);
  p.min_compactness = a.take_double("--compactness", p.min_compactness);
  const bool verbose = a.take_flag("--verbose");
  a.finish();
  Volume<float> v = cli::read_float_volume(in);
  SusanResult r;
  {
    StageTimer t("corners");
    r = susan_3d(v, p);
  }
  write_points_xyz(out, r.corners);
  if (!is_quiet()) std::fprintf(stderr, "corners: %zu corners (mask %u voxels)\n", r.corners.size(), r.mask_size);
  if (verbose)
    for (std::size_t c = 0; c < r.corners.size(); ++c)
      std::printf("%.4f %.4f %.4f %.4f\n", r.corners.x[c], r.corners.y[c], r.corners.z[c], double(r.strength[c]));
  return 0;
}

cli::Registrar reg{{"corners", "IN -o OUT.xyz [--radius MM --t T --g FRACTION --compactness C --verbose]",
                    "3-D SUSAN corner points (world mm)", run_corners}};

}  // namespace
}  // namespace vseg
