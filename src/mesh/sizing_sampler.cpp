// Trilinear, clamped sampling of the sizing volume; see sizing_sampler.hpp.
#include "mesh/sizing_sampler.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace vseg {

SizingSampler::SizingSampler(const Volume<float>& h, double h_floor)
    : h_(&h), to_index_(inverse(h.index_to_world_matrix())), floor_(h_floor) {
  if (h.num_voxels() == 0 || h.data.size() != h.num_voxels())
    throw Error("sizing sampler: the sizing volume is empty");
  if (!(h_floor > 0)) throw Error("sizing sampler: h_floor must be > 0");
  for (float v : h.data)
    if (double(v) > max_h_) max_h_ = double(v);  // NaN compares false and is skipped
  max_h_ = std::max(max_h_, floor_);
}

namespace {

// Continuous index on one axis, clamped to [0, n-1], split into the lower voxel and the
// fraction towards the next one (i0 <= n-2 when n >= 2, so i0 + 1 is always a voxel).
inline void axis_cell(double q, std::int64_t n, std::int64_t& i0, double& f) {
  if (!(q > 0)) q = 0;  // NaN coordinates land on voxel 0
  const double top = double(n - 1);
  if (q > top) q = top;
  i0 = std::min<std::int64_t>(std::int64_t(q), std::max<std::int64_t>(n - 2, 0));
  f = q - double(i0);
}

// (1 - f) lo() + f hi(), not evaluating the side of weight 0 (0 * inf would be NaN).
template <class Lo, class Hi>
inline double lerp_lazy(double f, Lo&& lo, Hi&& hi) {
  if (f == 0) return lo();
  if (f == 1) return hi();
  return (1 - f) * lo() + f * hi();
}

}  // namespace

double SizingSampler::operator()(Vec3 p) const {
  const Grid& g = *h_;
  const Vec3 q = to_index_ * (p - g.origin);
  std::int64_t i, j, k;
  double fx, fy, fz;
  axis_cell(q.x, g.nx(), i, fx);
  axis_cell(q.y, g.ny(), j, fy);
  axis_cell(q.z, g.nz(), k, fz);
  // On an axis of one voxel f is 0, so the upper neighbour (i + 1) is never read.
  const float* d = h_->data.data();
  auto at = [&](std::int64_t a, std::int64_t b, std::int64_t c) { return double(d[g.index(a, b, c)]); };
  if (fx > 0 && fx < 1 && fy > 0 && fy < 1 && fz > 0 && fz < 1) {
    // Inside a cell (the usual case): every corner has a positive weight, so the plain
    // formula is the lazy one below (an infinite corner gives +inf either way).
    const std::size_t n0 = g.index(i, j, k), sy = std::size_t(g.nx()), sz = sy * std::size_t(g.ny());
    const float* c = d + n0;
    const double x00 = (1 - fx) * double(c[0]) + fx * double(c[1]);
    const double x10 = (1 - fx) * double(c[sy]) + fx * double(c[sy + 1]);
    const double x01 = (1 - fx) * double(c[sz]) + fx * double(c[sz + 1]);
    const double x11 = (1 - fx) * double(c[sz + sy]) + fx * double(c[sz + sy + 1]);
    const double y0 = (1 - fy) * x00 + fy * x10, y1 = (1 - fy) * x01 + fy * x11;
    const double v = (1 - fz) * y0 + fz * y1;
    return v > floor_ ? v : floor_;
  }
  auto row = [&](std::int64_t b, std::int64_t c) {
    return lerp_lazy(fx, [&] { return at(i, b, c); }, [&] { return at(i + 1, b, c); });
  };
  auto plane = [&](std::int64_t c) {
    return lerp_lazy(fy, [&] { return row(j, c); }, [&] { return row(j + 1, c); });
  };
  const double v = lerp_lazy(fz, [&] { return plane(k); }, [&] { return plane(k + 1); });
  return v > floor_ ? v : floor_;
}

}  // namespace vseg
