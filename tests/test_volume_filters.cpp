// Tests of the image filters of src/volume: Gaussian smoothing, gradient, diffusion,
// power-law contrast, Canny 3-D, tissue edges, SUSAN corners.
#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
#include <iterator>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "core/error.hpp"
#include "phantom_raster.hpp"
#include "volume/canny3d.hpp"
#include "volume/diffusion.hpp"
#include "volume/gaussian.hpp"
#include "volume/gradient.hpp"
#include "volume/power_law.hpp"
#include "volume/susan3d.hpp"
#include "volume/tissue_edges.hpp"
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

TEST_CASE("gaussian_filter: kernels longer than the volume (taps folded onto the borders) equal the direct sum") {
  Volume<float> v = random_volume(6, 5, 4, {1.0, 0.8, 1.5}, 23);
  const Vec3 sigma{3.0, 2.0, 6.0};  // voxels 3, 2.5, 4: radii 12, 10, 16, all beyond the dims
  const Volume<float> fast = gaussian_filter(v, sigma);
  const Volume<float> slow = gaussian_brute(v, sigma);
  double maxerr = 0;
  for (std::size_t n = 0; n < v.data.size(); ++n) maxerr = std::max(maxerr, double(std::abs(fast.data[n] - slow.data[n])));
  CHECK(maxerr < 2e-6);
  // A sigma of a kilometre: each line tends to the mean of its two border voxels, at the
  // cost of the line's length (4 sigma = 4e6 taps used to be walked for every voxel).
  Grid g;
  g.dims = {8, 3, 2};
  g.spacing = {1, 1, 1};
  Volume<float> ramp(g, 0.0f);
  for (std::int64_t k = 0; k < 2; ++k)
    for (std::int64_t j = 0; j < 3; ++j)
      for (std::int64_t i = 0; i < 8; ++i) ramp(i, j, k) = float(i + 10 * j);
  const Volume<float> flat = gaussian_filter(ramp, {1e6, 0, 0});
  for (std::int64_t j = 0; j < 3; ++j)
    for (std::int64_t i = 0; i < 8; ++i) CHECK(flat(i, j, 1) == doctest::Approx(3.5 + 10 * j).epsilon(1e-4));
  CHECK_THROWS_AS(gaussian_filter(ramp, {1e9, 0, 0}), Error);  // 4e9 taps: refused
}

