// Exact separable Euclidean distance transform (math and layout in edt.hpp).
#include "volume/edt.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace vseg {

namespace {

constexpr double INF = std::numeric_limits<double>::infinity();
constexpr int BLOCK = 16;  // columns gathered per block in the y and z passes

// Scratch of one 1-D lower-envelope pass over n samples.
struct Envelope {
  std::vector<std::int32_t> v;  // roots of the parabolas in the envelope
  std::vector<double> z;        // z[k]..z[k+1]: where parabola v[k] is the lowest
  std::vector<double> g;        // f[q] + w q^2
  explicit Envelope(std::int64_t n) : v(std::size_t(n)), z(std::size_t(n) + 1), g(std::size_t(n)) {}
};

// 1-D pass on a line of n samples at f[q*fs] (in) -> d[q*ds] (out), weight w = s^2.
// With WithIdx, idx_in[q*fs] / idx_out[q*ds] carry the nearest-feature index of the argmin.
// In-place (d == f) is not allowed; buffers are distinct.
template <bool WithIdx>
void envelope_pass(const double* f, std::int64_t fs, double* d, std::int64_t ds, std::int64_t n, double w,
                   const std::uint32_t* idx_in, std::uint32_t* idx_out, Envelope& e) {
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

// x pass from the binary features: nearest feature along the line by two sweeps.
template <bool WithIdx>
void pass_x(const Volume<std::uint8_t>& F, double* D, std::uint32_t* I) {
  const std::int64_t nx = F.nx(), nlines = F.ny() * F.nz();
  const double w = F.spacing.x * F.spacing.x;
#pragma omp parallel for schedule(static)
  for (std::int64_t l = 0; l < nlines; ++l) {
    const std::uint8_t* f = F.data.data() + l * nx;
    double* d = D + l * nx;
    std::uint32_t* id = WithIdx ? I + l * nx : nullptr;
    // Forward: distance (in voxels) to the last feature at or before i.
    std::int64_t last = -1;
    for (std::int64_t i = 0; i < nx; ++i) {
      if (f[i]) last = i;
      if (last >= 0) {
        const double t = double(i - last);
        d[i] = w * (t * t);
        if constexpr (WithIdx) id[i] = std::uint32_t(l * nx + last);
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
          if constexpr (WithIdx) id[i] = std::uint32_t(l * nx + next);
        }
      }
    }
  }
}

// Pass along an outer axis: n samples per column at stride `stride`; columns are x-adjacent
// runs of BLOCK starting at (x0, group base). `groups` outer groups at gstride.
template <bool WithIdx>
void pass_outer(double* D, std::uint32_t* I, std::int64_t nx, std::int64_t n, std::int64_t stride,
                std::int64_t groups, std::int64_t gstride, double w) {
  const std::int64_t nblocks = (nx + BLOCK - 1) / BLOCK;
#pragma omp parallel
  {
    Envelope env(n);
    std::vector<double> fin(std::size_t(n * BLOCK)), fout(std::size_t(n * BLOCK));
    std::vector<std::uint32_t> iin(WithIdx ? std::size_t(n * BLOCK) : 0), iout(WithIdx ? std::size_t(n * BLOCK) : 0);
#pragma omp for schedule(static)
    for (std::int64_t t = 0; t < groups * nblocks; ++t) {
      const std::int64_t gidx = t / nblocks, b = t % nblocks;
      const std::int64_t x0 = b * BLOCK, cols = std::min<std::int64_t>(BLOCK, nx - x0);
      double* base = D + gidx * gstride + x0;
      std::uint32_t* ibase = WithIdx ? I + gidx * gstride + x0 : nullptr;
      for (std::int64_t q = 0; q < n; ++q)
        for (std::int64_t c = 0; c < cols; ++c) {
          fin[std::size_t(q * BLOCK + c)] = base[q * stride + c];
          if constexpr (WithIdx) iin[std::size_t(q * BLOCK + c)] = ibase[q * stride + c];
        }
      for (std::int64_t c = 0; c < cols; ++c)
        envelope_pass<WithIdx>(fin.data() + c, BLOCK, fout.data() + c, BLOCK, n, w,
                               WithIdx ? iin.data() + c : nullptr, WithIdx ? iout.data() + c : nullptr, env);
      for (std::int64_t q = 0; q < n; ++q)
        for (std::int64_t c = 0; c < cols; ++c) {
          base[q * stride + c] = fout[std::size_t(q * BLOCK + c)];
          if constexpr (WithIdx) ibase[q * stride + c] = iout[std::size_t(q * BLOCK + c)];
        }
    }
  }
}

template <bool WithIdx>
void edt_run(const Volume<std::uint8_t>& F, double* D, std::uint32_t* I) {
  const std::int64_t nx = F.nx(), ny = F.ny(), nz = F.nz();
  pass_x<WithIdx>(F, D, I);
  if (ny > 1) pass_outer<WithIdx>(D, I, nx, ny, nx, nz, nx * ny, F.spacing.y * F.spacing.y);
  if (nz > 1) pass_outer<WithIdx>(D, I, nx, nz, nx * ny, ny, nx, F.spacing.z * F.spacing.z);
}

}  // namespace

void edt_squared(const Volume<std::uint8_t>& features, Volume<double>& D, std::vector<std::uint32_t>* nearest) {
  if (features.data.size() != features.num_voxels())
    throw Error("edt_squared: volume data size does not match its dimensions");
  if (features.num_voxels() >= (std::size_t(1) << 32))
    throw Error("edt_squared: volume of " + std::to_string(features.num_voxels()) + " voxels exceeds 32-bit indices");
  static_cast<Grid&>(D) = features.grid();
  if (D.data.size() != features.num_voxels()) D.data.resize(features.num_voxels());
  if (features.data.empty()) {
    if (nearest) nearest->clear();
    return;
  }
  if (nearest) {
    nearest->resize(features.num_voxels());
    edt_run<true>(features, D.data.data(), nearest->data());
  } else {
    edt_run<false>(features, D.data.data(), nullptr);
  }
}

Volume<double> edt_squared(const Volume<std::uint8_t>& features, std::vector<std::uint32_t>* nearest) {
  Volume<double> D;
  edt_squared(features, D, nearest);
  return D;
}

Volume<float> edt(const Volume<std::uint8_t>& features, std::vector<std::uint32_t>* nearest) {
  const Volume<double> d2 = edt_squared(features, nearest);
  Volume<float> d(features.grid());
  const std::int64_t n = std::int64_t(d2.data.size());
#pragma omp parallel for schedule(static)
  for (std::int64_t q = 0; q < n; ++q) d.data[std::size_t(q)] = float(std::sqrt(d2.data[std::size_t(q)]));
  return d;
}

}  // namespace vseg
