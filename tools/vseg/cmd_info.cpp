// vseg info FILE: geometry and a value summary of a volume.
//
// Output (stable, one "key: value" per line; numbers %.6g unless integral voxels):
//   file:        head.nii.gz
//   dims:        256 x 256 x 108
//   voxels:      7077888
//   spacing:     0.957 x 0.957 x 1.5 mm
//   origin:      -122 -122 0 mm (LPS)
//   direction:   [1 0 0; 0 1 0; 0 0 1]     (rows; columns are the i, j, k axes)
//   extent:      245 x 245 x 160.5 mm      (dims * spacing)
//   type:        int16
//   range:       -1024 .. 2986
//   mean:        -512.3   std: 480.1
//   percentiles: p1 = -1024  p50 = -980  p99 = 1350
//   histogram:   10 bins over [min, max]
//     [   -1024,   -622.9)  4512345  ##########################################
//     ...
// Percentile p is the sorted value at 0-based rank floor(p/100 * (n - 1)).
// NaN and infinite voxels (float volumes) are left out of the statistics and counted on a
// "non-finite:" line.
#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "cli.hpp"
#include "cli_mesh.hpp"
#include "finite_values.hpp"
#include "core/error.hpp"
#include "io/volume_io.hpp"

namespace vseg {
namespace {

template <class T>
std::string fmt_value(double v) {
  char b[48];
  if constexpr (std::is_integral_v<T>) std::snprintf(b, sizeof b, "%.0f", v);
  else std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

template <class T>
void print_values(const Volume<T>& v) {
  std::vector<T> vals;
  vals.reserve(v.data.size());
  std::size_t nan_count = 0;
  for (T x : v.data) {
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(x)) { ++nan_count; continue; }
    }
    vals.push_back(x);
  }
  std::printf("type:        %s\n", dtype_name(v.dtype()));
  if (nan_count) std::printf("non-finite:  %zu voxels (NaN or infinite; left out below)\n", nan_count);
  if (vals.empty()) {
    std::printf("range:       (no finite values)\n");
    return;
  }
  const std::size_t n = vals.size();
  auto [mn_it, mx_it] = std::minmax_element(vals.begin(), vals.end());
  const double mn = double(*mn_it), mx = double(*mx_it);
  // The sums run on values scaled by a power of two, 2^-e with max |value| < 2^e: exact for
  // ordinary volumes (the same figures as unscaled sums), and finite for values near the
  // double range, where x - mean or sum x would overflow.
  int e = 0;
  std::frexp(std::max(std::abs(mn), std::abs(mx)), &e);
  auto sc = [e](double x) { return std::ldexp(x, -e); };
  double sum = 0, sum2 = 0;
  for (T x : vals) sum += sc(double(x));
  const double mean_s = sum / double(n), mean = std::ldexp(mean_s, e);
  for (T x : vals) sum2 += (sc(double(x)) - mean_s) * (sc(double(x)) - mean_s);
  const double sd = std::ldexp(std::sqrt(sum2 / double(n)), e);
  std::printf("range:       %s .. %s\n", fmt_value<T>(mn).c_str(), fmt_value<T>(mx).c_str());
  std::printf("mean:        %.6g   std: %.6g\n", mean, sd);

  // Histogram before the percentiles (nth_element reorders vals).
  const int bins = 10;
  std::vector<std::size_t> count(bins, 0);
  const double width_s = (sc(mx) - sc(mn)) / bins;
  for (T x : vals) {
    int b = width_s > 0 ? int((sc(double(x)) - sc(mn)) / width_s) : 0;
    count[std::size_t(std::clamp(b, 0, bins - 1))]++;
  }
  std::vector<double> pct;
  for (double p : {1.0, 50.0, 99.0}) {
    std::size_t rank = std::size_t(std::floor(p / 100.0 * double(n - 1)));
    std::nth_element(vals.begin(), vals.begin() + std::ptrdiff_t(rank), vals.end());
    pct.push_back(double(vals[rank]));
  }
  std::printf("percentiles: p1 = %s  p50 = %s  p99 = %s\n", fmt_value<T>(pct[0]).c_str(),
              fmt_value<T>(pct[1]).c_str(), fmt_value<T>(pct[2]).c_str());
  std::printf("histogram:   %d bins over [min, max]\n", bins);
  const std::size_t peak = *std::max_element(count.begin(), count.end());
  for (int b = 0; b < bins; ++b) {
    double lo = std::ldexp(sc(mn) + width_s * b, e), hi = b == bins - 1 ? mx : std::ldexp(sc(mn) + width_s * (b + 1), e);
    int bar = peak ? int(std::lround(40.0 * double(count[std::size_t(b)]) / double(peak))) : 0;
    std::printf("  [%10.5g, %10.5g%c %10zu  %s\n", lo, hi, b == bins - 1 ? ']' : ')', count[std::size_t(b)],
                std::string(std::size_t(bar), '#').c_str());
  }
}

int run_info(cli::Args& a) {
  std::string path = a.positional("FILE");
  a.finish();
  if (!is_volume_path(path)) {
    if (cli::is_mesh_path(path)) {
      const cli::AnyMesh m = cli::read_any_mesh(path);
      if (!m.has_tets) cli::require_finite_measures(path, m.tris);
      cli::print_mesh_info(path, m);
      return 0;
    }
    fail(path, "neither a volume nor a mesh file (unknown extension; see vseg convert --help for the formats)");
  }
  AnyVolume vol = read_volume(path);
  const Grid& g = grid_of(vol);
  std::printf("file:        %s\n", path.c_str());
  std::printf("dims:        %" PRId64 " x %" PRId64 " x %" PRId64 "\n", g.dims[0], g.dims[1], g.dims[2]);
  std::printf("voxels:      %zu\n", g.num_voxels());
  std::printf("spacing:     %.6g x %.6g x %.6g mm\n", g.spacing.x, g.spacing.y, g.spacing.z);
  std::printf("origin:      %.6g %.6g %.6g mm (LPS)\n", g.origin.x, g.origin.y, g.origin.z);
  auto z = [](double d) { return std::abs(d) < 5e-16 ? 0.0 : d; };  // no "-0" or 1e-17 noise
  std::printf("direction:   [%.6g %.6g %.6g; %.6g %.6g %.6g; %.6g %.6g %.6g]\n", z(g.direction.m[0]),
              z(g.direction.m[1]), z(g.direction.m[2]), z(g.direction.m[3]), z(g.direction.m[4]),
              z(g.direction.m[5]), z(g.direction.m[6]), z(g.direction.m[7]), z(g.direction.m[8]));
  std::printf("extent:      %.6g x %.6g x %.6g mm\n", double(g.dims[0]) * g.spacing.x, double(g.dims[1]) * g.spacing.y,
              double(g.dims[2]) * g.spacing.z);
  std::visit([](const auto& v) { print_values(v); }, vol);
  return 0;
}

cli::Registrar reg_info{{
    .name = "info",
    .stage = cli::Stage::data,
    .rank = 1,
    .usage = "FILE",
    .summary = "a volume's dims, spacing, origin, direction, type, value range and histogram; a mesh's counts",
    .run = run_info,
    .details = {"Meshes (.stl .ply .off .obj .mesh .msh): points, triangles or tets, bounds, labels, and for",
                "triangle meshes topology, area and enclosed volume."},
}};

}  // namespace
}  // namespace vseg
