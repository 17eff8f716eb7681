// vseg cut VOLUME --classes K -o LABELS [--lambda 1] [--sigma auto] [--seed 1] [--max-samples 200000]
// Segments a volume into K intensity classes: GMM data terms + Potts α-expansion on the
// 6-connected grid (cluster/grid_segmentation.hpp). LABELS is a uint8 volume on the input
// grid, labels 0..K-1 by increasing class mean. Prints the class model and energies.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cli.hpp"
#include "finite_values.hpp"
#include "cluster/grid_segmentation.hpp"
#include "core/error.hpp"
#include "core/report.hpp"
#include "io/volume_io.hpp"

namespace vseg {
namespace {

int run_cut(cli::Args& a) {
  std::string in = a.positional("VOLUME");
  const std::string out = a.take_string("--output");
  cluster::GridSegmentationOptions o;
  o.classes = int(a.take_int("--classes"));
  o.lambda = a.take_double("--lambda");
  o.sigma = a.take_double("--sigma", 0.0);
  o.gmm.seed = std::uint64_t(a.take_int("--seed"));
  const long long max_samples = a.take_int("--max-samples");
  a.finish();
  if (o.classes < 1 || o.classes > 255) throw Error("--classes must be in 1..255");
  if (!(o.lambda >= 0)) throw Error("--lambda must be >= 0");
  if (max_samples < 1) throw Error("--max-samples must be >= 1");
  o.max_samples = std::size_t(max_samples);
  if (!is_volume_path(out)) fail(out, "unsupported output volume format");
  Volume<float> v;
  {
    StageTimer t("read");
    v = cli::read_stage_volume(in);
  }
  cluster::GridSegmentation seg;
  {
    StageTimer t("gmm + alpha-expansion");
    seg = cluster::segment_grid(v.dims, {v.spacing.x, v.spacing.y, v.spacing.z}, v.data.data(), o);
  }
  Volume<std::uint8_t> lab(v.grid());
  std::vector<std::size_t> count(seg.model.k, 0);
  for (std::size_t p = 0; p < lab.data.size(); ++p) {
    lab.data[p] = std::uint8_t(seg.labels[p]);
    ++count[seg.labels[p]];
  }
  {
    StageTimer t("write");
    write_volume(out, lab);
  }
  for (int k = 0; k < seg.model.k; ++k)
    std::printf("class %d: weight %.4f  mean %.6g  sd %.6g  voxels %zu\n", k, seg.model.weights[k], seg.model.means[k],
                std::sqrt(seg.model.covs[k]), count[k]);
  std::printf("sigma: %.6g  lambda: %.6g\n", seg.sigma, o.lambda);
  std::printf("energy: gmm labels %.10g -> alpha-expansion %.10g (%d cycles)\n", seg.energy_init, seg.energy, seg.cycles);
  return 0;
}

const cluster::GridSegmentationOptions kCut{};

cli::Registrar reg{{
    .name = "cut",
    .stage = cli::Stage::baselines,
    .rank = 5,
    .usage = "VOLUME",
    .summary = "segment a volume: GMM data terms + alpha-expansion on the 6-connected grid",
    .options =
        {
            cli::required("-o, --output", "FILE", "uint8 label volume on the input grid, 0..K-1 by increasing class mean"),
            cli::required("--classes", "K", "number of intensity classes K (1..255)"),
            cli::option("--lambda", "L", cli::num(kCut.lambda), "Potts smoothness weight of the pairwise term (>= 0)"),
            cli::described("--sigma", "S", "RMS of the 6-neighbour differences",
                           "intensity scale of the pairwise weight lambda exp(-(Ip - Iq)^2 / 2 sigma^2) / dist"),
            cli::option("--seed", "S", cli::num(kCut.gmm.seed), "k-means++ seed of the GMM initialisation"),
            cli::option("--max-samples", "N", cli::num(kCut.max_samples), "voxels sampled for the GMM fit"),
        },
    .run = run_cut,
}};

}  // namespace
}  // namespace vseg
