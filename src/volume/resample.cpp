// Separable resampling (definitions in resample.hpp).
#include "volume/resample.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace vseg {

namespace {

// Keys' cubic convolution kernel, a = -1/2.
double keys_cubic(double t) {
  t = std::abs(t);
  if (t <= 1) return (1.5 * t - 2.5) * t * t + 1;
  if (t < 2) return ((-0.5 * t + 2.5) * t - 4) * t + 2;
  return 0;
}

int taps_of(ResampleKernel k) { return k == ResampleKernel::nearest ? 1 : k == ResampleKernel::linear ? 2 : 4; }

// The taps of one output index along one axis: input indices (clamped) and weights.
struct Taps {
  std::int64_t index[4];
  double weight[4];
};

Taps taps_at(double x, std::int64_t n, ResampleKernel k) {
  Taps t{};
  auto clampi = [n](std::int64_t i) { return std::clamp<std::int64_t>(i, 0, n - 1); };
  if (k == ResampleKernel::nearest) {
    t.index[0] = clampi(std::int64_t(std::ceil(x - 0.5)));
    t.weight[0] = 1;
    return t;
  }
  const double f = std::floor(x);
  const std::int64_t i0 = std::int64_t(f);
  const double u = x - f;
  if (k == ResampleKernel::linear) {
    t.index[0] = clampi(i0), t.weight[0] = 1 - u;
    t.index[1] = clampi(i0 + 1), t.weight[1] = u;
    return t;
  }
  for (int q = 0; q < 4; ++q) {
    t.index[q] = clampi(i0 - 1 + q);
    t.weight[q] = keys_cubic(u - double(q - 1));
  }
  return t;
}

// Continuous input index of output index i along an axis: n input voxels of spacing s,
// m output voxels of spacing s2, centres of the boxes aligned.
double input_coordinate(std::int64_t i, std::int64_t n, double s, std::int64_t m, double s2) {
  return double(n - 1) / 2 + (double(i) - double(m - 1) / 2) * (s2 / s);
}

std::vector<Taps> axis_taps(std::int64_t n, double s, std::int64_t m, double s2, ResampleKernel k) {
  std::vector<Taps> t(static_cast<std::size_t>(m));
  for (std::int64_t i = 0; i < m; ++i) t[std::size_t(i)] = taps_at(input_coordinate(i, n, s, m, s2), n, k);
  return t;
}

Vec3 box_centre(const Grid& g) {
  return g.index_to_world({double(g.nx() - 1) / 2, double(g.ny() - 1) / 2, double(g.nz() - 1) / 2});
}

void check_target(const Grid& in, const Grid& out) {
  validate_grid(out, "resample");
  const Vec3 a = box_centre(in), b = box_centre(out);
  const double scale = 1 + norm(a) + norm(in.spacing) * double(std::max({in.nx(), in.ny(), in.nz()}));
  bool same_dir = true;
  for (std::size_t q = 0; q < 9; ++q) same_dir = same_dir && std::abs(in.direction.m[q] - out.direction.m[q]) <= 1e-12;
  if (!same_dir || norm(a - b) > 1e-9 * scale)
    throw Error("resample: the target grid must keep the input's direction and box centre (resampled_grid_by_*)");
}

Grid with_box_centre(const Grid& in, std::array<std::int64_t, 3> dims, Vec3 spacing) {
  Grid g = in;
  g.dims = dims;
  g.spacing = spacing;
  g.origin = in.origin;
  const Vec3 c = box_centre(in);
  g.origin = c - g.direction * Vec3{spacing.x * double(dims[0] - 1) / 2, spacing.y * double(dims[1] - 1) / 2,
                                    spacing.z * double(dims[2] - 1) / 2};
  validate_grid(g, "resample");
  return g;
}

// One 1-D pass along `axis`: src has dims d, the result has d with d[axis] = taps.size().
Volume<float> resample_axis(const Volume<float>& src, int axis, const std::vector<Taps>& taps, int ntaps) {
  Grid g = src.grid();
  g.dims[std::size_t(axis)] = std::int64_t(taps.size());
  Volume<float> out(g, uninitialized);
  const std::int64_t nx = src.nx(), ny = src.ny(), nz = src.nz();
  const std::int64_t mx = out.nx(), my = out.ny(), mz = out.nz();
  const float* s = src.data.data();
  float* o = out.data.data();
  if (axis == 0) {
#pragma omp parallel for schedule(static)
    for (std::int64_t l = 0; l < ny * nz; ++l) {
      const float* line = s + l * nx;
      float* ol = o + l * mx;
      for (std::int64_t i = 0; i < mx; ++i) {
        const Taps& t = taps[std::size_t(i)];
        double v = 0;
        for (int q = 0; q < ntaps; ++q) v += t.weight[q] * double(line[t.index[q]]);
        ol[i] = float(v);
      }
    }
  } else {
    // Rows of nx contiguous floats; the output row (j', k') is a weighted sum of input rows.
#pragma omp parallel
    {
      std::vector<double> acc(static_cast<std::size_t>(nx));
#pragma omp for schedule(static)
      for (std::int64_t r = 0; r < my * mz; ++r) {
        const std::int64_t j = r % my, k = r / my;
        std::fill(acc.begin(), acc.end(), 0.0);
        const Taps& t = taps[std::size_t(axis == 1 ? j : k)];
        for (int q = 0; q < ntaps; ++q) {
          const std::int64_t jj = axis == 1 ? t.index[q] : j, kk = axis == 1 ? k : t.index[q];
          const float* row = s + nx * (jj + ny * kk);
          const double w = t.weight[q];
          for (std::int64_t i = 0; i < nx; ++i) acc[std::size_t(i)] += w * double(row[i]);
        }
        float* orow = o + nx * (j + my * k);
        for (std::int64_t i = 0; i < nx; ++i) orow[i] = float(acc[std::size_t(i)]);
      }
    }
  }
  return out;
}

}  // namespace

