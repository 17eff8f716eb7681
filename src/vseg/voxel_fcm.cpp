#include "vseg/voxel_fcm.hpp"

#include <algorithm>
#include <numeric>

namespace vseg {

VoxelFcmResult voxel_fcm(const Volume<float>& volume, int classes, const cluster::FcmOptions& opt) {
  std::vector<double> x(volume.data.begin(), volume.data.end());
  cluster::SampleView s{x.data(), nullptr, x.size(), 1};
  cluster::FcmResult r = cluster::fcm(s, classes, opt);
  const int k = int(r.centers.size());
  std::vector<int> order(static_cast<std::size_t>(k));
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return r.centers[std::size_t(a)] < r.centers[std::size_t(b)]; });
  std::vector<std::int32_t> rank(static_cast<std::size_t>(k));
  for (int q = 0; q < k; ++q) rank[std::size_t(order[std::size_t(q)])] = q + 1;
  VoxelFcmResult out;
  static_cast<Grid&>(out.labels) = volume.grid();
  out.labels.data.resize(volume.data.size());
  for (std::size_t n = 0; n < x.size(); ++n) out.labels.data[n] = rank[r.labels[n]];
  for (int q = 0; q < k; ++q) out.centers.push_back(r.centers[std::size_t(order[std::size_t(q)])]);
  out.iterations = r.iterations;
  return out;
}

}  // namespace vseg
