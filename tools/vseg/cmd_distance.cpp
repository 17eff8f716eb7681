// vseg distance MASK -o OUT [--squared]: exact Euclidean distance (mm, float32) from every
// voxel to the nearest non-zero voxel of MASK, anisotropic spacing respected.
#include <string>

#include "cli.hpp"
#include "core/report.hpp"
#include "image_stage_options.hpp"
#include "volume/edt.hpp"

namespace vseg {
namespace {

int run_distance(cli::Args& a) {
  const std::string in = a.positional("MASK");
  const std::string out = a.take_string("--output");
  const bool squared = a.take_flag("--squared");
  a.finish();
  const AnyVolume any = read_volume(in);
  Volume<std::uint8_t> m;
  static_cast<Grid&>(m) = grid_of(any);
  m.data.resize(m.num_voxels());
  std::visit([&](const auto& v) {
    for (std::size_t n = 0; n < v.data.size(); ++n) m.data[n] = v.data[n] != 0;
  }, any);
  StageTimer t("distance");
  if (squared) {
    Volume<float> f(m.grid());
    const Volume<double> d2 = edt_squared(m);
    for (std::size_t n = 0; n < f.data.size(); ++n) f.data[n] = float(d2.data[n]);
    t.stop();
    write_volume(out, f);
  } else {
    const Volume<float> d = edt(m);
    t.stop();
    write_volume(out, d);
  }
  return 0;
}

cli::Registrar reg{{
    .name = "distance",
    .stage = cli::Stage::image,
    .rank = 4,
    .usage = "MASK",
    .summary = "exact Euclidean distance (mm) to the nearest non-zero voxel",
    .options =
        {
            cli::required("-o, --output", "FILE", "float32 distance volume on the grid of MASK, mm"),
            cli::flag("--squared", "write the squared distance (mm^2)"),
        },
    .run = run_distance,
}};

}  // namespace
}  // namespace vseg
