// Voxel FCM over the intensity histogram; see voxel_fcm.hpp.
#include "vseg/voxel_fcm.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.hpp"

namespace vseg {

namespace {

// Labels 1..K by increasing centre from a fit's centres, each voxel to its nearest centre.
VoxelFcmResult label_by_centres(const Volume<float>& volume, const cluster::FcmResult& r) {
  const int k = int(r.centers.size());
  std::vector<double> c = r.centers;
  std::sort(c.begin(), c.end());
  VoxelFcmResult out;
  static_cast<Grid&>(out.labels) = volume.grid();
  out.labels.data.resize(volume.data.size());
  const std::size_t n = volume.data.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const double v = volume.data[i];
    int best = 0;
    double bd = std::abs(v - c[0]);
    for (int q = 1; q < k; ++q) {
      const double d = std::abs(v - c[std::size_t(q)]);
      if (d < bd) bd = d, best = q;
    }
    out.labels.data[i] = best + 1;
  }
  out.centers = c;
  out.iterations = r.iterations;
  return out;
}

}  // namespace

VoxelFcmResult voxel_fcm(const Volume<float>& volume, int classes, const cluster::FcmOptions& opt, std::size_t bins) {
  if (volume.data.empty()) throw Error("voxel FCM: empty volume");
  if (bins < 2) throw Error("voxel FCM: at least 2 bins");
  const auto [mn, mx] = std::minmax_element(volume.data.begin(), volume.data.end());
  const double lo = *mn, hi = *mx;
  if (!std::isfinite(lo) || !std::isfinite(hi)) throw Error("voxel FCM: non-finite voxel values");
  const double width = hi > lo ? (hi - lo) / double(bins) : 1.0;
  std::vector<double> count(bins, 0), sum(bins, 0);
  for (float f : volume.data) {
    const std::size_t b = std::min(bins - 1, std::size_t((double(f) - lo) / width));
    count[b] += 1;
    sum[b] += f;
  }
  std::vector<double> x, w;
  for (std::size_t b = 0; b < bins; ++b)
    if (count[b] > 0) {
      x.push_back(sum[b] / count[b]);
      w.push_back(count[b]);
    }
  const cluster::SampleView s{x.data(), w.data(), x.size(), 1};
  // A volume of fewer distinct values than classes (a binary mask: two) gets one class each.
  VoxelFcmResult out = label_by_centres(volume, cluster::fcm(s, std::min<int>(classes, int(x.size())), opt));
  out.samples = x.size();
  return out;
}

VoxelFcmResult voxel_fcm_exact(const Volume<float>& volume, int classes, const cluster::FcmOptions& opt) {
  std::vector<double> x(volume.data.begin(), volume.data.end());
  const cluster::SampleView s{x.data(), nullptr, x.size(), 1};
  VoxelFcmResult out = label_by_centres(volume, cluster::fcm(s, classes, opt));
  out.samples = x.size();
  return out;
}

}  // namespace vseg
