// Sizing field by propagation of minimising edge points (eq. 4.5), normalisation (eq. 5.1)
// and the control-space pipeline; see sizing.hpp for the math and the error bound.
#include "volume/sizing.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>

#include "volume/edt.hpp"
#include "volume/lfs.hpp"

namespace vseg {

namespace {

constexpr std::uint32_t NONE = std::numeric_limits<std::uint32_t>::max();

// rho = max over directions of (shortest 26-path length) / (Euclidean length): the path
// uses min(|a|,|b|,|c|) body diagonals, then face diagonals, then axis steps.
double chamfer26_ratio(Vec3 s) {
  double best = 1;
  const int n = 64;
  for (int u = 0; u <= n; ++u)
    for (int v = 0; v <= n; ++v) {
      // direction in index units, all components >= 0 (the grid is symmetric)
      const double d[3] = {1.0, double(u) / n, double(v) / n};
      for (int perm = 0; perm < 3; ++perm) {
        const double a[3] = {d[perm], d[(perm + 1) % 3], d[(perm + 2) % 3]};
        int o[3] = {0, 1, 2};
        std::sort(o, o + 3, [&](int x, int y) { return a[x] > a[y]; });
        const double lo = a[o[2]], mid = a[o[1]], hi = a[o[0]];
        auto len = [&](std::initializer_list<int> axes) {
          double q = 0;
          for (int ax : axes) q += s[ax] * s[ax];
          return std::sqrt(q);
        };
        const double L = lo * len({o[0], o[1], o[2]}) + (mid - lo) * len({o[0], o[1]}) + (hi - mid) * len({o[0]});
        const double E = std::sqrt(std::pow(a[0] * s[0], 2) + std::pow(a[1] * s[1], 2) + std::pow(a[2] * s[2], 2));
        best = std::max(best, L / E);
      }
    }
  return best;
}

struct Propagator {
  std::int64_t nx, ny, nz;
  double sx, sy, sz, K;
  const double* ex;  // edge point coordinates in mm (grid frame) and lfs
  const double* ey;
  const double* ez;
  const double* el;
  double* H;
  std::uint32_t* src;

  // Offers the source of voxel q to voxel p (at index coordinates i, j, k).
  inline bool relax(std::size_t p, std::size_t q, std::int64_t i, std::int64_t j, std::int64_t k) const {
    const std::uint32_t e = src[q];
    if (e == NONE || e == src[p]) return false;
    const double dx = ex[e] - double(i) * sx, dy = ey[e] - double(j) * sy, dz = ez[e] - double(k) * sz;
    const double v = K * std::sqrt(dx * dx + dy * dy + dz * dz) + el[e];
    if (v < H[p]) {
      H[p] = v;
      src[p] = e;
      return true;
    }
    return false;
  }