ResampleKernel parse_resample_kernel(const std::string& name) {
  if (name == "nearest") return ResampleKernel::nearest;
  if (name == "linear" || name == "trilinear") return ResampleKernel::linear;
  if (name == "cubic") return ResampleKernel::cubic;
  throw Error("unknown interpolation '" + name + "' (nearest, linear or cubic)");
}

const char* resample_kernel_name(ResampleKernel k) {
  return k == ResampleKernel::nearest ? "nearest" : k == ResampleKernel::linear ? "linear" : "cubic";
}

Grid resampled_grid_by_size(const Grid& in, const std::array<std::int64_t, 3>& dims) {
  for (std::int64_t d : dims)
    if (d < 1) throw Error("resample: dimensions must be >= 1, got " + std::to_string(d));
  const Vec3 s{in.spacing.x * double(in.nx()) / double(dims[0]), in.spacing.y * double(in.ny()) / double(dims[1]),
               in.spacing.z * double(in.nz()) / double(dims[2])};
  return with_box_centre(in, dims, s);
}

Grid resampled_grid_by_spacing(const Grid& in, Vec3 spacing_mm) {
  std::array<std::int64_t, 3> dims{};
  for (int a = 0; a < 3; ++a) {
    const double s = spacing_mm[a];
    if (!(s > 0) || !std::isfinite(s)) throw Error("resample: spacing must be > 0, got " + std::to_string(s));
    const double m = std::round(double(in.dims[std::size_t(a)]) * in.spacing[a] / s);
    if (!(m < 1e9)) throw Error("resample: spacing " + std::to_string(s) + " mm gives too many voxels");
    dims[std::size_t(a)] = std::max<std::int64_t>(1, std::int64_t(m));
  }
  return with_box_centre(in, dims, spacing_mm);
}

Volume<float> resample(const Volume<float>& in, const Grid& out_grid, ResampleKernel kernel) {
  check_target(in.grid(), out_grid);
  const int ntaps = taps_of(kernel);
  // Each axis whose samples fall on the input voxels (same count and spacing) is skipped.
  Volume<float> cur;
  const Volume<float>* src = &in;
  for (int a = 0; a < 3; ++a) {
    const std::int64_t n = in.dims[std::size_t(a)], m = out_grid.dims[std::size_t(a)];
    if (n == m && in.spacing[a] == out_grid.spacing[a]) continue;
    cur = resample_axis(*src, a, axis_taps(n, in.spacing[a], m, out_grid.spacing[a], kernel), ntaps);
    src = &cur;
  }
  Volume<float> out = src == &in ? in : std::move(cur);
  static_cast<Grid&>(out) = out_grid;
  return out;
}

Volume<float> resample_reference(const Volume<float>& in, const Grid& out_grid, ResampleKernel kernel) {
  check_target(in.grid(), out_grid);
  const int ntaps = taps_of(kernel);
  Volume<float> out(out_grid);
  for (std::int64_t k = 0; k < out.nz(); ++k)
    for (std::int64_t j = 0; j < out.ny(); ++j)
      for (std::int64_t i = 0; i < out.nx(); ++i) {
        const Taps tx = taps_at(input_coordinate(i, in.nx(), in.spacing.x, out.nx(), out.spacing.x), in.nx(), kernel);
        const Taps ty = taps_at(input_coordinate(j, in.ny(), in.spacing.y, out.ny(), out.spacing.y), in.ny(), kernel);
        const Taps tz = taps_at(input_coordinate(k, in.nz(), in.spacing.z, out.nz(), out.spacing.z), in.nz(), kernel);
        double v = 0;
        for (int c = 0; c < ntaps; ++c)
          for (int b = 0; b < ntaps; ++b)
            for (int a = 0; a < ntaps; ++a)
              v += tx.weight[a] * ty.weight[b] * tz.weight[c] * double(in(tx.index[a], ty.index[b], tz.index[c]));
        out(i, j, k) = float(v);
      }
  return out;
}

}  // namespace vseg
