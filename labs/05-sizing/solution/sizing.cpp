// Lab 05, reference solution.
#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"
#include "volume/edt.hpp"

namespace lab05 {
namespace {

struct Ijk {
  std::int64_t i, j, k;
};
Ijk ijk_of(const vseg::Grid& g, std::size_t n) {
  const std::int64_t v = std::int64_t(n);
  return {v % g.nx(), (v / g.nx()) % g.ny(), v / (g.nx() * g.ny())};
}
double dist_mm(const vseg::Grid& g, Ijk a, Ijk b) {
  const double dx = g.spacing.x * double(a.i - b.i), dy = g.spacing.y * double(a.j - b.j),
               dz = g.spacing.z * double(a.k - b.k);
  return std::sqrt((dx * dx + dy * dy) + dz * dz);
}
void check_sizes(const vseg::Grid& g, const std::vector<std::uint32_t>& edges, const std::vector<float>& lfs, double K) {
  if (edges.size() != lfs.size()) throw std::invalid_argument("sizing: edge_voxels and lfs differ in size");
  for (auto e : edges)
    if (e >= g.num_voxels()) throw std::invalid_argument("sizing: edge voxel outside the grid");
  if (!(K >= 0)) throw std::invalid_argument("sizing: K must be >= 0");
}

}  // namespace

vseg::Volume<std::uint8_t> medial_local_maxima(const vseg::Volume<float>& D, double r_min) {
  vseg::Volume<std::uint8_t> m(D.grid(), 0);
  for (std::int64_t k = 1; k + 1 < D.nz(); ++k)
    for (std::int64_t j = 1; j + 1 < D.ny(); ++j)
      for (std::int64_t i = 1; i + 1 < D.nx(); ++i) {
        const float d = D(i, j, k);
        if (!(double(d) > r_min)) continue;
        bool max = true;
        for (int c = -1; c <= 1 && max; ++c)
          for (int b = -1; b <= 1 && max; ++b)
            for (int a = -1; a <= 1 && max; ++a)
              if (D(i + a, j + b, k + c) > d) max = false;
        m(i, j, k) = max;
      }
  return m;
}

std::vector<float> local_feature_size(const vseg::Volume<std::uint8_t>& medial,
                                      const std::vector<std::uint32_t>& edge_voxels) {
  const vseg::Volume<float> d = vseg::edt(medial);
  const double diag = std::sqrt(std::pow(double(medial.nx()) * medial.spacing.x, 2) +
                                std::pow(double(medial.ny()) * medial.spacing.y, 2) +
                                std::pow(double(medial.nz()) * medial.spacing.z, 2));
  std::vector<float> out(edge_voxels.size());
  for (std::size_t e = 0; e < edge_voxels.size(); ++e) {
    const float v = d.data.at(edge_voxels[e]);
    out[e] = std::isfinite(v) ? v : float(diag);
  }
  return out;
}

vseg::Volume<float> sizing_brute(const vseg::Grid& g, const std::vector<std::uint32_t>& edge_voxels,
                                 const std::vector<float>& lfs, double K) {
  check_sizes(g, edge_voxels, lfs, K);
  vseg::Volume<float> h(g, std::numeric_limits<float>::infinity());
  std::vector<Ijk> s(edge_voxels.size());
  for (std::size_t e = 0; e < s.size(); ++e) s[e] = ijk_of(g, edge_voxels[e]);
  for (std::size_t n = 0; n < g.num_voxels(); ++n) {
    const Ijk p = ijk_of(g, n);
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t e = 0; e < s.size(); ++e) best = std::min(best, K * dist_mm(g, s[e], p) + double(lfs[e]));
    h.data[n] = float(best);
  }
  return h;
}

vseg::Volume<float> sizing_propagate(const vseg::Grid& g, const std::vector<std::uint32_t>& edge_voxels,
                                     const std::vector<float>& lfs, double K) {
  check_sizes(g, edge_voxels, lfs, K);
  const std::size_t N = g.num_voxels();
  std::vector<double> h(N, std::numeric_limits<double>::infinity());
  std::vector<std::uint32_t> src(N, ~0u);  // index into edge_voxels
  using Item = std::pair<double, std::uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (std::uint32_t e = 0; e < edge_voxels.size(); ++e) {
    const std::uint32_t n = edge_voxels[e];
    if (double(lfs[e]) < h[n]) {
      h[n] = double(lfs[e]);
      src[n] = e;
      queue.push({h[n], n});
    }
  }
  while (!queue.empty()) {
    const auto [hv, n] = queue.top();
    queue.pop();
    if (hv > h[n]) continue;  // stale entry
    const Ijk p = ijk_of(g, n);
    const std::uint32_t e = src[n];
    const Ijk s = ijk_of(g, edge_voxels[e]);
    for (int c = -1; c <= 1; ++c)
      for (int b = -1; b <= 1; ++b)
        for (int a = -1; a <= 1; ++a) {
          const Ijk q{p.i + a, p.j + b, p.k + c};
          if (q.i < 0 || q.j < 0 || q.k < 0 || q.i >= g.nx() || q.j >= g.ny() || q.k >= g.nz()) continue;
          const std::size_t m = g.index(q.i, q.j, q.k);
          const double cand = K * dist_mm(g, s, q) + double(lfs[e]);
          if (cand < h[m]) {
            h[m] = cand;
            src[m] = e;
            queue.push({cand, std::uint32_t(m)});
          }
        }
  }
  vseg::Volume<float> out(g, 0.0f);
  for (std::size_t n = 0; n < N; ++n) out.data[n] = float(h[n]);
  return out;
}

double normalize_sizing(vseg::Volume<float>& h, double T_avg, double L_min) {
  double sum = 0;
  for (float v : h.data) sum += double(v);
  const double mean = h.data.empty() ? 0 : sum / double(h.data.size());
  if (T_avg > 0) {
    if (!(mean > 0) || !std::isfinite(mean)) throw std::invalid_argument("normalize_sizing: mean is not positive and finite");
    const double f = T_avg / mean;
    for (float& v : h.data) v = float(double(v) * f);
  }
  for (float& v : h.data) v = std::max(v, float(L_min));
  return mean;
}

}  // namespace lab05
