// Voxel FCM over the histogram (src/vseg/voxel_fcm) against FCM over every voxel.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "core/error.hpp"
#include "vseg/voxel_fcm.hpp"

using namespace vseg;

namespace {

// Three tissues of integer intensity with noise: a CT-like volume.
Volume<float> three_tissues(bool integer, std::uint64_t seed) {
  Grid g;
  g.dims = {40, 30, 20};
  Volume<float> v(g);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, 25);
  for (std::int64_t k = 0; k < 20; ++k)
    for (std::int64_t j = 0; j < 30; ++j)
      for (std::int64_t i = 0; i < 40; ++i) {
        const double base = i < 15 ? -1000 : i < 30 ? 40 : 900;
        const double x = base + noise(rng);
        v.data[g.index(i, j, k)] = float(integer ? std::round(x) : x);
      }
  return v;
}

}  // namespace

TEST_CASE("voxel FCM over the histogram: the centres and labels of FCM over every voxel") {
  for (bool integer : {true, false}) {
    CAPTURE(integer);
    const Volume<float> v = three_tissues(integer, 3);
    cluster::FcmOptions o;
    o.tol = 1e-9;
    o.max_iter = 300;
    const VoxelFcmResult h = voxel_fcm(v, 3, o), e = voxel_fcm_exact(v, 3, o);
    REQUIRE(h.centers.size() == 3);
    // Integer data: every bin one value, the same objective: centres equal to rounding.
    // Float data: values move by less than a bin (1/65536 of the range, ~0.03 here).
    const double tol = integer ? 1e-6 : 0.05;
    for (std::size_t c = 0; c < 3; ++c) CHECK(std::abs(h.centers[c] - e.centers[c]) < tol);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < v.data.size(); ++i) differ += h.labels.data[i] != e.labels.data[i];
    CHECK(differ <= v.data.size() / 10000);
    CHECK(h.samples < v.data.size());
    CHECK(h.labels.grid().same_geometry(v.grid()));
  }
  Volume<float> empty;
  CHECK_THROWS_AS(voxel_fcm(empty, 2), Error);
}
