// Exact separable Euclidean distance transform (math and layout in edt.hpp).
#include "volume/edt.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace vseg {

namespace {

constexpr double INF = std::numeric_limits<double>::infinity();
constexpr int BLOCK = 16;  // columns gathered per block in the y and z passes

// Per-thread scratch: one 1-D lower envelope over up to n samples, and a gathered block of
// BLOCK columns (in/out, values and nearest-feature indices).
struct Scratch {
  std::vector<std::int32_t> v;  // roots of the parabolas in the envelope
  std::vector<double> z;        // z[k]..z[k+1]: where parabola v[k] is the lowest
  std::vector<double> g;        // f[q] + w q^2
  std::vector<double> fin, fout;
  std::vector<std::uint32_t> iin, iout;
  Scratch(std::int64_t n, bool with_idx)
      : v(std::size_t(n)), z(std::size_t(n) + 1), g(std::size_t(n)), fin(std::size_t(n * BLOCK)),
        fout(std::size_t(n * BLOCK)), iin(with_idx ? std::size_t(n * BLOCK) : 0),
        iout(with_idx ? std::size_t(n * BLOCK) : 0) {}
};

// 1-D pass on a line of n samples at f[q*fs] (in) -> d[q*ds] (out), weight w = s^2.
// With WithIdx, idx_in[q*fs] / idx_out[q*ds] carry the nearest-feature index of the argmin.
// In-place (d == f) is not allowed; buffers are distinct.
template <bool WithIdx>
void envelope_pass(const double* f, std::int64_t fs, double* d, std::int64_t ds, std::int64_t n, double w,
                   const std::uint32_t* idx_in, std::uint32_t* idx_out, Scratch& e) {
  std::int32_t* v = e.v.data();
  double* z = e.z.data();
  double* g = e.g.data();
  int k = -1;
  for (std::int64_t q = 0; q < n; ++q) {
    const double fq = f[q * fs];
    if (fq == INF) continue;
    const double gq = fq + w * (double(q) * double(q));
    g[q] = gq;
    if (k < 0) {
      k = 0;
      v[0] = std::int32_t(q);
      z[0] = -INF;
      z[1] = INF;
      continue;
    }
    double s;
    while (true) {
      const std::int64_t r = v[k];
      s = (gq - g[r]) / (2.0 * w * double(q - r));
      if (s <= z[k]) --k;  // parabola r is nowhere lowest; z[0] = -inf stops the loop at k = 0
      else break;
    }
    ++k;
    v[k] = std::int32_t(q);
    z[k] = s;
    z[k + 1] = INF;
  }
  if (k < 0) {
    for (std::int64_t q = 0; q < n; ++q) {
      d[q * ds] = INF;
      if constexpr (WithIdx) idx_out[q * ds] = NO_FEATURE;
    }
    return;
  }
  k = 0;
  for (std::int64_t q = 0; q < n; ++q) {
    while (z[k + 1] < double(q)) ++k;
    const std::int64_t r = v[k];
    const double dq = double(q - r);
    d[q * ds] = w * (dq * dq) + f[r * fs];
    if constexpr (WithIdx) idx_out[q * ds] = idx_in[r * fs];
  }
}

// x pass of one line from the binary features: nearest feature along the line by two sweeps.
// `first` is the linear index of the line's voxel 0.
template <bool WithIdx>
void line_x(const std::uint8_t* f, double* d, std::uint32_t* id, std::int64_t nx, double w, std::int64_t first) {
  // Forward: distance (in voxels) to the last feature at or before i.
  std::int64_t last = -1;
  for (std::int64_t i = 0; i < nx; ++i) {
    if (f[i]) last = i;
    if (last >= 0) {
      const double t = double(i - last);
      d[i] = w * (t * t);
      if constexpr (WithIdx) id[i] = std::uint32_t(first + last);
    } else {
      d[i] = INF;
      if constexpr (WithIdx) id[i] = NO_FEATURE;
    }
  }
  // Backward: the next feature after i, when strictly closer (ties keep the lower index).
  std::int64_t next = -1;
  for (std::int64_t i = nx - 1; i >= 0; --i) {
    if (f[i]) next = i;
    if (next >= 0 && next != i) {
      const double t = double(next - i);
      const double c = w * (t * t);
      if (c < d[i]) {
        d[i] = c;
        if constexpr (WithIdx) id[i] = std::uint32_t(first + next);
      }
    }
  }
}

// Lower-envelope pass over `cols` (<= BLOCK) x-adjacent columns of n samples: gather(q, c,
// value, index) fills the scratch block, one envelope per column, then store(q, c, value,
// index) for every sample (the caller decides where the samples come from and go).
template <class Gather, class Store>
void block_pass(std::int64_t n, std::int64_t cols, double w, Scratch& s, Gather&& gather, Store&& store) {
  for (std::int64_t q = 0; q < n; ++q)
    for (std::int64_t c = 0; c < cols; ++c)
      gather(q, c, s.fin[std::size_t(q * BLOCK + c)], s.iin[std::size_t(q * BLOCK + c)]);
  for (std::int64_t c = 0; c < cols; ++c)
    envelope_pass<true>(s.fin.data() + c, BLOCK, s.fout.data() + c, BLOCK, n, w, s.iin.data() + c, s.iout.data() + c, s);
  for (std::int64_t q = 0; q < n; ++q)
    for (std::int64_t c = 0; c < cols; ++c)
      store(q, c, s.fout[std::size_t(q * BLOCK + c)], s.iout[std::size_t(q * BLOCK + c)]);
}

// The squared distance after the x and y passes of voxel (x, y) of a slice whose nearest
// feature in the slice is f (in-slice index; NO_FEATURE: +inf), recomputed from the indices
// with the operations of the passes (wx (t t) by line_x, then wy (dq dq) + that by the y
// envelope), so bit for bit the value they computed.
inline double xy_value(std::int64_t x, std::int64_t y, std::uint32_t f, std::int64_t nx, double wx, double wy) {
  if (f == NO_FEATURE) return INF;
  const std::uint32_t uy = f / std::uint32_t(nx);  // 32-bit: cheaper than a 64-bit division
  const std::int64_t fy = std::int64_t(uy), fx = std::int64_t(f) - fy * nx;
  const double t = double(x - fx), dq = double(y - fy);
  return wy * (dq * dq) + wx * (t * t);
}

// x and y passes fused per z-slice: the x pass writes a slice of doubles (per thread, 2 MB
// for 512^2, in L2/L3) that the y pass reads; only the nearest-feature index goes to I, the
// squared distance is recomputed from it where it is needed (xy_value). So the transform
// holds 4 bytes a voxel (I) besides its output instead of 12 (a double D and I).
void pass_xy(const Volume<std::uint8_t>& F, std::uint32_t* I) {
  const std::int64_t nx = F.nx(), ny = F.ny(), nz = F.nz(), slice = nx * ny;
  const double wx = F.spacing.x * F.spacing.x, wy = F.spacing.y * F.spacing.y;
  const std::int64_t nblocks = (nx + BLOCK - 1) / BLOCK;
#pragma omp parallel
  {
    Scratch s(ny > 1 ? ny : 0, true);
    std::vector<double> d(static_cast<std::size_t>(slice));
#pragma omp for schedule(static)
    for (std::int64_t k = 0; k < nz; ++k) {
      std::uint32_t* id = I + k * slice;
      for (std::int64_t j = 0; j < ny; ++j)
        line_x<true>(F.data.data() + k * slice + j * nx, d.data() + j * nx, id + j * nx, nx, wx, k * slice + j * nx);
      if (ny < 2) continue;
      for (std::int64_t b = 0; b < nblocks; ++b) {
        const std::int64_t x0 = b * BLOCK, cols = std::min<std::int64_t>(BLOCK, nx - x0);
        const double* base = d.data() + x0;
        std::uint32_t* ibase = id + x0;
        block_pass(
            ny, cols, wy, s,
            [&](std::int64_t q, std::int64_t c, double& v, std::uint32_t& r) {
              v = base[q * nx + c];
              r = ibase[q * nx + c];
            },
            [&](std::int64_t q, std::int64_t c, double, std::uint32_t r) { ibase[q * nx + c] = r; });
      }
    }
  }
}

// z pass: columns of nz samples at stride nx*ny, BLOCK x-adjacent columns at a time, their
// inputs recomputed from I; out(n, D^2) receives every result, and I the final index.
template <class Out>
void pass_z(std::uint32_t* I, std::int64_t nx, std::int64_t ny, std::int64_t nz, double wx, double wy, double w,
            Out&& out) {
  const std::int64_t nblocks = (nx + BLOCK - 1) / BLOCK, slice = nx * ny;
#pragma omp parallel
  {
    Scratch s(nz, true);
#pragma omp for schedule(static)
    for (std::int64_t t = 0; t < ny * nblocks; ++t) {
      const std::int64_t j = t / nblocks, b = t % nblocks;
      const std::int64_t x0 = b * BLOCK, cols = std::min<std::int64_t>(BLOCK, nx - x0);
      const std::int64_t first = j * nx + x0;
      block_pass(
          nz, cols, w, s,
          [&](std::int64_t q, std::int64_t c, double& v, std::uint32_t& r) {
            r = I[first + q * slice + c];
            v = xy_value(x0 + c, j, r == NO_FEATURE ? r : std::uint32_t(std::int64_t(r) - q * slice), nx, wx, wy);
          },
          [&](std::int64_t q, std::int64_t c, double v, std::uint32_t r) {
            const std::size_t n = std::size_t(first + q * slice + c);
            out(n, v);
            I[n] = r;
          });
    }
  }
}

void check_features(const Volume<std::uint8_t>& features) {
  if (features.data.size() != features.num_voxels())
    throw Error("edt_squared: volume data size does not match its dimensions");
  if (features.num_voxels() >= (std::size_t(1) << 32))
    throw Error("edt_squared: volume of " + std::to_string(features.num_voxels()) + " voxels exceeds 32-bit indices");
}

// The whole transform; out(n, D^2) receives the final squared distance of voxel n, and
// `nearest` (or a scratch map when null) the nearest feature's index.
template <class Out>
void edt_run(const Volume<std::uint8_t>& F, std::vector<std::uint32_t>* nearest, Out&& out) {
  VoxelVector<std::uint32_t> scratch;
  std::uint32_t* I;
  if (nearest) {
    nearest->resize(F.num_voxels());
    I = nearest->data();
  } else {
    scratch.resize(F.num_voxels());  // unwritten (VoxelAllocator); first touched by pass_xy
    I = scratch.data();
  }
  const std::int64_t nx = F.nx(), ny = F.ny(), nz = F.nz();
  const double wx = F.spacing.x * F.spacing.x, wy = F.spacing.y * F.spacing.y;
  pass_xy(F, I);
  if (nz > 1) {
    pass_z(I, nx, ny, nz, wx, wy, F.spacing.z * F.spacing.z, out);
  } else {
#pragma omp parallel for schedule(static)
    for (std::int64_t q = 0; q < nx * ny; ++q) out(std::size_t(q), xy_value(q % nx, q / nx, I[q], nx, wx, wy));
  }
}

}  // namespace