TEST_CASE("gaussian_filter: several row blocks (ny = 70, a partial last block) equal the direct sum, 1 and 2 threads") {
  const unsigned seed = 12;
  CAPTURE(seed);
  Volume<float> v = random_volume(11, 70, 9, {0.5, 0.4, 1.25}, seed);
  const Vec3 sigma{0.6, 1.1, 1.4};  // voxels 1.2, 2.75, 1.12: y radius 11 reaches across blocks
  const Volume<float> slow = gaussian_brute(v, sigma);
  Volume<float> fast[2];
  for (int th : {1, 2}) {
    omp_set_num_threads(th);
    fast[th - 1] = gaussian_filter(v, sigma);
  }
  CHECK(fast[0].data == fast[1].data);
  double maxerr = 0;
  for (std::size_t n = 0; n < v.data.size(); ++n)
    maxerr = std::max(maxerr, double(std::abs(fast[0].data[n] - slow.data[n])));
  CHECK(maxerr < 2e-6);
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

TEST_CASE("gradient_central: linear ramp gives the exact slope in mm, borders one-sided over half the stencil") {
  Volume<float> v(6, 5, 4);
  v.spacing = {0.5, 2.0, 1.25};
  for (std::int64_t k = 0; k < 4; ++k)
    for (std::int64_t j = 0; j < 5; ++j)
      for (std::int64_t i = 0; i < 6; ++i) v(i, j, k) = float(3 * i * 0.5 - 2 * j * 2.0 + 0.5 * k * 1.25);
  GradientField g = gradient_central(v);
  Volume<float> m = gradient_magnitude(v);
  CHECK(g.gi(2, 2, 2) == doctest::Approx(3));
  CHECK(g.gj(2, 2, 2) == doctest::Approx(-2));
  CHECK(g.gk(2, 2, 1) == doctest::Approx(0.5));
  CHECK(g.gi(0, 2, 2) == doctest::Approx(1.5));   // (I1 - I0) / (2 s)
  CHECK(g.gk(2, 2, 3) == doctest::Approx(0.25));
  CHECK(m(3, 2, 1) == doctest::Approx(std::sqrt(9 + 4 + 0.25)));
  Vec3 a = gradient_at(v, 0, 4, 3);
  CHECK(a.x == doctest::Approx(g.gi(0, 4, 3)));
  CHECK(a.y == doctest::Approx(g.gj(0, 4, 3)));
  CHECK(a.z == doctest::Approx(g.gk(0, 4, 3)));
}

TEST_CASE("power_law: window, clamp and gamma") {
  Volume<float> v(5, 1, 1);
  v.data = {-100, 0, 50, 100, 400};
  Volume<float> o = power_law(v, {0, 100, 2.0});
  CHECK(o.data[0] == 0);
  CHECK(o.data[1] == 0);
  CHECK(o.data[2] == doctest::Approx(0.25));
  CHECK(o.data[3] == doctest::Approx(1));
  CHECK(o.data[4] == doctest::Approx(1));
  CHECK_THROWS_AS(power_law(v, {10, 10, 1}), Error);
  CHECK_THROWS_AS(power_law(v, {0, 10, 0}), Error);
}

namespace {

const DiffusionParams kSchemes[] = {
    {DiffusionScheme::perona_malik, Conductance::exponential, 15, 0, 10},
    {DiffusionScheme::perona_malik, Conductance::quadratic, 15, 0, 10},
    {DiffusionScheme::curvature, Conductance::exponential, 15, 0, 10},
};

// Slow twin of one Perona-Malik step: the six face fluxes of every voxel evaluated
// directly from the formula in diffusion.hpp (replicated borders give zero flux).
Volume<float> perona_malik_brute(const Volume<float>& in, const DiffusionParams& p, int iterations) {
  const double dt = p.time_step == 0 ? diffusion_max_time_step(in.spacing, p.scheme) : p.time_step;
  const float inv_k2 = float(1 / (p.kappa * p.kappa));
  const float w[3] = {float(1 / (in.spacing.x * in.spacing.x)), float(1 / (in.spacing.y * in.spacing.y)),
                      float(1 / (in.spacing.z * in.spacing.z))};
  auto flux = [&](float D, float wa) {
    const float u = D * D * wa * inv_k2;
    const float c = p.conductance == Conductance::exponential ? std::exp(-u) : 1.f / (1.f + u);
    return c * D * wa;
  };
  Volume<float> cur = in;
  for (int it = 0; it < iterations; ++it) {
    Volume<float> next(in.grid());
    auto at = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
      return cur(std::clamp<std::int64_t>(i, 0, in.nx() - 1), std::clamp<std::int64_t>(j, 0, in.ny() - 1),
                 std::clamp<std::int64_t>(k, 0, in.nz() - 1));
    };
    for (std::int64_t k = 0; k < in.nz(); ++k)
      for (std::int64_t j = 0; j < in.ny(); ++j)
        for (std::int64_t i = 0; i < in.nx(); ++i) {
          const float v = cur(i, j, k);
          // F(a+1/2) - F(a-1/2) per axis, F(p + e/2) = flux(I(p + e) - I(p)), 0 on borders
          auto face = [&](float hi, float lo, float wa, bool inside) { return inside ? flux(hi - lo, wa) : 0.f; };
          float s = face(at(i + 1, j, k), v, w[0], i + 1 < in.nx()) - face(v, at(i - 1, j, k), w[0], i > 0);
          s += face(at(i, j + 1, k), v, w[1], j + 1 < in.ny()) - face(v, at(i, j - 1, k), w[1], j > 0);
          s += face(at(i, j, k + 1), v, w[2], k + 1 < in.nz()) - face(v, at(i, j, k - 1), w[2], k > 0);
          next(i, j, k) = v + float(dt) * s;
        }
    cur = next;
  }
  return cur;
}

double mean_of(const Volume<float>& v) {
  double s = 0;
  for (float x : v.data) s += x;
  return s / double(v.data.size());
}

}  // namespace

