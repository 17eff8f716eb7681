// vseg slice VOLUME --axis x|y|z --index K -o slice.png [--window lo:hi] [--color]
//            [--overlay MASK ...] [--points P.xyz ...] [--depth VOXELS]
// A PNG of one slice: intensities through the window (default: the slice's min..max) in grey
// or, with --color, a blue-green-yellow ramp; every --overlay mask's non-zero voxels painted
// (red, then cyan, magenta, ...); every --points file's points within half a voxel of the slice
// drawn as small crosses (green, then orange, ...); --depth widens that slab to +-VOXELS. Pixels are square: the slice is resampled
// (nearest voxel) to the smaller of its two spacings divided by --scale (default 1). Axial slices (z) have anterior up,
// coronal/sagittal ones superior up.
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "cli.hpp"
#include "finite_values.hpp"
#include "image_stage_options.hpp"
#include "io/mesh_io.hpp"
#include "io/png.hpp"

namespace vseg {
namespace {

using RGB = std::array<std::uint8_t, 3>;

RGB ramp(double t) {  // t in [0,1]: dark blue -> teal -> green -> yellow
  t = std::clamp(t, 0.0, 1.0);
  const double stops[5][3] = {{0.05, 0.03, 0.3}, {0.1, 0.35, 0.6}, {0.15, 0.65, 0.5}, {0.6, 0.85, 0.2}, {1.0, 0.95, 0.3}};
  const double x = t * 4;
  const int a = std::min(int(x), 3);
  const double f = x - a;
  RGB c;
  for (int q = 0; q < 3; ++q) c[std::size_t(q)] = std::uint8_t(255 * (stops[a][q] * (1 - f) + stops[a + 1][q] * f) + 0.5);
  return c;
}

int run_slice(cli::Args& a) {
  const std::string in = a.positional("VOLUME");
  const std::string out = a.take_string("--output");
  const std::string axis = a.take_string("--axis");
  const long long index_arg = a.take_int("--index", -1);
  const std::string window = a.take_or("--window", "");
  const bool color = a.take_flag("--color");
  const double depth = a.take_double("--depth");
  const double scale = a.take_double("--scale");
  if (!(scale > 0 && scale <= 16)) throw Error("--scale must be in (0, 16]");
  std::vector<std::string> overlays, points;
  while (auto o = a.take("--overlay")) overlays.push_back(*o);
  while (auto p = a.take("--points")) points.push_back(*p);
  a.finish();
  const int ax = axis == "x" ? 0 : axis == "y" ? 1 : axis == "z" ? 2 : -1;
  if (ax < 0) throw Error("--axis must be x, y or z, got '" + axis + "'");
  const Volume<float> v = cli::read_stage_volume(in);
  const std::int64_t n_ax = v.dims[std::size_t(ax)];
  const std::int64_t K = index_arg < 0 ? n_ax / 2 : index_arg;
  if (K >= n_ax) throw Error("--index " + std::to_string(K) + " outside 0.." + std::to_string(n_ax - 1));
  // In-plane axes: u across, v down.
  const int au = ax == 0 ? 1 : 0, av = ax == 2 ? 1 : 2;
  const bool flip_v = ax != 2;  // superior up for coronal/sagittal
  const double su = v.spacing[au], sv = v.spacing[av], pix = std::min(su, sv) / scale;
  const std::int64_t nu = v.dims[std::size_t(au)], nv = v.dims[std::size_t(av)];
  const int W = int(std::lround(double(nu) * su / pix)), H = int(std::lround(double(nv) * sv / pix));
  auto voxel_of = [&](int x, int y) {
    std::int64_t u = std::min<std::int64_t>(nu - 1, std::int64_t((x + 0.5) * pix / su));
    std::int64_t w = std::min<std::int64_t>(nv - 1, std::int64_t((y + 0.5) * pix / sv));
    if (flip_v) w = nv - 1 - w;
    std::int64_t ijk[3];
    ijk[ax] = K;
    ijk[au] = u;
    ijk[av] = w;
    return v.index(ijk[0], ijk[1], ijk[2]);
  };
  double lo, hi;
  if (!window.empty()) {
    const auto c = window.find(':');
    if (c == std::string::npos) throw Error("--window expects lo:hi, got '" + window + "'");
    lo = cli::parse_numbers(window.substr(0, c), "--window")[0];
    hi = cli::parse_numbers(window.substr(c + 1), "--window")[0];
  } else {
    lo = INFINITY;
    hi = -INFINITY;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        const double s = v.data[voxel_of(x, y)];
        if (std::isfinite(s)) {
          lo = std::min(lo, s);
          hi = std::max(hi, s);
        }
      }
    if (!(hi > lo)) hi = lo + 1;
  }
  std::vector<std::uint8_t> px(std::size_t(W) * std::size_t(H) * 3);
  auto put = [&](int x, int y, RGB c) {
    if (x < 0 || y < 0 || x >= W || y >= H) return;
    std::copy(c.begin(), c.end(), px.begin() + std::ptrdiff_t(3 * (std::size_t(y) * std::size_t(W) + std::size_t(x))));
  };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double t = (double(v.data[voxel_of(x, y)]) - lo) / (hi - lo);
      if (color) {
        put(x, y, ramp(t));
      } else {
        const std::uint8_t g = std::uint8_t(std::lround(255 * std::clamp(t, 0.0, 1.0)));
        put(x, y, {g, g, g});
      }
    }
  const RGB mask_colors[] = {{255, 40, 40}, {40, 230, 255}, {255, 60, 255}, {255, 255, 60}};
  for (std::size_t o = 0; o < overlays.size(); ++o) {
    const AnyVolume m = read_volume(overlays[o]);
    if (!grid_of(m).same_geometry(v.grid()) && grid_of(m).dims != v.dims)
      fail(overlays[o], "not on the grid of " + in);
    const Volume<float> mf = convert_volume<float>(m);
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        if (mf.data[voxel_of(x, y)] != 0) put(x, y, mask_colors[o % 4]);
  }
  const RGB point_colors[] = {{40, 255, 40}, {255, 150, 0}, {255, 255, 255}};
  for (std::size_t f = 0; f < points.size(); ++f) {
    const Points P = read_points_xyz(points[f]);
    for (std::size_t q = 0; q < P.size(); ++q) {
      const Vec3 idx = v.world_to_index(P[q]);
      if (std::abs(idx[ax] - double(K)) > depth) continue;
      double vv = idx[av];
      if (flip_v) vv = double(nv - 1) - vv;
      const int x = int(std::floor((idx[au] + 0.5) * su / pix)), y = int(std::floor((vv + 0.5) * sv / pix));
      for (int d = -2; d <= 2; ++d) {
        put(x + d, y, point_colors[f % 3]);
        put(x, y + d, point_colors[f % 3]);
      }
    }
  }
  write_png(out, W, H, 3, px);
  return 0;
}