void edt_squared(const Volume<std::uint8_t>& features, Volume<double>& D, std::vector<std::uint32_t>* nearest) {
  check_features(features);
  static_cast<Grid&>(D) = features.grid();
  // A new D is left unwritten here (VoxelAllocator) and first touched by the parallel passes.
  if (D.data.size() != features.num_voxels()) D.data.resize(features.num_voxels());
  if (features.data.empty()) {
    if (nearest) nearest->clear();
    return;
  }
  double* d = D.data.data();
  edt_run(features, nearest, [d](std::size_t n, double v) { d[n] = v; });
}

Volume<double> edt_squared(const Volume<std::uint8_t>& features, std::vector<std::uint32_t>* nearest) {
  Volume<double> D;
  edt_squared(features, D, nearest);
  return D;
}

Volume<float> edt(const Volume<std::uint8_t>& features, std::vector<std::uint32_t>* nearest) {
  check_features(features);
  Volume<float> d(features.grid(), uninitialized);
  if (features.data.empty()) {
    if (nearest) nearest->clear();
    return d;
  }
  // The z pass writes sqrt straight into the float output, so D^2 is never stored in full
  // (and with the indices in place of the x+y passes' doubles, the transform needs 4 bytes a
  // voxel besides its output: issue 19's memory at clinical sizes).
  float* o = d.data.data();
  edt_run(features, nearest, [o](std::size_t n, double v) { o[n] = float(std::sqrt(v)); });
  return d;
}

}  // namespace vseg