TEST_CASE("anisotropic_diffusion: a constant image stays constant, every scheme") {
  Volume<float> c(9, 8, 7, 42.f);
  c.spacing = {0.5, 0.5, 1.25};
  for (const DiffusionParams& p : kSchemes) {
    Volume<float> o = anisotropic_diffusion(c, p);
    for (float x : o.data) REQUIRE(x == 42.f);
  }
}

TEST_CASE("anisotropic_diffusion: Perona-Malik conserves the mean with Neumann borders") {
  Volume<float> v = random_volume(17, 13, 11, {0.5, 0.7, 1.25}, 5);
  for (float& x : v.data) x *= 50;
  for (int n = 0; n < 2; ++n) {
    DiffusionParams p = kSchemes[n];
    p.kappa = 30;
    Volume<float> o = anisotropic_diffusion(v, p);
    CHECK(mean_of(o) == doctest::Approx(mean_of(v)).epsilon(1e-5));
    double ch = 0;
    for (std::size_t q = 0; q < v.data.size(); ++q) ch += std::abs(o.data[q] - v.data[q]);
    CHECK(ch > 1.0 * double(v.data.size()));  // it did diffuse
  }
}

TEST_CASE("anisotropic_diffusion: noise variance drops in flat regions, a step edge moves < 0.5 voxel") {
  const unsigned seed = 9;
  CAPTURE(seed);
  const std::int64_t nx = 40, ny = 12, nz = 12;
  Volume<float> v(nx, ny, nz);
  v.spacing = {1, 1, 1};
  std::mt19937 rng(seed);
  std::normal_distribution<float> nd(0, 5);
  const double edge = 20.3;  // step between values 0 and 100 at x = 20.3 (partial voxel 20)
  for (std::int64_t k = 0; k < nz; ++k)
    for (std::int64_t j = 0; j < ny; ++j)
      for (std::int64_t i = 0; i < nx; ++i) {
        double frac = std::clamp(double(i) + 0.5 - edge, 0.0, 1.0);
        v(i, j, k) = float(100 * frac) + nd(rng);
      }
  auto flat_var = [&](const Volume<float>& w) {
    double s = 0, s2 = 0, n = 0;
    for (std::int64_t k = 0; k < nz; ++k)
      for (std::int64_t j = 0; j < ny; ++j)
        for (std::int64_t i = 2; i < 14; ++i) {
          s += w(i, j, k);
          s2 += double(w(i, j, k)) * w(i, j, k);
          n += 1;
        }
    return s2 / n - (s / n) * (s / n);
  };
  // Mean position (over rows) of the 50-crossing, by linear interpolation.
  auto crossing = [&](const Volume<float>& w) {
    double sum = 0;
    for (std::int64_t k = 0; k < nz; ++k)
      for (std::int64_t j = 0; j < ny; ++j) {
        double x = 0;
        for (std::int64_t i = 10; i < 30; ++i)
          if (w(i, j, k) < 50 && w(i + 1, j, k) >= 50) {
            x = double(i) + (50 - w(i, j, k)) / (w(i + 1, j, k) - w(i, j, k));
            break;
          }
        sum += x;
      }
    return sum / double(ny * nz);
  };
  const double var0 = flat_var(v), x0 = crossing(v);
  CHECK(std::abs(x0 - edge) < 0.5);
  for (const DiffusionParams& p : kSchemes) {
    Volume<float> o = anisotropic_diffusion(v, p);
    CAPTURE(int(p.scheme));
    CAPTURE(int(p.conductance));
    CHECK(flat_var(o) < 0.4 * var0);
    CHECK(std::abs(crossing(o) - x0) < 0.5);
  }
}

TEST_CASE("anisotropic_diffusion: the 3-D stability bound for the spacing is enforced") {
  Volume<float> v(4, 4, 4, 1.f);
  v.spacing = {0.5, 0.5, 1.25};
  const double b = diffusion_max_time_step(v.spacing, DiffusionScheme::perona_malik);
  CHECK(b == doctest::Approx(1.0 / (2 * (4 + 4 + 0.64))));
  DiffusionParams p;
  p.time_step = b * 1.01;
  CHECK_THROWS_AS(anisotropic_diffusion(v, p), Error);
  p.time_step = b;
  CHECK_NOTHROW(anisotropic_diffusion(v, p));
  p.scheme = DiffusionScheme::curvature;
  CHECK_THROWS_AS(anisotropic_diffusion(v, p), Error);
  p.kappa = -1;
  p.time_step = 0;
  CHECK_THROWS_AS(anisotropic_diffusion(v, p), Error);
}

