// GMM + α-expansion segmentation of a voxel grid; see grid_segmentation.hpp.
#include "cluster/grid_segmentation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <string>

#include "cluster/graph_builders.hpp"
#include "core/error.hpp"

namespace vseg::cluster {

GridSegmentation segment_grid(std::array<std::int64_t, 3> dims, std::array<double, 3> spacing, const float* I,
                              const GridSegmentationOptions& opt) {
  const std::size_t n = std::size_t(dims[0] * dims[1] * dims[2]);
  if (opt.classes < 1 || opt.classes > 255) throw Error("segment_grid: classes must be in 1..255");
  for (std::size_t p = 0; p < n; ++p)
    if (!std::isfinite(I[p])) throw Error("segment_grid: voxel " + std::to_string(p) + " is not finite");
  GridSegmentation r;
  // 1. GMM on a stride subsample.
  const std::size_t stride = std::max<std::size_t>(1, (n + opt.max_samples - 1) / std::max<std::size_t>(1, opt.max_samples));
  std::vector<double> x;
  x.reserve(n / stride + 1);
  for (std::size_t p = 0; p < n; p += stride) x.push_back(I[p]);
  GmmResult fit = gmm_fit(SampleView{x.data(), nullptr, x.size(), 1}, opt.classes, opt.gmm);
  const int K = fit.model.k;
  std::vector<int> order(K);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return fit.model.means[a] < fit.model.means[b]; });
  r.model = Gmm{K, 1, std::vector<double>(K), std::vector<double>(K), std::vector<double>(K)};
  for (int k = 0; k < K; ++k) {
    r.model.weights[k] = fit.model.weights[order[k]];
    r.model.means[k] = fit.model.means[order[k]];
    r.model.covs[k] = fit.model.covs[order[k]];
  }
  // 2. Data costs -log(pi N) and the initial labels.
  std::vector<double> D(n * K);
  r.gmm_labels.resize(n);
  std::vector<double> c(K), inv2v(K);
  for (int k = 0; k < K; ++k) {
    c[k] = -std::log(std::max(r.model.weights[k], 1e-300)) + 0.5 * std::log(2 * std::numbers::pi * r.model.covs[k]);
    inv2v[k] = 0.5 / r.model.covs[k];
  }
#pragma omp parallel for schedule(static)
  for (std::size_t p = 0; p < n; ++p) {
    int best = 0;
    for (int k = 0; k < K; ++k) {
      const double t = double(I[p]) - r.model.means[k];
      D[p * K + k] = c[k] + t * t * inv2v[k];
      if (D[p * K + k] < D[p * K + best]) best = k;
    }
    r.gmm_labels[p] = std::uint32_t(best);
  }
  // Costs are used up to a constant per voxel: shift so the minimum is 0 (better conditioned).
  for (std::size_t p = 0; p < n; ++p) {
    const double m = D[p * K + r.gmm_labels[p]];
    for (int k = 0; k < K; ++k) D[p * K + k] -= m;
  }
  // 3. n-links.
  r.sigma = opt.sigma;
  if (!(r.sigma > 0)) {
    double s = 0;
    std::size_t cnt = 0;
    const std::int64_t nx = dims[0], ny = dims[1];
    for (std::size_t p = 0; p < n; ++p) {
      const std::int64_t i = std::int64_t(p % nx), j = std::int64_t((p / nx) % ny);
      if (i + 1 < nx) s += std::pow(double(I[p + 1]) - I[p], 2), ++cnt;
      if (j + 1 < ny) s += std::pow(double(I[p + nx]) - I[p], 2), ++cnt;
      if (p + std::size_t(nx * ny) < n) s += std::pow(double(I[p + nx * ny]) - I[p], 2), ++cnt;
    }
    r.sigma = cnt ? std::sqrt(s / double(cnt)) : 1.0;
    if (!(r.sigma > 0)) r.sigma = 1.0;
  }
  EdgeList e = grid_nlinks(dims, spacing, I, GridConnectivity::six, r.sigma, opt.lambda);
  // 4. α-expansion.
  r.energy_init = labelling_energy(std::uint32_t(n), K, D.data(), e, nullptr, r.gmm_labels.data());
  AlphaExpansionResult ax = alpha_expansion(std::uint32_t(n), K, D.data(), e, nullptr, r.gmm_labels, opt.expansion);
  r.labels = std::move(ax.labels);
  r.energy = ax.energy;
  r.cycles = ax.cycles;
  return r;
}

}  // namespace vseg::cluster