  // One round of the six sweeps; returns whether anything changed.
  bool round() const {
    std::atomic<bool> changed{false};
    const std::int64_t sxy = nx * ny;
    // +-x: each line on its own.
#pragma omp parallel for schedule(static)
    for (std::int64_t l = 0; l < ny * nz; ++l) {
      const std::int64_t j = l % ny, k = l / ny;
      const std::size_t base = std::size_t(l * nx);
      bool c = false;
      for (std::int64_t i = 1; i < nx; ++i) c |= relax(base + i, base + i - 1, i, j, k);
      for (std::int64_t i = nx - 2; i >= 0; --i) c |= relax(base + i, base + i + 1, i, j, k);
      if (c) changed.store(true, std::memory_order_relaxed);
    }
    // +-y within each slice: row j reads row j -+ 1 (three voxels).
#pragma omp parallel for schedule(static)
    for (std::int64_t k = 0; k < nz; ++k) {
      bool c = false;
      for (int dir = 1; dir >= -1; dir -= 2) {
        for (std::int64_t t = 1; t < ny; ++t) {
          const std::int64_t j = dir > 0 ? t : ny - 1 - t, jq = j - dir;
          const std::size_t row = std::size_t(nx * (j + ny * k)), rq = std::size_t(nx * (jq + ny * k));
          for (std::int64_t i = 0; i < nx; ++i) {
            if (i > 0) c |= relax(row + i, rq + i - 1, i, j, k);
            c |= relax(row + i, rq + i, i, j, k);
            if (i + 1 < nx) c |= relax(row + i, rq + i + 1, i, j, k);
          }
        }
      }
      if (c) changed.store(true, std::memory_order_relaxed);
    }
    // +-z: slice k reads slice k -+ 1 (nine voxels); slices in order, rows in parallel.
    for (int dir = 1; dir >= -1; dir -= 2) {
#pragma omp parallel
      {
        bool c = false;
        for (std::int64_t t = 1; t < nz; ++t) {
          const std::int64_t k = dir > 0 ? t : nz - 1 - t, kq = k - dir;
#pragma omp for schedule(static)
          for (std::int64_t j = 0; j < ny; ++j) {
            const std::size_t row = std::size_t(nx * j + sxy * k);
            for (std::int64_t dj = -1; dj <= 1; ++dj) {
              const std::int64_t jq = j + dj;
              if (jq < 0 || jq >= ny) continue;
              const std::size_t rq = std::size_t(nx * jq + sxy * kq);
              for (std::int64_t i = 0; i < nx; ++i) {
                if (i > 0) c |= relax(row + i, rq + i - 1, i, j, k);
                c |= relax(row + i, rq + i, i, j, k);
                if (i + 1 < nx) c |= relax(row + i, rq + i + 1, i, j, k);
              }
            }
          }  // implicit barrier: slice k is complete before slice k + dir reads it
        }
        if (c) changed.store(true, std::memory_order_relaxed);
      }
    }
    return changed.load();
  }
};

}  // namespace

Volume<float> sizing_field_eq45(const Grid& g, const std::vector<std::uint32_t>& edge_voxels,
                                const std::vector<float>& lfs, double K, SizingStats* stats,
                                const std::vector<std::uint32_t>* nearest_edge) {
  if (edge_voxels.size() != lfs.size())
    throw Error("sizing_field: " + std::to_string(edge_voxels.size()) + " edge voxels but " +
                std::to_string(lfs.size()) + " lfs values");
  if (!(K >= 0) || !std::isfinite(K)) throw Error("sizing_field: K must be finite and >= 0, got " + std::to_string(K));
  if (g.num_voxels() >= (std::size_t(1) << 32))
    throw Error("sizing_field: volume exceeds 32-bit indices");
  const std::size_t nv = g.num_voxels(), ne = edge_voxels.size();
  const std::int64_t nx = g.nx(), ny = g.ny();
  std::vector<double> ex(ne), ey(ne), ez(ne), el(ne);
  std::vector<double> H(nv, std::numeric_limits<double>::infinity());
  std::vector<std::uint32_t> src(nv, NONE);
  for (std::size_t e = 0; e < ne; ++e) {
    const std::int64_t n = edge_voxels[e];
    if (std::size_t(n) >= nv) throw Error("sizing_field: edge voxel index " + std::to_string(n) + " outside the volume");
    ex[e] = double(n % nx) * g.spacing.x;
    ey[e] = double((n / nx) % ny) * g.spacing.y;
    ez[e] = double(n / (nx * ny)) * g.spacing.z;
    el[e] = double(lfs[e]);
    if (el[e] < H[std::size_t(n)]) {  // duplicates: keep the smaller lfs
      H[std::size_t(n)] = el[e];
      src[std::size_t(n)] = std::uint32_t(e);
    }
  }
  if (nearest_edge) {
    if (nearest_edge->size() != nv)
      throw Error("sizing_field: nearest-edge map has " + std::to_string(nearest_edge->size()) + " voxels, expected " +
                  std::to_string(nv));
    // Edge number of each edge voxel (the one kept above), then seed every voxel with the
    // edge number of its nearest edge voxel.
    std::vector<std::uint32_t> edge_id(nv, NONE);
    for (std::size_t n = 0; n < nv; ++n)
      if (src[n] != NONE) edge_id[n] = src[n];
    const std::int64_t nz = g.nz();
#pragma omp parallel for schedule(static)
    for (std::int64_t k = 0; k < nz; ++k)
      for (std::int64_t j = 0; j < ny; ++j)
        for (std::int64_t i = 0; i < nx; ++i) {
          const std::size_t n = std::size_t(i + nx * (j + ny * k));
          const std::uint32_t f = (*nearest_edge)[n];
          if (f == NONE || f >= nv || edge_id[f] == NONE || src[n] != NONE) continue;
          const std::uint32_t e = edge_id[f];
          const double dx = ex[e] - double(i) * g.spacing.x, dy = ey[e] - double(j) * g.spacing.y,
                       dz = ez[e] - double(k) * g.spacing.z;
          H[n] = K * std::sqrt(dx * dx + dy * dy + dz * dz) + el[e];
          src[n] = e;
        }
  }
  Propagator P{nx, ny, g.nz(), g.spacing.x, g.spacing.y, g.spacing.z, K, ex.data(), ey.data(), ez.data(),
               el.data(), H.data(), src.data()};
  int rounds = 0;
  if (ne > 0)
    while (true) {
      ++rounds;
      if (!P.round() || rounds >= 1000) break;
    }
  Volume<float> h(g);
  for (std::size_t n = 0; n < nv; ++n) h.data[n] = float(H[n]);
  if (stats) {
    stats->rounds = rounds;
    stats->rho = chamfer26_ratio(g.spacing);
  }
  return h;
}

double normalize_sizing(Volume<float>& h, double T_avg, double L_min) {
  double sum = 0;
  for (float v : h.data) sum += double(v);
  const double mean = h.data.empty() ? 0 : sum / double(h.data.size());
  if (T_avg > 0) {
    if (!(mean > 0) || !std::isfinite(mean))
      throw Error("normalize_sizing: mean of the sizing field is " + std::to_string(mean) + ", cannot normalise");
    const double f = T_avg / mean;
    for (float& v : h.data) v = float(double(v) * f);
  }
  const float lmin = float(L_min);
  for (float& v : h.data) v = std::max(v, lmin);
  return mean;
}

ControlSpace control_space(const Volume<std::uint8_t>& edges, const SizingParams& p) {
  ControlSpace cs;
  for (std::size_t n = 0; n < edges.data.size(); ++n)
    if (edges.data[n]) cs.edge_voxels.push_back(std::uint32_t(n));
  if (cs.edge_voxels.empty()) throw Error("control_space: the edge mask has no edge voxel");
  std::vector<std::uint32_t> nearest;
  cs.edge_distance = edt(edges, &nearest);
  cs.medial = medial_axis(cs.edge_distance, nearest, p.medial);
  cs.lfs = local_feature_size(cs.medial, cs.edge_voxels);
  cs.h_raw = sizing_field_eq45(edges.grid(), cs.edge_voxels, cs.lfs, p.K, &cs.stats, &nearest);
  cs.h = cs.h_raw;
  cs.stats.mean_raw = normalize_sizing(cs.h, p.T_avg, p.L_min);
  return cs;
}

}  // namespace vseg
