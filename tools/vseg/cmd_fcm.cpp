// vseg fcm IN --classes K -o LABELS [--m 1.5] [--seed S] [--max-iter N]: voxel FCM baseline.
#include <cstdio>

#include "cli.hpp"
#include "core/error.hpp"
#include "core/report.hpp"
#include "io/volume_io.hpp"
#include "vseg/voxel_fcm.hpp"

namespace vseg {
namespace {

int run_fcm(cli::Args& a) {
  std::string in = a.positional("IN");
  long long k = a.take_int("--classes", 3);
  std::string out = a.take_or("-o", a.take_or("--output", ""));
  cluster::FcmOptions opt;
  opt.m = a.take_double("--m", 1.5);
  opt.seed = std::uint64_t(a.take_int("--seed", 1));
  opt.max_iter = int(a.take_int("--max-iter", 100));
  a.finish();
  if (out.empty()) throw Error("fcm: -o LABELS is required");
  if (!is_volume_path(out)) fail(out, "unsupported volume output format");
  if (k < 1 || k > 64) throw Error("fcm: --classes must be in 1..64");
  Volume<float> vol;
  {
    StageTimer t("read");
    vol = convert_volume<float>(read_volume(in));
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

cli::Registrar reg_fcm{{"fcm", "IN --classes K -o LABELS [--m 1.5] [--seed S] [--max-iter N]",
                        "voxel fuzzy C-means baseline: label volume 1..K by increasing class intensity", run_fcm}};

}  // namespace
}  // namespace vseg