TEST_CASE("anisotropic_diffusion: Perona-Malik equals its per-voxel six-face twin exactly, 1 and 2 threads") {
  Volume<float> v = random_volume(19, 14, 23, {0.5, 0.75, 1.25}, 21);
  for (float& x : v.data) x *= 20;
  for (int n = 0; n < 2; ++n) {
    DiffusionParams p = kSchemes[n];
    p.kappa = 8;
    p.iterations = 3;
    const Volume<float> ref = perona_malik_brute(v, p, 3);
    for (int th : {1, 2}) {
      CAPTURE(th);
      CAPTURE(n);
      omp_set_num_threads(th);
      const Volume<float> o = anisotropic_diffusion(v, p);
      std::size_t bad = 0;
      for (std::size_t q = 0; q < o.data.size(); ++q) bad += o.data[q] != ref.data[q];
      CHECK(bad == 0);
    }
  }
}

TEST_CASE("anisotropic_diffusion: 1 thread and 2 threads give identical output") {
  Volume<float> v = random_volume(33, 21, 17, {0.5, 0.5, 1.25}, 13);
  for (const DiffusionParams& p : kSchemes) {
    DiffusionParams q = p;
    q.iterations = 3;
    q.kappa = 0.5;
    omp_set_num_threads(1);
    Volume<float> a = anisotropic_diffusion(v, q);
    omp_set_num_threads(2);
    Volume<float> b = anisotropic_diffusion(v, q);
    CHECK(a.data == b.data);
  }
}

namespace {

// Precision: fraction of edge voxels whose centre is within one voxel (max spacing) of the
// surface. Recall: fraction of surface voxels (|sdf| <= half a voxel) with an edge voxel in
// their 26-neighbourhood. Sub-voxel: mean |sdf| of the sub-voxel positions, in voxels.
template <class Shape>
void check_canny_on(const Shape& shape, const Volume<float>& v, const CannyResult& r, double min_pr,
                    double max_sub) {
  const double vox = std::max({v.spacing.x, v.spacing.y, v.spacing.z});
  REQUIRE(r.voxel.size() > 100);
  std::size_t good = 0;
  double sub = 0;
  for (std::size_t e = 0; e < r.voxel.size(); ++e) {
    const std::uint32_t n = r.voxel[e];
    const std::int64_t i = n % v.nx(), j = (n / v.nx()) % v.ny(), k = n / (v.nx() * v.ny());
    const Vec3 c{i * v.spacing.x, j * v.spacing.y, k * v.spacing.z};
    good += std::abs(shape.sdf(c)) <= vox;
    sub += std::abs(shape.sdf(r.position[e])) / vox;
  }
  const double precision = double(good) / double(r.voxel.size());
  const double mean_sub = sub / double(r.voxel.size());
  std::size_t surf = 0, found = 0;
  const double half = 0.5 * std::min({v.spacing.x, v.spacing.y, v.spacing.z});
  for (std::int64_t k = 1; k + 1 < v.nz(); ++k)
    for (std::int64_t j = 1; j + 1 < v.ny(); ++j)
      for (std::int64_t i = 1; i + 1 < v.nx(); ++i) {
        if (std::abs(shape.sdf({i * v.spacing.x, j * v.spacing.y, k * v.spacing.z})) > half) continue;
        ++surf;
        bool f = false;
        for (int c = -1; c <= 1 && !f; ++c)
          for (int b = -1; b <= 1 && !f; ++b)
            for (int a = -1; a <= 1 && !f; ++a) f = r.edges(i + a, j + b, k + c) != 0;
        found += f;
      }
  const double recall = double(found) / double(surf);
  CAPTURE(r.voxel.size());
  CAPTURE(precision);
  CAPTURE(recall);
  CAPTURE(mean_sub);
  CHECK(precision >= min_pr);
  CHECK(recall >= min_pr);
  CHECK(mean_sub <= max_sub);
  // The reported direction is the outward normal's opposite (towards the brighter inside).
  double along = 0;
  for (std::size_t e = 0; e < r.voxel.size(); ++e) {
    const Vec3 p = r.position[e];
    const double d = 1e-3;
    Vec3 gsdf{(shape.sdf(p + Vec3{d, 0, 0}) - shape.sdf(p - Vec3{d, 0, 0})) / (2 * d),
              (shape.sdf(p + Vec3{0, d, 0}) - shape.sdf(p - Vec3{0, d, 0})) / (2 * d),
              (shape.sdf(p + Vec3{0, 0, d}) - shape.sdf(p - Vec3{0, 0, d})) / (2 * d)};
    along += -dot(normalized(gsdf), r.normal[e]);
  }
  CHECK(along / double(r.voxel.size()) > 0.95);
}

}  // namespace

