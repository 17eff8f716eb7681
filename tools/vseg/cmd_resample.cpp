// vseg resample IN -o OUT (--size NX,NY,NZ | --spacing SX,SY,SZ) [--interpolation K]:
// a volume on a finer or coarser grid over the same image box (volume/resample.hpp), e.g.
// a 256 x 256 x 108 CT as the 512 x 512 x 216 of a clinical scan. The voxel type is kept
// (integer types rounded and saturated); the output is written atomically.
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "cli.hpp"
#include "core/error.hpp"
#include "core/file_util.hpp"
#include "io/volume_io.hpp"
#include "volume/resample.hpp"

namespace vseg {
namespace {

std::vector<double> parse_triple(const std::string& opt, const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) {
    std::size_t used = 0;
    double x = 0;
    try {
      x = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != part.size()) throw Error(opt + ": expected three numbers A,B,C, got '" + text + "'");
    v.push_back(x);
  }
  if (v.size() != 3) throw Error(opt + ": expected three numbers A,B,C, got '" + text + "'");
  return v;
}

int run_resample(cli::Args& a) {
  const std::string in = a.positional("IN");
  const std::string out = a.take_string("--output");
  const auto size = a.take("--size");
  const auto spacing = a.take("--spacing");
  const ResampleKernel kernel = parse_resample_kernel(a.take_string("--interpolation"));
  a.finish();
  if (bool(size) == bool(spacing)) throw Error("give either --size or --spacing");
  if (!is_volume_path(out) || file_extension(out) == ".nrrd" || file_extension(out) == ".nhdr")
    fail(out, "unsupported output format '" + file_extension(out) + "' (write: .nii .nii.gz .mha .mhd .inr .inr.gz .raw)");
  std::array<std::int64_t, 3> dims{};
  Vec3 sp{};
  if (size) {
    const std::vector<double> d = parse_triple("--size", *size);
    for (int q = 0; q < 3; ++q) {
      if (!(d[std::size_t(q)] >= 1 && d[std::size_t(q)] <= 32767 && d[std::size_t(q)] == std::floor(d[std::size_t(q)])))
        throw Error("--size: expected integers in 1..32767, got '" + *size + "'");
      dims[std::size_t(q)] = std::int64_t(d[std::size_t(q)]);
    }
  } else {
    const std::vector<double> s = parse_triple("--spacing", *spacing);
    for (int q = 0; q < 3; ++q)
      if (!(s[std::size_t(q)] > 0) || !std::isfinite(s[std::size_t(q)]))
        throw Error("--spacing: expected positive millimetres, got '" + *spacing + "'");
    sp = {s[0], s[1], s[2]};
  }
  AnyVolume vol = read_volume(in);
  const Grid target = size ? resampled_grid_by_size(grid_of(vol), dims) : resampled_grid_by_spacing(grid_of(vol), sp);
  validate_grid(target, out);
  const DType type = dtype_of(vol);
  Volume<float> r;
  {
    const Volume<float> f = convert_volume<float>(vol);
    vol = Volume<std::uint8_t>();  // release the input before the passes allocate
    r = resample(f, target, kernel);
  }
  switch (type) {
    case DType::u8: write_volume(out, convert_volume<std::uint8_t>(r)); break;
    case DType::i16: write_volume(out, convert_volume<std::int16_t>(r)); break;
    case DType::u16: write_volume(out, convert_volume<std::uint16_t>(r)); break;
    case DType::i32: write_volume(out, convert_volume<std::int32_t>(r)); break;
    case DType::f32: write_volume(out, r); break;
    case DType::f64: write_volume(out, convert_volume<double>(r)); break;
  }
  std::printf("wrote %s (%lld x %lld x %lld, spacing %g x %g x %g mm, %s, %s)\n", out.c_str(), (long long)target.dims[0],
              (long long)target.dims[1], (long long)target.dims[2], target.spacing.x, target.spacing.y, target.spacing.z,
              dtype_name(type), resample_kernel_name(kernel));
  return 0;
}

cli::Registrar reg_resample{{
    .name = "resample",
    .stage = cli::Stage::data,
    .rank = 4,
    .usage = "IN",
    .summary = "a volume on a grid of other dimensions or spacing over the same image box",
    .options =
        {
            cli::required("-o, --output", "FILE", "output volume (its extension picks the format)"),
            cli::described("--size", "NX,NY,NZ", "none", "new dimensions (spacing scaled to keep the image box)"),
            cli::described("--spacing", "SX,SY,SZ", "none", "new spacing in mm (dimensions rounded to keep the box)"),
            cli::option("--interpolation", "K", "linear", "nearest (labels), linear (trilinear) or cubic (Catmull-Rom)"),
        },
    .run = run_resample,
    .details = {"Give exactly one of --size and --spacing. The box centre and the direction are kept."},
}};

}  // namespace
}  // namespace vseg
