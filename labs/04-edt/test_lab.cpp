// Lab 04 tests: the student's transform against the engine's vseg::edt_squared and a
// brute-force twin (minimum over every feature voxel).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "common/lab.hpp"
#include "lab.hpp"
#include "volume/edt.hpp"

namespace {

constexpr double INF = std::numeric_limits<double>::infinity();

using Rng = lab::Rng;

vseg::Volume<std::uint8_t> random_features(int nx, int ny, int nz, vseg::Vec3 spacing, double density, std::uint64_t seed) {
  vseg::Volume<std::uint8_t> v(nx, ny, nz, 0);
  v.spacing = spacing;
  Rng r{seed};
  for (auto& x : v.data) x = r.uniform() < density;
  return v;
}

// The slow, obviously correct twin: squared distance to every feature voxel, summed x, y, z.
double brute_d2(const vseg::Volume<std::uint8_t>& f, std::int64_t i, std::int64_t j, std::int64_t k) {
  double best = INF;
  for (std::int64_t c = 0; c < f.nz(); ++c)
    for (std::int64_t b = 0; b < f.ny(); ++b)
      for (std::int64_t a = 0; a < f.nx(); ++a) {
        if (!f(a, b, c)) continue;
        const double dx = f.spacing.x * double(i - a), dy = f.spacing.y * double(j - b), dz = f.spacing.z * double(k - c);
        best = std::min(best, (dx * dx + dy * dy) + dz * dz);
      }
  return best;
}

bool close(double a, double b) {
  if (a == INF || b == INF) return a == b;
  return std::fabs(a - b) <= 1e-12 * std::max(1.0, std::fabs(b));
}

}  // namespace

TEST_CASE("step1: the 1-D lower envelope equals the minimum over every parabola") {
  Rng r{1};
  for (int trial = 0; trial < 300; ++trial) {
    const std::int64_t n = 1 + std::int64_t(r.uniform() * 60);
    const double w = trial % 3 == 0 ? 1.0 : 0.1 + 5 * r.uniform();
    const double p_inf = trial % 4 == 0 ? 0.95 : 0.5;
    std::vector<double> f(static_cast<std::size_t>(n)), d(static_cast<std::size_t>(n));
    std::vector<std::int64_t> arg(static_cast<std::size_t>(n));
    for (auto& x : f) x = r.uniform() < p_inf ? INF : (trial % 2 ? std::floor(20 * r.uniform()) : 30 * r.uniform());
    lab04::envelope_1d(f.data(), n, w, d.data(), arg.data());
    for (std::int64_t q = 0; q < n; ++q) {
      double best = INF;
      for (std::int64_t s = 0; s < n; ++s)
        if (f[std::size_t(s)] != INF) best = std::min(best, w * double(q - s) * double(q - s) + f[std::size_t(s)]);
      REQUIRE(close(d[std::size_t(q)], best));
      if (best == INF) {
        REQUIRE(arg[std::size_t(q)] == -1);
      } else {
        const std::int64_t s = arg[std::size_t(q)];
        REQUIRE(s >= 0);
        REQUIRE(s < n);
        REQUIRE(close(w * double(q - s) * double(q - s) + f[std::size_t(s)], best));
      }
    }
  }
  // one sample
  const double one = 0;
  double d1;
  std::int64_t a1;
  lab04::envelope_1d(&one, 1, 2.0, &d1, &a1);
  CHECK(d1 == 0);
  CHECK(a1 == 0);
}

TEST_CASE("step2: 3-D squared distances equal brute force and the engine, anisotropic spacing") {
  std::uint64_t seed = 10;
  for (vseg::Vec3 sp : {vseg::Vec3{1, 1, 1}, vseg::Vec3{0.5, 2, 1.25}, vseg::Vec3{0.3, 2.1, 0.9}})
    for (double dens : {0.002, 0.03, 0.4}) {
      const auto f = random_features(17, 13, 11, sp, dens, ++seed);
      const auto D = lab04::edt_squared(f);
      REQUIRE(D.same_geometry(f.grid()));
      const auto E = vseg::edt_squared(f);
      for (std::int64_t k = 0; k < f.nz(); ++k)
        for (std::int64_t j = 0; j < f.ny(); ++j)
          for (std::int64_t i = 0; i < f.nx(); ++i) {
            REQUIRE(close(D(i, j, k), brute_d2(f, i, j, k)));
            REQUIRE(close(D(i, j, k), E(i, j, k)));
          }
    }
  // no feature: +inf everywhere; one feature: the analytic distance
  const auto none = lab04::edt_squared(random_features(5, 4, 3, {1, 1, 1}, 0, 1));
  CHECK(std::all_of(none.data.begin(), none.data.end(), [](double x) { return x == INF; }));
  vseg::Volume<std::uint8_t> one(20, 9, 7, 0);
  one.spacing = {0.7, 1.1, 3.0};
  one(13, 2, 5) = 1;
  const auto D1 = lab04::edt_squared(one);
  for (std::int64_t k = 0; k < 7; ++k)
    for (std::int64_t j = 0; j < 9; ++j)
      for (std::int64_t i = 0; i < 20; ++i) {
        const double dx = 0.7 * double(i - 13), dy = 1.1 * double(j - 2), dz = 3.0 * double(k - 5);
        REQUIRE(close(D1(i, j, k), dx * dx + dy * dy + dz * dz));
      }
}

TEST_CASE("step3: the nearest-feature map names a feature voxel at the minimal distance") {
  std::uint64_t seed = 40;
  for (double dens : {0.0, 0.001, 0.02, 0.3}) {
    const auto f = random_features(31, 23, 19, {0.8, 1.0, 2.5}, dens, ++seed);
    std::vector<std::uint32_t> near, near_engine;
    const auto D = lab04::edt_squared(f, &near);
    const auto E = vseg::edt_squared(f, &near_engine);
    REQUIRE(near.size() == f.num_voxels());
    for (std::size_t v = 0; v < near.size(); ++v) {
      REQUIRE(close(D.data[v], E.data[v]));
      if (D.data[v] == INF) {
        REQUIRE(near[v] == vseg::NO_FEATURE);
        continue;
      }
      REQUIRE(near[v] < f.num_voxels());
      REQUIRE(f.data[near[v]] != 0);
      const std::int64_t i = std::int64_t(v) % f.nx(), j = (std::int64_t(v) / f.nx()) % f.ny(), k = std::int64_t(v) / (f.nx() * f.ny());
      const std::int64_t a = std::int64_t(near[v]) % f.nx(), b = (std::int64_t(near[v]) / f.nx()) % f.ny(),
                         c = std::int64_t(near[v]) / (f.nx() * f.ny());
      const double dx = 0.8 * double(i - a), dy = 1.0 * double(j - b), dz = 2.5 * double(k - c);
      REQUIRE(close((dx * dx + dy * dy) + dz * dz, D.data[v]));
      if (f.data[v]) REQUIRE(near[v] == v);  // a feature is its own nearest feature
    }
  }
}
