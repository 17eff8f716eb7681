// vseg fcm IN -o LABELS [--classes K] [--fuzziness M] [--seed S] [--iterations N] [--tol T]:
// the voxel FCM baseline (vseg/voxel_fcm.hpp).
#include <cstdio>

#include "cli.hpp"
#include "finite_values.hpp"
#include "core/error.hpp"
#include "core/report.hpp"
#include "io/volume_io.hpp"
#include "vseg/voxel_fcm.hpp"

namespace vseg {
namespace {

int run_fcm(cli::Args& a) {
  std::string in = a.positional("IN");
  const std::string out = a.take_string("--output");
  const long long k = a.take_int("--classes");
  cluster::FcmOptions opt;
  opt.m = a.take_double("--fuzziness");
  opt.seed = std::uint64_t(a.take_int("--seed"));
  opt.max_iter = int(a.take_int("--iterations"));
  opt.tol = a.take_double("--tol");
  a.finish();
  if (!is_volume_path(out)) fail(out, "unsupported volume output format");
  if (k < 1 || k > 64) throw Error("--classes must be in 1..64");
  if (!(opt.m > 1)) throw Error("--fuzziness must be > 1");
  if (opt.max_iter < 1) throw Error("--iterations must be >= 1");
  Volume<float> vol;
  {
    StageTimer t("read");
    vol = cli::read_stage_volume(in);
  }
  VoxelFcmResult r;
  {
    StageTimer t("voxel fcm");
    r = voxel_fcm(vol, int(k), opt);
  }
  write_volume(out, convert_volume<std::uint8_t>(r.labels));
  std::printf("wrote %s: %lld classes after %d iterations; centres", out.c_str(), k, r.iterations);
  for (double c : r.centers) std::printf(" %.6g", c);
  std::printf("\n");
  return 0;
}

const cluster::FcmOptions kFcm{};

cli::Registrar reg_fcm{{
    .name = "fcm",
    .stage = cli::Stage::baselines,
    .rank = 3,
    .usage = "IN",
    .summary = "voxel fuzzy C-means baseline (§6.3): label volume 1..K by increasing class intensity",
    .options =
        {
            cli::required("-o, --output", "FILE", "uint8 label volume on the input grid, labels 1..K"),
            cli::option("--classes", "K", "3", "number of classes K (1..64)"),
            cli::option("--fuzziness", "M", cli::num(kFcm.m), "fuzziness exponent m of the memberships (> 1)"),
            cli::option("--seed", "S", cli::num(kFcm.seed), "k-means++ seed of the initial centres"),
            cli::option("--iterations", "N", cli::num(kFcm.max_iter), "maximum FCM iterations"),
            cli::option("--tol", "T", cli::num(kFcm.tol), "stop when the largest centre move is below T times the intensity range"),
        },
    .run = run_fcm,
}};

}  // namespace
}  // namespace vseg
