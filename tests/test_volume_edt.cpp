// Tests of the exact Euclidean distance transform (src/volume/edt) against its O(N F)
// brute-force twin, with anisotropic spacing.
#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "volume/edt.hpp"

using namespace vseg;

namespace {

// Squared distance between voxel centres, summed in the order x, y, z like edt_squared.
double d2_between(const Grid& g, std::size_t a, std::size_t b) {
  const std::int64_t nx = g.nx(), ny = g.ny();
  const std::int64_t ai = std::int64_t(a) % nx, aj = (std::int64_t(a) / nx) % ny, ak = std::int64_t(a) / (nx * ny);
  const std::int64_t bi = std::int64_t(b) % nx, bj = (std::int64_t(b) / nx) % ny, bk = std::int64_t(b) / (nx * ny);
  const double dx = double(ai - bi), dy = double(aj - bj), dz = double(ak - bk);
  const double wx = g.spacing.x * g.spacing.x, wy = g.spacing.y * g.spacing.y, wz = g.spacing.z * g.spacing.z;
  return (wx * (dx * dx) + wy * (dy * dy)) + wz * (dz * dz);
}

// The slow, obviously correct twin: minimum over all feature voxels.
std::vector<double> edt_brute(const Volume<std::uint8_t>& f) {
  std::vector<std::size_t> feats;
  for (std::size_t n = 0; n < f.data.size(); ++n)
    if (f.data[n]) feats.push_back(n);
  std::vector<double> out(f.data.size(), INFINITY);
  for (std::size_t n = 0; n < f.data.size(); ++n)
    for (std::size_t s : feats) out[n] = std::min(out[n], d2_between(f, n, s));
  return out;
}

Volume<std::uint8_t> random_features(std::int64_t nx, std::int64_t ny, std::int64_t nz, Vec3 sp, double density,
                                     unsigned seed) {
  Volume<std::uint8_t> f(nx, ny, nz, 0);
  f.spacing = sp;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  for (auto& x : f.data) x = u(rng) < density ? 1 : 0;
  return f;
}

// Dyadic spacings (0.5, 0.75, 1.25 mm, ...) make every squared distance exactly
// representable, so the transform must equal brute force bit for bit. For other spacings
// (0.3 mm is not a binary fraction) mathematically equal distances may round differently
// along different paths; there the bound is a few ulps.
void check_edt_against_brute(Vec3 sp, double dens, unsigned seed, double rel_tol) {
  CAPTURE(seed);
  CAPTURE(dens);
  CAPTURE(sp.x);
  CAPTURE(sp.y);
  CAPTURE(sp.z);
  Volume<std::uint8_t> f = random_features(19, 13, 11, sp, dens, seed);
  std::vector<std::uint32_t> nearest;
  Volume<double> d2 = edt_squared(f, &nearest);
  Volume<float> d = edt(f);
  std::vector<double> ref = edt_brute(f);
  std::size_t bad = 0, badidx = 0, badsqrt = 0;
  auto close = [&](double a, double b) { return rel_tol == 0 ? a == b : std::abs(a - b) <= rel_tol * b; };
  for (std::size_t n = 0; n < ref.size(); ++n) {
    if (std::isfinite(ref[n])) {
      bad += !close(d2.data[n], ref[n]);
      badidx += nearest[n] == NO_FEATURE || !f.data[nearest[n]] || !close(d2_between(f, n, nearest[n]), ref[n]);
      badsqrt += !close(d.data[n], float(std::sqrt(ref[n])));
    } else {
      bad += !std::isinf(d2.data[n]);
      badidx += nearest[n] != NO_FEATURE;
    }
  }
  CHECK(bad == 0);
  CHECK(badidx == 0);
  CHECK(badsqrt == 0);
}

}  // namespace

TEST_CASE("edt_squared: equals brute force exactly on random volumes with dyadic anisotropic spacing") {
  const Vec3 spacings[] = {{0.5, 0.75, 1.25}, {1, 1, 1}, {2, 0.25, 0.625}};
  unsigned seed = 100;
  for (const Vec3& sp : spacings)
    for (double dens : {0.002, 0.02, 0.2, 0.7}) check_edt_against_brute(sp, dens, ++seed, 0.0);
}

