// Separable Gaussian smoothing [thesis ch. 5, step 1 pre-smoothing; Canny's first stage].
//
//   G_s(t) = exp(-t^2 / (2 s^2)) / Z,  t = -R..R voxels,  s = sigma_mm[a] / spacing[a],
//   R = floor(4 s + 1/2) (the kernel is truncated at 4 sigma), Z = sum_t exp(-t^2/(2 s^2)),
// so the discrete kernel sums to one exactly and a constant image stays constant. Taps
// beyond a line's length are folded onto its border voxels (gaussian_axis_kernel).
// Borders replicate the edge voxel (Neumann): I(-1) = I(0), I(n) = I(n-1).
//
// Layout of the passes (x fastest, index = i + nx*(j + ny*k)):
//  - x pass: each line (j, k) is copied with R replicated voxels on each side into a
//    per-thread buffer, then out[i] = w0 b[i] + sum_{t>=1} w_t (b[i-t] + b[i+t]); the line
//    sits in L1 and the inner loop over i vectorises.
//  - y and z passes: every output row (all i at one (j, k)) is a weighted sum of whole input
//    rows at j±t (resp. k±t) with the row index clamped, so the inner loop is again
//    contiguous in i and vectorises; no transposition is needed.
// Each output voxel is computed by exactly one thread with a fixed summation order, so the
// result does not depend on the number of threads.
#include "volume/gaussian.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace vseg {

namespace {

// Half kernel w[0..R'] (w[t] = G(t) = G(-t)), normalised over the full support -R..R, for a
// line of n voxels: R' = min(R, n - 1), and `tail` the summed weight of the taps R' < t <= R
// of one side. With replicated borders every tap t >= n reads the border voxel for every
// output voxel of the line (I(i - t) = I(0), I(i + t) = I(n - 1)), so those taps add
// tail (I(0) + I(n - 1)), as the whole kernel would: a sigma of metres on a few hundred
// voxels then costs n taps, not 4 sigma (sigma 1e6 mm on 40^3 voxels took 23 s). For R < n
// the kernel is the full one, float for float. More than 1e8 taps is refused.
struct AxisKernel {
  std::vector<float> w{1.f};
  float tail = 0;
  bool identity() const { return w.size() == 1 && tail == 0; }
};
AxisKernel gaussian_axis_kernel(double sigma_vox, std::int64_t n, int axis) {
  const double Rd = std::floor(4.0 * sigma_vox + 0.5);
  if (Rd > 1e8)
    throw Error("gaussian_filter: sigma of " + std::to_string(sigma_vox) + " voxels along axis " + std::to_string(axis) +
                ": more than 1e8 kernel taps");
  const std::int64_t R = std::int64_t(Rd), keep = std::min<std::int64_t>(R, std::max<std::int64_t>(n - 1, 0));
  std::vector<double> w(std::size_t(keep) + 1);
  double z = 0, tail = 0;
  for (std::int64_t t = 0; t <= R; ++t) {
    const double g = std::exp(-0.5 * double(t) * double(t) / (sigma_vox * sigma_vox));
    z += (t == 0 ? 1.0 : 2.0) * g;
    if (t <= keep) w[std::size_t(t)] = g;
    else tail += g;
  }
  AxisKernel k;
  k.w.resize(w.size());
  for (std::size_t t = 0; t < w.size(); ++t) k.w[t] = float(w[t] / z);
  k.tail = float(tail / z);
  return k;
}

// One line of nx floats along x: dst = w * src with replicated borders; `b` is scratch of
// nx + 2R floats.
inline void smooth_line_x(const float* src, float* dst, std::int64_t nx, const AxisKernel& k, float* scratch) {
  const std::vector<float>& w = k.w;
  const int R = int(w.size()) - 1;
  if (k.identity()) {
    std::copy(src, src + nx, dst);
    return;
  }
  float* b = scratch + R;  // b[-R .. nx-1+R]
  std::copy(src, src + nx, b);
  for (int t = 1; t <= R; ++t) {
    b[-t] = src[0];
    b[nx - 1 + t] = src[nx - 1];
  }
  const float w0 = w[0];
  for (std::int64_t i = 0; i < nx; ++i) dst[i] = w0 * b[i];
  for (int t = 1; t <= R; ++t) {
    const float wt = w[std::size_t(t)];
    const float* lo = b - t;
    const float* hi = b + t;
    for (std::int64_t i = 0; i < nx; ++i) dst[i] += wt * (lo[i] + hi[i]);
  }
  if (k.tail != 0) {
    const float border = k.tail * (src[0] + src[nx - 1]);
    for (std::int64_t i = 0; i < nx; ++i) dst[i] += border;
  }
}

// Output row r (nx floats) of a stack of n rows at base + r*stride, smoothed across rows
// with clamped row indices.
inline void smooth_row_across(const float* base, std::int64_t stride, std::int64_t n, std::int64_t r,
                              float* dst, std::int64_t nx, const AxisKernel& k) {
  const std::vector<float>& w = k.w;
  const int R = int(w.size()) - 1;
  const float* c = base + r * stride;
  const float w0 = w[0];
  for (std::int64_t i = 0; i < nx; ++i) dst[i] = w0 * c[i];
  for (int t = 1; t <= R; ++t) {
    const float wt = w[std::size_t(t)];
    const float* lo = base + std::max<std::int64_t>(r - t, 0) * stride;
    const float* hi = base + std::min<std::int64_t>(r + t, n - 1) * stride;
    for (std::int64_t i = 0; i < nx; ++i) dst[i] += wt * (lo[i] + hi[i]);
  }
  if (k.tail != 0) {
    const float* first = base;
    const float* last = base + (n - 1) * stride;
    for (std::int64_t i = 0; i < nx; ++i) dst[i] += k.tail * (first[i] + last[i]);
  }
}

// x and y passes fused per z-slice: the x-smoothed slice lives in a per-thread buffer
// (nx*ny floats, 256 KB for 256^2, in L2), so the volume is read once and written once
// for both axes, which is cheaper than three separate passes (figures:
// paper/measurements_from_code_comments.md).
void smooth_xy(const float* in, float* out, std::int64_t nx, std::int64_t ny, std::int64_t nz, const AxisKernel& wx,
               const AxisKernel& wy) {
#pragma omp parallel
  {
    std::vector<float> slice(std::size_t(nx * ny));
    std::vector<float> scratch(std::size_t(nx) + 2 * wx.w.size());
#pragma omp for schedule(static)
    for (std::int64_t k = 0; k < nz; ++k) {
      const float* src = in + k * nx * ny;
      float* dst = out + k * nx * ny;
      float* xs = !wy.identity() ? slice.data() : dst;
      for (std::int64_t j = 0; j < ny; ++j) smooth_line_x(src + j * nx, xs + j * nx, nx, wx, scratch.data());
      if (!wy.identity())
        for (std::int64_t j = 0; j < ny; ++j) smooth_row_across(xs, nx, ny, j, dst + j * nx, nx, wy);
    }
  }
}

// z pass, in place: for each j the nz rows (j, k) are copied into a per-thread buffer
// (nz*nx floats) and smoothed back into the volume, so no second volume is allocated and
// zero-filled (that serial fill was the largest sequential part of the filter).
void smooth_z_inplace(float* vol, std::int64_t nx, std::int64_t ny, std::int64_t nz, const AxisKernel& wz) {
#pragma omp parallel
  {
    std::vector<float> column(std::size_t(nx * nz));
#pragma omp for schedule(static)
    for (std::int64_t j = 0; j < ny; ++j) {
      for (std::int64_t k = 0; k < nz; ++k)
        std::copy(vol + j * nx + k * nx * ny, vol + j * nx + k * nx * ny + nx, column.data() + k * nx);
      for (std::int64_t k = 0; k < nz; ++k)
        smooth_row_across(column.data(), nx, nz, k, vol + j * nx + k * nx * ny, nx, wz);
    }
  }
}

}  // namespace