TEST_CASE("canny_3d: sphere phantom, precision and recall >= 0.95 within one voxel, sub-voxel error <= 0.2 voxel") {
  const unsigned seed = 21;
  CAPTURE(seed);
  testing::Ball ball{{20.2, 19.7, 20.4}, 12.3};
  Volume<float> v = testing::rasterize(ball, 41, 40, 41, {1, 1, 1}, 0.f, 100.f, 6, 2.f, seed);
  CannyParams p{1.0, 8, 20};
  CannyResult r = canny_3d(v, p);
  check_canny_on(ball, v, r, 0.95, 0.2);
}

TEST_CASE("canny_3d: sphere with anisotropic spacing 0.8 x 0.8 x 1.2 mm") {
  testing::Ball ball{{16.1, 15.8, 16.3}, 10.2};
  Volume<float> v = testing::rasterize(ball, 41, 41, 28, {0.8, 0.8, 1.2}, 0.f, 100.f, 6, 2.f, 4);
  CannyResult r = canny_3d(v, {1.2, 8, 20});
  check_canny_on(ball, v, r, 0.95, 0.2);
}

TEST_CASE("canny_3d: box phantom, precision and recall >= 0.95 within one voxel, sub-voxel error <= 0.2 voxel") {
  testing::Box box{{8.3, 9.7, 10.1}, {30.6, 27.2, 29.4}};
  Volume<float> v = testing::rasterize(box, 40, 38, 40, {1, 1, 1}, 10.f, 110.f, 6, 2.f, 8);
  CannyResult r = canny_3d(v, {1.0, 8, 20});
  check_canny_on(box, v, r, 0.95, 0.2);
}

TEST_CASE("unit_gradient_divergence: equals its slow twin (differences of unit gradients) and -2/r on a blurred ball") {
  // The twin: div u by central differences of the unit gradients at the six neighbours (a
  // different stencil from the Hessian's); both approximate -2/r on the level surfaces of a
  // blurred ball (the level surface through a voxel at distance r is a sphere of radius r).
  testing::Ball ball{{15.3, 14.8, 15.6}, 9.0};
  const Volume<float> v = testing::rasterize(ball, 31, 31, 31, {1, 1, 1}, 0.f, 100.f, 6, 0.f, 1);
  const Volume<float> S = gaussian_filter(v, {1.5, 1.5, 1.5});
  const auto unit = [&](std::int64_t i, std::int64_t j, std::int64_t k) { return normalized(gradient_at(S, i, j, k)); };
  std::size_t n = 0;
  double worst_twin = 0, worst_exact = 0;
  for (std::int64_t k = 2; k + 2 < 31; ++k)
    for (std::int64_t j = 2; j + 2 < 31; ++j)
      for (std::int64_t i = 2; i + 2 < 31; ++i) {
        const Vec3 c{double(i), double(j), double(k)};
        if (std::abs(ball.sdf(c)) > 1.0) continue;  // near the boundary, where |grad S| is large
        const double fast = unit_gradient_divergence(S, i, j, k);
        const double twin = 0.5 * ((unit(i + 1, j, k).x - unit(i - 1, j, k).x) + (unit(i, j + 1, k).y - unit(i, j - 1, k).y) +
                                   (unit(i, j, k + 1).z - unit(i, j, k - 1).z));
        const double exact = -2.0 / norm(c - ball.c);
        worst_twin = std::max(worst_twin, std::abs(fast - twin) / std::abs(exact));
        worst_exact = std::max(worst_exact, std::abs(fast - exact) / std::abs(exact));
        ++n;
      }
  CAPTURE(n);
  CAPTURE(worst_twin);
  CAPTURE(worst_exact);
  REQUIRE(n > 500);
  CHECK(worst_twin < 0.15);
  CHECK(worst_exact < 0.15);
  CHECK(unit_gradient_divergence(S, 0, 5, 5) == 0);  // border
  const Volume<float> flat(v.grid(), 3.f);
  CHECK(unit_gradient_divergence(flat, 5, 5, 5) == 0);  // no gradient
}

