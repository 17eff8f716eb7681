// Tests of the image filters of src/volume: Gaussian smoothing, gradient, diffusion,
// power-law contrast, Canny 3-D, tissue edges, SUSAN corners.
#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "volume/gaussian.hpp"
#include "volume/volume.hpp"

using namespace vseg;

namespace {

Volume<float> random_volume(std::int64_t nx, std::int64_t ny, std::int64_t nz, Vec3 spacing,
                            unsigned seed) {
  Volume<float> v(nx, ny, nz);
  v.spacing = spacing;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  for (float& x : v.data) x = u(rng);
  return v;
}

// Slow twin of gaussian_filter: direct triple sum over the full 3-D truncated kernel,
// in double, with clamped (replicated) indices.
Volume<float> gaussian_brute(const Volume<float>& in, Vec3 sigma_mm) {
  std::vector<double> w[3];
  int R[3];
  for (int a = 0; a < 3; ++a) {
    double s = sigma_mm[a] / in.spacing[a];
    R[a] = sigma_mm[a] > 0 ? int(std::floor(4 * s + 0.5)) : 0;
    double z = 0;
    for (int t = -R[a]; t <= R[a]; ++t) {
      double g = R[a] ? std::exp(-0.5 * t * t / (s * s)) : 1.0;
      w[a].push_back(g);
      z += g;
    }
    for (double& g : w[a]) g /= z;
  }
  Volume<float> out(in.grid());
  auto cl = [](std::int64_t i, std::int64_t n) { return std::clamp<std::int64_t>(i, 0, n - 1); };
  for (std::int64_t k = 0; k < in.nz(); ++k)
    for (std::int64_t j = 0; j < in.ny(); ++j)
      for (std::int64_t i = 0; i < in.nx(); ++i) {
        double acc = 0;
        for (int c = -R[2]; c <= R[2]; ++c)
          for (int b = -R[1]; b <= R[1]; ++b)
            for (int a = -R[0]; a <= R[0]; ++a)
              acc += w[0][a + R[0]] * w[1][b + R[1]] * w[2][c + R[2]] *
                     in(cl(i + a, in.nx()), cl(j + b, in.ny()), cl(k + c, in.nz()));
        out(i, j, k) = float(acc);
      }
  return out;
}

}  // namespace

TEST_CASE("gaussian_filter: equals the direct 3-D sum with anisotropic spacing and replicated borders") {
  const unsigned seed = 11;
  CAPTURE(seed);
  Volume<float> v = random_volume(13, 9, 7, {0.5, 0.7, 1.25}, seed);
  Vec3 sigma{0.9, 0.6, 1.3};  // mm -> 1.8, 0.86, 1.04 voxels; radii 7, 3, 4 (> half the dims)
  Volume<float> fast = gaussian_filter(v, sigma);
  Volume<float> slow = gaussian_brute(v, sigma);
  REQUIRE(fast.data.size() == slow.data.size());
  double maxerr = 0;
  for (std::size_t n = 0; n < v.data.size(); ++n)
    maxerr = std::max(maxerr, double(std::abs(fast.data[n] - slow.data[n])));
  CHECK(maxerr < 2e-6);
  CHECK(fast.same_geometry(v));
}

TEST_CASE("gaussian_filter: constant stays constant, impulse gives the normalised sampled kernel") {
  Volume<float> c(10, 11, 12, 3.5f);
  c.spacing = {0.5, 1.0, 2.0};
  Volume<float> cs = gaussian_filter(c, {1.0, 1.0, 1.0});
  for (float x : cs.data) CHECK(x == doctest::Approx(3.5).epsilon(1e-6));

  Volume<float> d(41, 41, 41, 0.f);
  d(20, 20, 20) = 1.f;
  const double s = 2.0;  // voxels (spacing 1)
  Volume<float> g = gaussian_filter(d, {s, s, s});
  double sum = 0;
  for (float x : g.data) sum += x;
  CHECK(sum == doctest::Approx(1.0).epsilon(1e-5));
  // Separable: g(i,j,k) = w(i) w(j) w(k) with w the 1-D kernel normalised over -8..8.
  double z = 0;
  for (int t = -8; t <= 8; ++t) z += std::exp(-0.5 * t * t / (s * s));
  auto w = [&](int t) { return std::abs(t) <= 8 ? std::exp(-0.5 * t * t / (s * s)) / z : 0.0; };
  for (int t : {0, 1, 3, 8, 9})
    CHECK(g(20 + t, 20, 20) == doctest::Approx(w(t) * w(0) * w(0)).epsilon(1e-5));
  CHECK(g(22, 19, 23) == doctest::Approx(w(2) * w(1) * w(3)).epsilon(1e-5));
  // Variance of the response along x is s^2 (up to the truncation at 4 s).
  double var = 0;
  for (std::int64_t i = 0; i < 41; ++i)
    for (std::int64_t j = 0; j < 41; ++j)
      for (std::int64_t k = 0; k < 41; ++k) var += g(i, j, k) * double((i - 20) * (i - 20));
  CHECK(var == doctest::Approx(s * s).epsilon(2e-3));
}

TEST_CASE("gaussian_filter: sigma 0 on an axis leaves that axis alone; bad sigma throws") {
  Volume<float> v = random_volume(6, 5, 4, {1, 1, 1}, 3);
  Volume<float> g = gaussian_filter(v, {0, 0, 0});
  CHECK(g.data == v.data);
  Volume<float> gy = gaussian_filter(v, {0, 1.0, 0});
  Volume<float> gy_ref = gaussian_brute(v, {0, 1.0, 0});
  for (std::size_t n = 0; n < v.data.size(); ++n) CHECK(gy.data[n] == doctest::Approx(gy_ref.data[n]).epsilon(1e-5));
  CHECK_THROWS_AS(gaussian_filter(v, {-1, 0, 0}), Error);
  CHECK_THROWS_AS(gaussian_filter(v, {0, NAN, 0}), Error);
}

TEST_CASE("gaussian_filter: 1 thread and 2 threads give identical output") {
  Volume<float> v = random_volume(37, 29, 23, {0.5, 0.5, 1.25}, 7);
  omp_set_num_threads(1);
  Volume<float> a = gaussian_filter(v, {1.0, 1.0, 1.0});
  omp_set_num_threads(2);
  Volume<float> b = gaussian_filter(v, {1.0, 1.0, 1.0});
  CHECK(a.data == b.data);
}