void gaussian_filter(const Volume<float>& in, Vec3 sigma_mm, Volume<float>& out) {
  for (int a = 0; a < 3; ++a) {
    if (!(sigma_mm[a] >= 0) || !std::isfinite(sigma_mm[a]))
      throw Error("gaussian_filter: sigma along axis " + std::to_string(a) +
                  " must be finite and >= 0, got " + std::to_string(sigma_mm[a]));
  }
  if (in.data.size() != in.num_voxels())
    throw Error("gaussian_filter: volume data size does not match its dimensions");
  if (&in == &out) throw Error("gaussian_filter: output must not alias the input");
  const std::int64_t nx = in.nx(), ny = in.ny(), nz = in.nz();
  static_cast<Grid&>(out) = in.grid();
  if (out.data.size() != in.data.size()) out.data.resize(in.data.size());
  if (in.data.empty()) return;
  AxisKernel w[3];
  const std::int64_t dims[3] = {nx, ny, nz};
  for (int a = 0; a < 3; ++a)
    if (sigma_mm[a] > 0) w[a] = gaussian_axis_kernel(sigma_mm[a] / in.spacing[a], dims[a], a);
  // A kernel of size 1 without a tail (sigma 0, or < 1/8 voxel so that R = 0) is the identity.
  if (w[0].identity() && w[1].identity() && w[2].identity()) {
    out.data = in.data;
    return;
  }
  if (!w[0].identity() || !w[1].identity())
    smooth_xy(in.data.data(), out.data.data(), nx, ny, nz, w[0], w[1]);
  else
    out.data = in.data;
  if (!w[2].identity()) smooth_z_inplace(out.data.data(), nx, ny, nz, w[2]);
}

Volume<float> gaussian_filter(const Volume<float>& in, Vec3 sigma_mm) {
  Volume<float> out;
  gaussian_filter(in, sigma_mm, out);
  return out;
}

}  // namespace vseg