TEST_CASE("canny_3d: the curvature correction removes the sigma^2 H bias of a small ball's edge points") {
  // A noise-free ball of radius 8 voxels smoothed with sigma 1.5: the maxima of |grad S| lie
  // ~sigma^2 / r = 0.28 mm inside it; corrected, the mean signed distance is near 0.
  testing::Ball ball{{15.2, 15.7, 14.9}, 8.0};
  const Volume<float> v = testing::rasterize(ball, 31, 31, 31, {1, 1, 1}, 0.f, 100.f, 6, 0.f, 1);
  CannyParams p{1.5, 4, 10};
  p.curvature_correction = false;
  const CannyResult raw = canny_3d(v, p);
  p.curvature_correction = true;
  const CannyResult fixed = canny_3d(v, p);
  REQUIRE(raw.voxel == fixed.voxel);  // the same edge voxels; only positions move
  REQUIRE(raw.voxel.size() > 300);
  double before = 0, after = 0;
  for (std::size_t e = 0; e < raw.voxel.size(); ++e) {
    before += ball.sdf(raw.position[e]);
    after += ball.sdf(fixed.position[e]);
  }
  before /= double(raw.voxel.size());
  after /= double(raw.voxel.size());
  CAPTURE(before);
  CAPTURE(after);
  CHECK(before < -0.15);
  CHECK(std::abs(after) < 0.05);
  CHECK(raw.normal.size() == fixed.normal.size());
}

TEST_CASE("canny_3d: 1 thread and 2 threads give identical output; bad thresholds throw") {
  testing::Ball ball{{12, 12, 12}, 7.5};
  Volume<float> v = testing::rasterize(ball, 25, 25, 25, {1, 1, 1}, 0.f, 100.f, 4, 3.f, 2);
  omp_set_num_threads(1);
  CannyResult a = canny_3d(v, {1.0, 8, 20});
  omp_set_num_threads(2);
  CannyResult b = canny_3d(v, {1.0, 8, 20});
  CHECK(a.edges.data == b.edges.data);
  CHECK(a.voxel == b.voxel);
  CHECK(a.position.x == b.position.x);
  CHECK(a.position.z == b.position.z);
  CHECK(a.normal.y == b.normal.y);
  CHECK_THROWS_AS(canny_3d(v, {1.0, 30, 20}), Error);
}

namespace {

// Runs SUSAN on a box phantom and checks: every one of the 8 corners has a detection within
// 1.5 voxels, and there is no other detection (min_response_fraction 0.1 of the strongest).
void check_susan_box(const testing::Box& box, Vec3 sp, std::int64_t n, unsigned seed) {
  CAPTURE(seed);
  Volume<float> v = testing::rasterize(box, n, n, n, sp, 10.f, 110.f, 6, 2.f, seed);
  SusanParams p;  // defaults: r 5 mm, t 50 (half the contrast), g 0.3 N
  SusanResult r = susan_3d(v, p);
  const double vox = std::max({sp.x, sp.y, sp.z});
  bool hit[8] = {};
  std::size_t other = 0;
  double worst = 0;
  for (std::size_t c = 0; c < r.corners.size(); ++c) {
    double best = 1e9;
    int bm = -1;
    for (int m = 0; m < 8; ++m) {
      const Vec3 k{m & 1 ? box.hi.x : box.lo.x, m & 2 ? box.hi.y : box.lo.y, m & 4 ? box.hi.z : box.lo.z};
      if (norm(r.corners[c] - k) < best) {
        best = norm(r.corners[c] - k);
        bm = m;
      }
    }
    if (best <= 1.5 * vox && !hit[bm]) {
      hit[bm] = true;
      worst = std::max(worst, best / vox);
    } else {
      ++other;
    }
  }
  CAPTURE(r.corners.size());
  CAPTURE(worst);
  for (int m = 0; m < 8; ++m) CHECK(hit[m]);
  CHECK(other == 0);
}

}  // namespace