cli::Registrar reg{{
    .name = "slice",
    .stage = cli::Stage::image,
    .rank = 6,
    .usage = "VOLUME",
    .summary = "PNG of one slice with optional edge/corner overlays",
    .options =
        {
            cli::required("-o, --output", "FILE.png", "the slice image (RGB PNG, square pixels)"),
            cli::option("--axis", "x|y|z", "z", "slice normal: z axial (anterior up), x/y sagittal/coronal (superior up)"),
            cli::described("--index", "K", "the middle slice", "slice index along --axis, 0-based"),
            cli::described("--window", "LO:HI", "the slice's min..max", "intensities mapped to black..white"),
            cli::flag("--color", "a blue-green-yellow ramp instead of grey"),
            cli::described("--overlay", "MASK", "none", "paint MASK's non-zero voxels (red, then cyan, magenta, ...)")
                .repeated(),
            cli::described("--points", "FILE.xyz", "none", "draw the points near the slice as crosses (green, orange, ...)")
                .repeated(),
            cli::option("--depth", "VOXELS", "0.5", "points within +-VOXELS of the slice are drawn"),
            cli::option("--scale", "S", "1", "pixel = the smaller in-plane spacing / S (0 < S <= 16)"),
        },
    .run = run_slice,
}};

}  // namespace
}  // namespace vseg