TEST_CASE("edt_squared: within 4 ulps of brute force for non-dyadic spacing (0.3 x 2.1 x 0.9 mm)") {
  unsigned seed = 200;
  for (double dens : {0.002, 0.02, 0.2, 0.7}) check_edt_against_brute({0.3, 2.1, 0.9}, dens, ++seed, 4.5e-16 * 4);
}

TEST_CASE("edt_squared: no features gives +inf and NO_FEATURE; one feature gives the exact ellipsoidal field") {
  Volume<std::uint8_t> f(7, 6, 5, 0);
  f.spacing = {0.5, 1, 2};
  std::vector<std::uint32_t> nearest;
  Volume<double> d2 = edt_squared(f, &nearest);
  for (std::size_t n = 0; n < d2.data.size(); ++n) {
    CHECK(std::isinf(d2.data[n]));
    CHECK(nearest[n] == NO_FEATURE);
  }
  f(6, 0, 4) = 1;
  d2 = edt_squared(f, &nearest);
  CHECK(d2(0, 5, 0) == doctest::Approx(9 + 25 + 64));
  CHECK(d2(6, 0, 4) == 0);
  CHECK(nearest[f.index(2, 3, 1)] == f.index(6, 0, 4));
}

TEST_CASE("edt_squared: 1 thread and 2 threads give identical distances and nearest indices") {
  Volume<std::uint8_t> f = random_features(45, 33, 29, {0.5, 0.5, 1.25}, 0.01, 77);
  std::vector<std::uint32_t> n1, n2;
  omp_set_num_threads(1);
  Volume<double> a = edt_squared(f, &n1);
  omp_set_num_threads(2);
  Volume<double> b = edt_squared(f, &n2);
  CHECK(a.data == b.data);
  CHECK(n1 == n2);
}

TEST_CASE("edt: 1 thread and 2 threads give identical distances and nearest indices; equals sqrt of edt_squared") {
  Volume<std::uint8_t> f = random_features(37, 21, 30, {0.75, 0.5, 1.25}, 0.005, 78);
  std::vector<std::uint32_t> n1, n2, n0;
  omp_set_num_threads(1);
  Volume<float> a = edt(f, &n1);
  omp_set_num_threads(2);
  Volume<float> b = edt(f, &n2);
  CHECK(a.data == b.data);
  CHECK(n1 == n2);
  const Volume<double> d2 = edt_squared(f, &n0);
  CHECK(n0 == n1);
  std::size_t bad = 0;
  for (std::size_t n = 0; n < d2.data.size(); ++n) bad += a.data[n] != float(std::sqrt(d2.data[n]));
  CHECK(bad == 0);
}

TEST_CASE("edt: flat grids (one voxel thick along x, y or z) equal brute force exactly") {
  const std::int64_t shapes[4][3] = {{1, 17, 13}, {17, 1, 13}, {17, 13, 1}, {23, 1, 1}};
  for (const auto& sh : shapes) {
    CAPTURE(sh[0]);
    CAPTURE(sh[1]);
    CAPTURE(sh[2]);
    Volume<std::uint8_t> f = random_features(sh[0], sh[1], sh[2], {0.5, 0.75, 1.25}, 0.04, 79);
    f.data[f.data.size() / 2] = 1;  // at least one feature
    const std::vector<double> ref = edt_brute(f);
    std::vector<std::uint32_t> nearest;
    const Volume<double> d2 = edt_squared(f, &nearest);
    const Volume<float> d = edt(f);
    std::size_t bad = 0;
    for (std::size_t n = 0; n < ref.size(); ++n)
      bad += d2.data[n] != ref[n] || d.data[n] != float(std::sqrt(ref[n])) || d2_between(f, n, nearest[n]) != ref[n];
    CHECK(bad == 0);
  }
}