TEST_CASE("susan_3d: box phantoms, the 8 corners within 1.5 voxels and no other detection") {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  for (unsigned trial = 0; trial < 4; ++trial) {
    testing::Box box{{7 + 3 * u(rng), 7 + 3 * u(rng), 7 + 3 * u(rng)}, {26 + 4 * u(rng), 26 + 4 * u(rng), 26 + 4 * u(rng)}};
    check_susan_box(box, {1, 1, 1}, 38, 8 + trial);
  }
}

TEST_CASE("susan_3d: flat image has no response; 1 thread and 2 threads give identical output") {
  Volume<float> c(20, 20, 20, 7.f);
  SusanResult z = susan_3d(c, {});
  for (float x : z.response.data) REQUIRE(x == 0);
  CHECK(z.corners.size() == 0);
  testing::Box box{{6.2, 7.7, 6.6}, {20.3, 21.1, 19.8}};
  Volume<float> v = testing::rasterize(box, 28, 28, 28, {1, 1, 1}, 10.f, 110.f, 4, 2.f, 3);
  omp_set_num_threads(1);
  SusanResult a = susan_3d(v, {});
  omp_set_num_threads(2);
  SusanResult b = susan_3d(v, {});
  CHECK(a.response.data == b.response.data);
  CHECK(a.corners.x == b.corners.x);
  CHECK(a.strength == b.strength);
  CHECK_THROWS_AS(susan_3d(v, {0, 50, 0.3}), Error);
  // A mask of metres is refused at once (its box would be walked offset by offset).
  CHECK_THROWS_WITH(susan_3d(v, {1e6, 50, 0.3}), doctest::Contains("more than 1e8"));
}

TEST_CASE("tissue_edges: each window finds its own tissue boundary, the union keeps both") {
  // A "bone" ball (1000 HU) inside a "soft tissue" ball (40 HU) in air (-1000 HU).
  testing::Ball outer{{20.1, 19.8, 20.2}, 14.2}, inner{{20.1, 19.8, 20.2}, 6.3};
  Volume<float> v = testing::rasterize(outer, 41, 41, 41, {1, 1, 1}, -1000.f, 40.f, 4, 5.f, 12);
  Volume<float> b = testing::rasterize(inner, 41, 41, 41, {1, 1, 1}, 0.f, 960.f, 4, 0.f, 1);
  for (std::size_t n = 0; n < v.data.size(); ++n) v.data[n] += b.data[n];
  auto near_shell = [&](const CannyResult& r, const testing::Ball& s) {
    std::size_t k = 0;
    for (std::size_t e = 0; e < r.voxel.size(); ++e) k += std::abs(s.sdf(r.position[e])) <= 1.0;
    return k;
  };
  CannyResult bone = tissue_edges(v, tissue_presets("bone"));
  CannyResult soft = tissue_edges(v, tissue_presets("soft"));
  CannyResult both = tissue_edges(v, tissue_presets("bone,soft"));
  CHECK(near_shell(bone, inner) >= 0.95 * double(bone.voxel.size()));
  CHECK(near_shell(bone, outer) == 0);  // the air/soft boundary is below the bone window
  // The soft window sees the air/soft boundary, and the soft/bone one as well (clamped to 1).
  CHECK(near_shell(soft, outer) + near_shell(soft, inner) >= 0.95 * double(soft.voxel.size()));
  CHECK(near_shell(soft, outer) >= 0.7 * double(soft.voxel.size()));
  CHECK(bone.voxel.size() > 300);
  CHECK(soft.voxel.size() > 1500);
  // Union: every voxel of either set, once, index-sorted, mask consistent.
  std::vector<std::uint32_t> u;
  std::set_union(bone.voxel.begin(), bone.voxel.end(), soft.voxel.begin(), soft.voxel.end(), std::back_inserter(u));
  CHECK(both.voxel == u);
  std::size_t mask = 0;
  for (auto x : both.edges.data) mask += x;
  CHECK(mask == u.size());
  CHECK(both.position.size() == u.size());
  CHECK_THROWS_AS(tissue_presets("bone,liver"), Error);
}
