// Tests of the phantoms: exact solid SDFs, partial-volume rasterisation, the mesh voxeliser and
// the CT head phantom.
#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "cli_runner.hpp"
#include "core/mesh.hpp"
#include "io/mesh_io.hpp"
#include "io/volume_io.hpp"
#include "surface/voxelize.hpp"
#include "volume/phantom_head.hpp"
#include "volume/phantom_solids.hpp"
#include "scratch_dir.hpp"

using namespace vseg;

namespace {

constexpr double kPi = 3.14159265358979323846;
const SolidKind kAll[] = {SolidKind::box, SolidKind::cylinder, SolidKind::cone,
                          SolidKind::hemisphere, SolidKind::pyramid, SolidKind::sphere};

Grid cube_grid(std::int64_t n, Vec3 spacing = {1, 1, 1}) {
  Grid g;
  g.dims = {n, n, n};
  g.spacing = spacing;
  return g;
}

// Deterministic uniform numbers for the tests (independent of the library's generator).
struct TestRng {
  std::uint64_t s;
  double next() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return double(s >> 11) * 0x1.0p-53;
  }
  double in(double a, double b) { return a + (b - a) * next(); }
};

Mat3 rotation(Vec3 axis, double angle) {
  axis = normalized(axis);
  double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  Mat3 r;
  r.m = {t * axis.x * axis.x + c,          t * axis.x * axis.y - s * axis.z, t * axis.x * axis.z + s * axis.y,
         t * axis.x * axis.y + s * axis.z, t * axis.y * axis.y + c,          t * axis.y * axis.z - s * axis.x,
         t * axis.x * axis.z - s * axis.y, t * axis.y * axis.z + s * axis.x, t * axis.z * axis.z + c};
  return r;
}

// Independent inside predicates in the local frame (the definitions of phantom_solids.hpp).
bool inside_local(const Solid& s, Vec3 q) {
  const double r = s.size.x / 2, H = s.size.z, h = H / 2;
  const double rho = std::hypot(q.x, q.y);
  switch (s.kind) {
    case SolidKind::box: return std::fabs(q.x) <= s.size.x / 2 && std::fabs(q.y) <= s.size.y / 2 && std::fabs(q.z) <= h;
    case SolidKind::cylinder: return rho <= r && std::fabs(q.z) <= h;
    case SolidKind::cone: return q.z >= -h && q.z <= h && rho <= r * (h - q.z) / H;
    case SolidKind::hemisphere: return q.z >= -r / 2 && norm(q - Vec3{0, 0, -r / 2}) <= r;
    case SolidKind::pyramid: {
      double half = (s.size.x / 2) * (h - q.z) / H;
      return q.z >= -h && q.z <= h && std::fabs(q.x) <= half && std::fabs(q.y) <= half;
    }
    case SolidKind::sphere: return norm(q) <= r;
  }
  return false;
}

// Dense samples of the solid's surface (local frame) with spacing <= delta along both
// surface directions: every surface point lies within delta of a sample.
std::vector<Vec3> surface_samples(const Solid& s, double delta) {
  std::vector<Vec3> out;
  const double r = s.size.x / 2, H = s.size.z, h = H / 2;
  auto steps = [&](double len) { return std::max(1, int(std::ceil(len / delta))); };
  auto disk = [&](double radius, double z) {  // rings of a disk
    int nr = steps(radius);
    for (int a = 0; a <= nr; ++a) {
      double rr = radius * a / nr;
      int nt = std::max(1, steps(2 * kPi * rr));
      for (int b = 0; b < nt; ++b) out.push_back({rr * std::cos(2 * kPi * b / nt), rr * std::sin(2 * kPi * b / nt), z});
    }
  };
  auto quad = [&](Vec3 o, Vec3 u, Vec3 v) {  // parallelogram o + a u + b v
    int nu = steps(norm(u)), nv = steps(norm(v));
    for (int a = 0; a <= nu; ++a)
      for (int b = 0; b <= nv; ++b) out.push_back(o + (double(a) / nu) * u + (double(b) / nv) * v);
  };
  auto tri = [&](Vec3 a, Vec3 b, Vec3 c) {
    int m = steps(std::max(norm(b - a), std::max(norm(c - a), norm(c - b))));
    for (int i = 0; i <= m; ++i)
      for (int j = 0; i + j <= m; ++j) out.push_back(a + (double(i) / m) * (b - a) + (double(j) / m) * (c - a));
  };
  switch (s.kind) {
    case SolidKind::box: {
      Vec3 e = s.size / 2;
      for (int sg = -1; sg <= 1; sg += 2) {
        quad({sg * e.x, -e.y, -e.z}, {0, 2 * e.y, 0}, {0, 0, 2 * e.z});
        quad({-e.x, sg * e.y, -e.z}, {2 * e.x, 0, 0}, {0, 0, 2 * e.z});
        quad({-e.x, -e.y, sg * e.z}, {2 * e.x, 0, 0}, {0, 2 * e.y, 0});
      }
      break;
    }
    case SolidKind::cylinder: {
      disk(r, -h);
      disk(r, h);
      int nt = steps(2 * kPi * r), nz = steps(H);
      for (int b = 0; b < nt; ++b)
        for (int a = 0; a <= nz; ++a) out.push_back({r * std::cos(2 * kPi * b / nt), r * std::sin(2 * kPi * b / nt), -h + H * a / nz});
      break;
    }
    case SolidKind::cone: {
      disk(r, -h);
      int ns = steps(std::hypot(r, H));
      for (int a = 0; a <= ns; ++a) {
        double t = double(a) / ns, rr = r * (1 - t), z = -h + H * t;
        int nt = std::max(1, steps(2 * kPi * rr));
        for (int b = 0; b < nt; ++b) out.push_back({rr * std::cos(2 * kPi * b / nt), rr * std::sin(2 * kPi * b / nt), z});
      }
      break;
    }
    case SolidKind::hemisphere:
    case SolidKind::sphere: {
      const bool hemi = s.kind == SolidKind::hemisphere;
      const double zc = hemi ? -r / 2 : 0, phi_max = hemi ? kPi / 2 : kPi;
      if (hemi) disk(r, zc);
      int np = steps(r * phi_max);
      for (int a = 0; a <= np; ++a) {
        double phi = phi_max * a / np, rr = r * std::sin(phi);
        int nt = std::max(1, steps(2 * kPi * rr));
        for (int b = 0; b < nt; ++b)
          out.push_back({rr * std::cos(2 * kPi * b / nt), rr * std::sin(2 * kPi * b / nt), zc + r * std::cos(phi)});
      }
      break;
    }
    case SolidKind::pyramid: {
      const double ha = s.size.x / 2;
      quad({-ha, -ha, -h}, {2 * ha, 0, 0}, {0, 2 * ha, 0});
      Vec3 apex{0, 0, h}, c[4] = {{ha, ha, -h}, {-ha, ha, -h}, {-ha, -ha, -h}, {ha, -ha, -h}};
      for (int f = 0; f < 4; ++f) tri(c[f], c[(f + 1) % 4], apex);
      break;
    }
  }
  return out;
}

Solid test_solid(SolidKind kind) {
  Grid g = cube_grid(64);
  Solid s = default_solid(kind, g);
  s.center = s.center + Vec3{0.31, -0.17, 0.23};  // off the voxel lattice
  return s;
}

double volume_of(const Volume<float>& v) {
  double sum = 0;
  for (float x : v.data) sum += x;
  return sum * v.spacing.x * v.spacing.y * v.spacing.z;
}

}  // namespace

// ---- solids: signed distance ------------------------------------------------------------------

TEST_CASE("solid sdf: sign at the centre, just inside and far outside every solid") {
  for (SolidKind kind : kAll) {
    CAPTURE(solid_name(kind));
    Solid s = test_solid(kind);
    // The bounding-box centre is inside all six (hemisphere: centre of its box, above the base).
    CHECK(signed_distance(s, s.center) < 0);
    CHECK(signed_distance(s, s.center + Vec3{0, 0, 0.49 * s.size.z}) < 0);  // just below the top (apex/dome/cap)
    CHECK(signed_distance(s, s.center + Vec3{0, 0, -0.49 * s.size.z}) < 0);  // just above the bottom
    CHECK(signed_distance(s, s.center + Vec3{0, 0, 0.51 * s.size.z}) > 0);
    CHECK(signed_distance(s, s.center + Vec3{0, 0, -0.51 * s.size.z}) > 0);
    CHECK(signed_distance(s, s.center + Vec3{s.size.x, 0, 0}) > 0);
    CHECK(signed_distance(s, s.center + Vec3{0.7 * s.size.x, 0.7 * s.size.y, 0}) > 0);
  }
}

TEST_CASE("solid sdf: exact distances at known points, including edges, rims and apexes") {
  const double t = 1.7;
  {  // box 20 x 10 x 6: faces, edge, corner, interior
    Solid s{SolidKind::box, {0, 0, 0}, Mat3::identity(), {20, 10, 6}};
    CHECK(signed_distance(s, {10 + t, 0, 0}) == doctest::Approx(t));
    CHECK(signed_distance(s, {0, 0, 1}) == doctest::Approx(-2));  // nearest face z = 3
    CHECK(signed_distance(s, {10 + 3, 5 + 4, 0}) == doctest::Approx(5));
    CHECK(signed_distance(s, {10 + 1, 5 + 2, 3 + 2}) == doctest::Approx(3));
    CHECK(signed_distance(s, {9, 0, 0}) == doctest::Approx(-1));
  }
  {  // cylinder r = 5, H = 10
    Solid s{SolidKind::cylinder, {0, 0, 0}, Mat3::identity(), {10, 10, 10}};
    CHECK(signed_distance(s, {0, 8, 0}) == doctest::Approx(3));
    CHECK(signed_distance(s, {3, 4, 5 + t}) == doctest::Approx(t));      // above the cap, inside the rim
    CHECK(signed_distance(s, {0, 5 + 3, 5 + 4}) == doctest::Approx(5));  // beyond the rim edge
    CHECK(signed_distance(s, {0, 4, 0}) == doctest::Approx(-1));
    CHECK(signed_distance(s, {0, 0, 4.5}) == doctest::Approx(-0.5));
  }
  {  // cone r = 3, H = 8 (h = 4): slant from (3,-4) to (0,4), outward normal (8,3)/sqrt(73)
    Solid s{SolidKind::cone, {0, 0, 0}, Mat3::identity(), {6, 6, 8}};
    const double L = std::sqrt(73.0);
    const Vec3 nrm{8 / L, 0, 3 / L};
    Vec3 mid{1.5, 0, 0};                                             // mid-point of the slant
    CHECK(signed_distance(s, mid + t * nrm) == doctest::Approx(t));  // outside the slant face
    CHECK(signed_distance(s, mid - 0.3 * nrm) == doctest::Approx(-0.3));
    CHECK(signed_distance(s, {0, 0, 4 + t}) == doctest::Approx(t));  // above the apex
    // Beyond the apex inside its normal cone (between the axis and the slant normal).
    Vec3 dir = normalized(Vec3{0, 0, 1} + nrm);
    CHECK(signed_distance(s, Vec3{0, 0, 4} + t * dir) == doctest::Approx(t));
    CHECK(signed_distance(s, {0, 0, -4 - t}) == doctest::Approx(t));        // below the base
    CHECK(signed_distance(s, {0, 3 + 1, -4 - 1}) == doctest::Approx(std::sqrt(2.0)));  // beyond the rim
    CHECK(signed_distance(s, {0.2, 0.1, -3.5}) == doctest::Approx(-0.5));  // nearest: base
  }
  {  // hemisphere R = 6: base at z = -3, dome centre (0,0,-3)
    Solid s{SolidKind::hemisphere, {0, 0, 0}, Mat3::identity(), {12, 12, 6}};
    CHECK(signed_distance(s, {0, 0, 3 + t}) == doctest::Approx(t));
    CHECK(signed_distance(s, {0, 0, -3 - t}) == doctest::Approx(t));
    CHECK(signed_distance(s, {6 + 3, 0, -3 - 4}) == doctest::Approx(5));  // beyond the rim circle
    CHECK(signed_distance(s, {0, 0, -2}) == doctest::Approx(-1));        // nearest: base
    CHECK(signed_distance(s, {0, 4, -3 + 0.01 + 1.5}) < 0);
    CHECK(signed_distance(s, {3, 4, -3 + 0.5}) == doctest::Approx(-0.5));  // |(3,4,0.5)|: base nearer
    CHECK(signed_distance(s, {0, 0, -3 + 5.5}) == doctest::Approx(-0.5));  // dome nearer
  }
  {  // pyramid a = 6, H = 8: slant face +x through (3, +-3, -4), (0,0,4), normal (8,0,3)/sqrt(73)
    Solid s{SolidKind::pyramid, {0, 0, 0}, Mat3::identity(), {6, 6, 8}};
    const double L = std::sqrt(73.0);
    const Vec3 nrm{8 / L, 0, 3 / L};
    Vec3 mid{1.5, 0, 0};
    CHECK(signed_distance(s, mid + t * nrm) == doctest::Approx(t));
    CHECK(signed_distance(s, mid - 0.4 * nrm) == doctest::Approx(-0.4));
    CHECK(signed_distance(s, {0, 0, 4 + t}) == doctest::Approx(t));  // above the apex
    CHECK(signed_distance(s, {0.5, -0.5, -4 - t}) == doctest::Approx(t));
    CHECK(signed_distance(s, {3 + 1, 3 + 2, -4 - 2}) == doctest::Approx(3));  // beyond a base corner
    // Beyond the lateral edge from (3,3,-4) to the apex: the edge's outward bisector.
    Vec3 e0{3, 3, -4}, e1{0, 0, 4};
    Vec3 em = 0.5 * (e0 + e1);
    Vec3 n2{0, 8 / L, 3 / L};
    Vec3 bis = normalized(nrm + n2);
    CHECK(signed_distance(s, em + t * bis) == doctest::Approx(t));
    CHECK(signed_distance(s, {0, 0, -3.9}) == doctest::Approx(-0.1));
  }
  {  // sphere R = 4 in a rotated, shifted frame
    Solid s{SolidKind::sphere, {1, 2, 3}, rotation({1, 2, 3}, 0.7), {8, 8, 8}};
    CHECK(signed_distance(s, {1, 2, 3 + 4 + t}) == doctest::Approx(t));
    CHECK(signed_distance(s, {1, 2, 3}) == doctest::Approx(-4));
  }
  {  // rotated frame: a box turned 90 degrees about z swaps its x and y extents
    Solid s{SolidKind::box, {0, 0, 0}, rotation({0, 0, 1}, kPi / 2), {20, 10, 6}};
    CHECK(signed_distance(s, {0, 10 + t, 0}) == doctest::Approx(t).epsilon(1e-9));
    CHECK(signed_distance(s, {5 + t, 0, 0}) == doctest::Approx(t).epsilon(1e-9));
  }
}

TEST_CASE("solid sdf: equals the brute-force distance to a dense surface sampling (slow twin)") {
  for (SolidKind kind : kAll) {
    CAPTURE(solid_name(kind));
    Solid s{kind, {0, 0, 0}, Mat3::identity(), {}};
    switch (kind) {
      case SolidKind::box: s.size = {30, 20, 14}; break;
      case SolidKind::hemisphere: s.size = {24, 24, 12}; break;
      case SolidKind::sphere: s.size = {24, 24, 24}; break;
      default: s.size = {24, 24, 30}; break;
    }
    const double delta = 0.25;
    std::vector<Vec3> samples = surface_samples(s, delta);
    TestRng rng{std::uint64_t(kind) * 7919 + 11};
    for (int it = 0; it < 120; ++it) {
      Vec3 q{rng.in(-0.8, 0.8) * s.size.x, rng.in(-0.8, 0.8) * s.size.y, rng.in(-0.8, 0.8) * s.size.z};
      double best = 1e300;
      for (const Vec3& p : samples) best = std::min(best, norm2(p - q));
      best = std::sqrt(best);
      double d = signed_distance_local(s, q);
      CAPTURE(q.x);
      CAPTURE(q.y);
      CAPTURE(q.z);
      CHECK((d < 0) == inside_local(s, q));
      // |d| is the distance to the surface: never more than to any surface sample, and at most
      // delta less than to the nearest one.
      CHECK(std::fabs(d) <= best + 1e-9);
      CHECK(std::fabs(d) >= best - delta);
    }
  }
}

TEST_CASE("solid sdf: |grad d| = 1 by central differences at random points") {
  for (SolidKind kind : kAll) {
    CAPTURE(solid_name(kind));
    Solid s = test_solid(kind);
    s.frame = rotation({0.3, -1, 0.5}, 0.4);
    TestRng rng{std::uint64_t(kind) + 101};
    const double eps = 1e-5;
    int tested = 0;
    for (int it = 0; it < 2000; ++it) {
      Vec3 p = s.center + Vec3{rng.in(-0.8, 0.8) * s.size.x, rng.in(-0.8, 0.8) * s.size.y, rng.in(-0.8, 0.8) * s.size.z};
      double d = signed_distance(s, p);
      if (std::fabs(d) < 1e-3) continue;
      Vec3 g{signed_distance(s, p + Vec3{eps, 0, 0}) - signed_distance(s, p - Vec3{eps, 0, 0}),
             signed_distance(s, p + Vec3{0, eps, 0}) - signed_distance(s, p - Vec3{0, eps, 0}),
             signed_distance(s, p + Vec3{0, 0, eps}) - signed_distance(s, p - Vec3{0, 0, eps})};
      double gn = norm(g) / (2 * eps);
      // Inside, points within eps of the medial axis (a set of measure zero) see a kink; count them.
      if (d < 0 && gn < 1 - 1e-4) continue;
      ++tested;
      CHECK(gn == doctest::Approx(1.0).epsilon(1e-4));
    }
    CHECK(tested > 1900);
  }
}

// ---- solids: rasterisation --------------------------------------------------------------------

TEST_CASE("solid raster: partial-volume sum equals the analytic volume within 0.5% at 64^3") {
  Grid g = cube_grid(64);
  for (SolidKind kind : kAll) {
    CAPTURE(solid_name(kind));
    Solid s = test_solid(kind);
    Volume<float> f = rasterize_solid_fraction(s, g, 4);
    CHECK(volume_of(f) == doctest::Approx(solid_volume(s)).epsilon(0.005));
    // Rotated frame too (faces oblique to the grid).
    s.frame = rotation({1, 0.4, -0.3}, 0.5);
    f = rasterize_solid_fraction(s, g, 4);
    CHECK(volume_of(f) == doctest::Approx(solid_volume(s)).epsilon(0.005));
    float lo = *std::min_element(f.data.begin(), f.data.end()), hi = *std::max_element(f.data.begin(), f.data.end());
    CHECK(lo == 0.0f);
    CHECK(hi == 1.0f);
  }
}

TEST_CASE("solid raster: invalid solids and grids are refused") {
  Grid g = cube_grid(8);
  Solid s{SolidKind::cone, {0, 0, 0}, Mat3::identity(), {4, 5, 4}};  // not round
  CHECK_THROWS_AS(rasterize_solid_fraction(s, g), Error);
  s.size = {4, 4, -1};
  CHECK_THROWS_AS(rasterize_solid_fraction(s, g), Error);
  s.size = {4, 4, 4};
  s.frame.m[0] = 2;  // not orthonormal
  CHECK_THROWS_AS(rasterize_solid_fraction(s, g), Error);
  s.frame = Mat3::identity();
  CHECK_NOTHROW(rasterize_solid_fraction(s, g));
  CHECK_THROWS_AS(rasterize_solid_fraction(s, g, 0), Error);
  Grid bad = g;
  bad.spacing.y = 0;
  CHECK_THROWS_AS(rasterize_solid_fraction(s, bad), Error);
  SolidKind k;
  CHECK(parse_solid_name("hemisphere", k));
  CHECK(k == SolidKind::hemisphere);
  CHECK_FALSE(parse_solid_name("torus", k));
}

TEST_CASE("solid raster: anisotropic spacing gives the same physical volume") {
  for (SolidKind kind : {SolidKind::cone, SolidKind::pyramid, SolidKind::hemisphere}) {
    CAPTURE(solid_name(kind));
    Grid iso = cube_grid(64);
    Grid an;
    an.dims = {96, 96, 26};
    an.spacing = {2.0 / 3.0, 2.0 / 3.0, 64.0 / 26};
    an.origin = iso.origin;
    Solid s = default_solid(kind, iso);
    Volume<float> a = rasterize_solid_fraction(s, iso, 4), b = rasterize_solid_fraction(s, an, 4);
    CHECK(volume_of(b) == doctest::Approx(volume_of(a)).epsilon(0.005));
    CHECK(volume_of(b) == doctest::Approx(solid_volume(s)).epsilon(0.005));
    // The default solid of the anisotropic grid is placed by its physical extent.
    Solid s2 = default_solid(kind, an);
    CHECK(s2.size.z == doctest::Approx(s.size.z));
  }
}

TEST_CASE("solid raster: noise is deterministic by seed and identical with 1 and 2 threads") {
  Grid g = cube_grid(40);
  Solid s = default_solid(SolidKind::cone, g);
  RasterOptions opt;
  opt.noise_sigma = 0.1;
  opt.seed = 42;
  omp_set_num_threads(1);
  Volume<float> a = rasterize_solid(s, g, opt);
  omp_set_num_threads(2);
  Volume<float> b = rasterize_solid(s, g, opt);
  CHECK(a.data == b.data);
  opt.seed = 43;
  Volume<float> c = rasterize_solid(s, g, opt);
  CHECK(a.data != c.data);
  // Noise statistics where the fraction is 0: mean ~ 0, sd ~ 0.1.
  Volume<float> f = rasterize_solid_fraction(s, g, 4);
  double sum = 0, sum2 = 0;
  std::size_t cnt = 0;
  for (std::size_t n = 0; n < a.data.size(); ++n)
    if (f.data[n] == 0.0f) {
      sum += a.data[n];
      sum2 += double(a.data[n]) * a.data[n];
      ++cnt;
    }
  double mean = sum / cnt, sd = std::sqrt(sum2 / cnt - mean * mean);
  CHECK(std::fabs(mean) < 0.003);
  CHECK(sd == doctest::Approx(0.1).epsilon(0.02));
}

TEST_CASE("gaussian_deviate: moments of a standard normal") {
  double s1 = 0, s2 = 0, s4 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    double z = gaussian_deviate(7, std::uint64_t(i));
    s1 += z;
    s2 += z * z;
    s4 += z * z * z * z;
  }
  CHECK(std::fabs(s1 / n) < 0.01);
  CHECK(s2 / n == doctest::Approx(1.0).epsilon(0.01));
  CHECK(s4 / n == doctest::Approx(3.0).epsilon(0.03));
  CHECK(gaussian_deviate(7, 5) == gaussian_deviate(7, 5));
  CHECK(gaussian_deviate(7, 5) != gaussian_deviate(8, 5));
}

// ---- mesh voxeliser ---------------------------------------------------------------------------

namespace {

TriMesh cube_mesh(Vec3 c, double half, const Mat3& rot) {
  TriMesh m;
  for (int v = 0; v < 8; ++v) {
    Vec3 q{(v & 1) ? half : -half, (v & 2) ? half : -half, (v & 4) ? half : -half};
    m.points.push_back(c + rot * q);
  }
  // Counter-clockwise seen from outside.
  const std::uint32_t f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                  {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (auto& t : f) m.tri.insert(m.tri.end(), {t[0], t[1], t[2]});
  return m;
}

TriMesh octahedron_mesh(Vec3 c, double a, const Mat3& rot) {
  TriMesh m;
  const Vec3 v[6] = {{a, 0, 0}, {-a, 0, 0}, {0, a, 0}, {0, -a, 0}, {0, 0, a}, {0, 0, -a}};
  for (const Vec3& p : v) m.points.push_back(c + rot * p);
  const std::uint32_t f[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (auto& t : f) m.tri.insert(m.tri.end(), {t[0], t[1], t[2]});
  return m;
}

double signed_volume(const TriMesh& m) {
  double v = 0;
  for (std::size_t f = 0; f < m.num_faces(); ++f)
    v += dot(m.points[m.tri[3 * f]], cross(m.points[m.tri[3 * f + 1]], m.points[m.tri[3 * f + 2]])) / 6;
  return v;
}

// Octahedron = two square pyramids base to base; with a the vertex distance, each pyramid has
// base side a sqrt(2) (its base square turned 45 degrees) and height a.
std::vector<Solid> octahedron_as_pyramids(Vec3 c, double a, const Mat3& rot) {
  Solid up{SolidKind::pyramid, {}, rot * rotation({0, 0, 1}, kPi / 4), {a * std::sqrt(2.0), a * std::sqrt(2.0), a}};
  up.center = c + rot * Vec3{0, 0, a / 2};
  Solid down = up;
  down.frame = up.frame * rotation({1, 0, 0}, kPi);
  down.center = c + rot * Vec3{0, 0, -a / 2};
  return {up, down};
}

}  // namespace

TEST_CASE("voxelize: test meshes are closed and outward oriented") {
  TriMesh c = cube_mesh({0, 0, 0}, 1, Mat3::identity()), o = octahedron_mesh({0, 0, 0}, 1, Mat3::identity());
  CHECK(count_open_edges(c) == 0);
  CHECK(count_open_edges(o) == 0);
  CHECK(signed_volume(c) == doctest::Approx(8.0));
  CHECK(signed_volume(o) == doctest::Approx(4.0 / 3.0));
  TriMesh open = c;
  open.tri.resize(open.tri.size() - 3);
  CHECK(count_open_edges(open) == 3);
  CHECK_THROWS_AS(voxelize_mesh_fraction(open, cube_grid(8)), Error);
}

TEST_CASE("voxelize: rotated cube and octahedron match volume and the analytic rasteriser") {
  Grid g = cube_grid(64);
  const Vec3 c{31.7, 32.2, 31.9};
  const Mat3 rot = rotation({1, 2, 0.5}, 0.6);
  {
    const double half = 14.3;
    TriMesh m = cube_mesh(c, half, rot);
    Volume<float> vm = voxelize_mesh_fraction(m, g, 4);
    Solid box{SolidKind::box, c, rot, {2 * half, 2 * half, 2 * half}};
    Volume<float> va = rasterize_solid_fraction(box, g, 4);
    CHECK(volume_of(vm) == doctest::Approx(solid_volume(box)).epsilon(0.005));
    double max_diff = 0, sum_diff = 0;
    std::size_t boundary = 0, mask_diff = 0;
    for (std::size_t n = 0; n < vm.data.size(); ++n) {
      double dd = std::fabs(double(vm.data[n]) - va.data[n]);
      max_diff = std::max(max_diff, dd);
      if (va.data[n] > 0 && va.data[n] < 1) {
        ++boundary;
        sum_diff += dd;
      }
      mask_diff += (vm.data[n] >= 0.5f) != (va.data[n] >= 0.5f);
    }
    CAPTURE(max_diff);
    CAPTURE(sum_diff / boundary);
    CHECK(max_diff < 0.2);                // within supersampling error (n = 4)
    CHECK(sum_diff / boundary < 0.02);
    CHECK(mask_diff < boundary / 50);
  }
  {
    const double a = 20.2;
    TriMesh m = octahedron_mesh(c, a, rot);
    Volume<float> vm = voxelize_mesh_fraction(m, g, 4);
    std::vector<Solid> halves = octahedron_as_pyramids(c, a, rot);
    Volume<float> va = rasterize_solid_fraction(halves[0], g, 4), vb = rasterize_solid_fraction(halves[1], g, 4);
    CHECK(solid_volume(halves[0]) + solid_volume(halves[1]) == doctest::Approx(signed_volume(m)));
    CHECK(volume_of(vm) == doctest::Approx(signed_volume(m)).epsilon(0.005));
    double max_diff = 0;
    for (std::size_t n = 0; n < vm.data.size(); ++n)
      max_diff = std::max(max_diff, std::fabs(double(vm.data[n]) - (double(va.data[n]) + vb.data[n])));
    CAPTURE(max_diff);
    CHECK(max_diff < 0.25);  // two pyramids meet along the base: their seam adds estimation error
  }
}

TEST_CASE("voxelize: sample lines through mesh edges and vertices are resolved consistently") {
  // Axis-aligned cube and octahedron whose vertices, edges and face diagonals lie exactly on
  // sample lines (y, z in {j - 3/8 + s/4}): every tie is decided by the top-left rule, which
  // counts a line on the boundary as inside on one side and outside on the other.
  Grid g = cube_grid(48);
  const int n = 4;
  {
    const double lo = 10.125, hi = 30.125;  // 80 sample lines across, x extent exact
    TriMesh m;
    Vec3 c{(lo + hi) / 2, (lo + hi) / 2, (lo + hi) / 2};
    m = cube_mesh(c, (hi - lo) / 2, Mat3::identity());
    Volume<float> v = voxelize_mesh_fraction(m, g, n);
    CHECK(volume_of(v) == doctest::Approx(20.0 * 20.0 * 20.0).epsilon(1e-6));
    for (std::int64_t k = 0; k < 48; ++k)
      for (std::int64_t j = 0; j < 48; ++j)
        for (std::int64_t i = 0; i < 48; ++i) {
          float x = v(i, j, k);
          bool far_out = i < 9 || i > 31 || j < 9 || j > 31 || k < 9 || k > 31;
          bool deep_in = i > 10 && i < 30 && j > 10 && j < 30 && k > 10 && k < 30;
          if (far_out) REQUIRE(x == 0.0f);
          if (deep_in) REQUIRE(x == doctest::Approx(1.0f).epsilon(1e-6));
        }
  }
  {
    const Vec3 c{24.125, 24.125, 24.125};  // centre and all six vertices on sample lines
    const double a = 12.5;
    TriMesh m = octahedron_mesh(c, a, Mat3::identity());
    Volume<float> v = voxelize_mesh_fraction(m, g, n);
    CHECK(volume_of(v) == doctest::Approx(signed_volume(m)).epsilon(0.005));
    std::vector<Solid> halves = octahedron_as_pyramids(c, a, Mat3::identity());
    for (std::int64_t k = 0; k < 48; ++k)
      for (std::int64_t j = 0; j < 48; ++j)
        for (std::int64_t i = 0; i < 48; ++i) {
          Vec3 p{double(i), double(j), double(k)};
          double d = std::min(signed_distance(halves[0], p), signed_distance(halves[1], p));
          if (d > 0.9) REQUIRE(v(i, j, k) == 0.0f);
          if (d < -0.9) REQUIRE(v(i, j, k) == doctest::Approx(1.0f).epsilon(1e-6));
        }
  }
}

TEST_CASE("voxelize: identical with 1 and 2 threads; anisotropic grid keeps the volume") {
  const Mat3 rot = rotation({0.2, 1, 0.7}, 1.1);
  TriMesh m = octahedron_mesh({20.3, 19.6, 20.1}, 15.0, rot);
  Grid g = cube_grid(40);
  omp_set_num_threads(1);
  Volume<float> a = voxelize_mesh_fraction(m, g, 4);
  omp_set_num_threads(2);
  Volume<float> b = voxelize_mesh_fraction(m, g, 4);
  CHECK(a.data == b.data);
  Grid an;
  an.dims = {80, 80, 16};
  an.spacing = {0.5, 0.5, 2.5};
  an.origin = {-0.25, -0.25, 0.75};
  Volume<float> c = voxelize_mesh_fraction(m, an, 4);
  CHECK(volume_of(c) == doctest::Approx(signed_volume(m)).epsilon(0.005));
  CHECK(volume_of(a) == doctest::Approx(signed_volume(m)).epsilon(0.005));
}

TEST_CASE("solid raster: blur keeps the total intensity and smooths the edge") {
  Grid g = cube_grid(48);
  Solid s = default_solid(SolidKind::sphere, g);
  RasterOptions opt;
  Volume<float> sharp = rasterize_solid(s, g, opt);
  opt.blur_sigma_mm = 1.5;
  Volume<float> soft = rasterize_solid(s, g, opt);
  CHECK(volume_of(soft) == doctest::Approx(volume_of(sharp)).epsilon(1e-4));
  // Along the x row through the centre the largest step between neighbours drops.
  auto max_step = [](const Volume<float>& v) {
    double m = 0;
    for (std::int64_t i = 1; i < v.nx(); ++i) m = std::max(m, std::fabs(double(v(i, 24, 24)) - v(i - 1, 24, 24)));
    return m;
  };
  CHECK(max_step(soft) < 0.5 * max_step(sharp));
}

// ---- CT head phantom --------------------------------------------------------------------------

namespace {

HeadPhantomParams clean_head(std::int64_t n) {
  HeadPhantomParams p;
  p.dims = {n, n, n};
  p.blur_sigma_mm = 0;
  p.noise_sigma_hu = 0;
  return p;
}

// Mean HU per label over "interior" voxels (all 6 neighbours carry the same label).
void interior_means(const HeadPhantom& h, double* mean, std::size_t* cnt) {
  double sum[kHeadLabelCount] = {0};
  for (int l = 0; l < kHeadLabelCount; ++l) cnt[l] = 0;
  const auto& L = h.labels;
  for (std::int64_t k = 1; k + 1 < L.nz(); ++k)
    for (std::int64_t j = 1; j + 1 < L.ny(); ++j)
      for (std::int64_t i = 1; i + 1 < L.nx(); ++i) {
        std::uint8_t l = L(i, j, k);
        if (L(i - 1, j, k) != l || L(i + 1, j, k) != l || L(i, j - 1, k) != l || L(i, j + 1, k) != l ||
            L(i, j, k - 1) != l || L(i, j, k + 1) != l)
          continue;
        sum[l] += h.hu(i, j, k);
        ++cnt[l];
      }
  for (int l = 0; l < kHeadLabelCount; ++l) mean[l] = cnt[l] ? sum[l] / double(cnt[l]) : 0;
}

}  // namespace

TEST_CASE("head phantom: every label present, interior mean HU within the documented ranges") {
  HeadPhantom h = make_head_phantom(clean_head(128));
  std::size_t total[kHeadLabelCount] = {0};
  for (std::uint8_t l : h.labels.data) {
    REQUIRE(l < kHeadLabelCount);
    ++total[l];
  }
  double mean[kHeadLabelCount];
  std::size_t cnt[kHeadLabelCount];
  interior_means(h, mean, cnt);
  for (int l = 0; l < kHeadLabelCount; ++l) {
    CAPTURE(head_label_name(HeadLabel(l)));
    CAPTURE(total[l]);
    CAPTURE(cnt[l]);
    CHECK(total[l] > 50);
    REQUIRE(cnt[l] > 5);
    auto range = head_label_hu_range(HeadLabel(l));
    CHECK(mean[l] >= range[0] - 1e-3);
    CHECK(mean[l] <= range[1] + 1e-3);
  }
  // The head is surrounded by air: the grid faces are all air.
  for (std::int64_t j = 0; j < 128; ++j)
    for (std::int64_t i = 0; i < 128; ++i) {
      CHECK(h.labels(i, j, 0) == 0);
      CHECK(h.labels(i, j, 127) == 0);
      CHECK(h.labels(0, i, j) == 0);
      CHECK(h.labels(i, 0, j) == 0);
    }
}

TEST_CASE("head phantom: with centre sampling every voxel carries exactly its tissue's HU") {
  HeadPhantomParams p = clean_head(64);
  p.supersample = 1;
  HeadPhantom h = make_head_phantom(p);
  for (std::size_t n = 0; n < h.hu.data.size(); ++n) {
    HeadLabel l = HeadLabel(h.labels.data[n]);
    double v = h.hu.data[n];
    switch (l) {
      case HeadLabel::air: REQUIRE(v == p.hu_air); break;
      case HeadLabel::soft: REQUIRE(v == p.hu_soft); break;
      case HeadLabel::fat: REQUIRE(v == p.hu_fat); break;
      case HeadLabel::cortical: REQUIRE((v == p.hu_outer_table || v == p.hu_inner_table || v == p.hu_sinus_wall)); break;
      case HeadLabel::diploe: REQUIRE(std::fabs(v - p.hu_diploe) <= p.hu_diploe_variation + 1e-3); break;
      case HeadLabel::csf: REQUIRE(v == float(p.hu_csf)); break;
      case HeadLabel::grey: REQUIRE(v == p.hu_grey); break;
      case HeadLabel::white: REQUIRE(v == p.hu_white); break;
      case HeadLabel::sinus: REQUIRE(v == p.hu_sinus); break;
    }
  }
}

TEST_CASE("head phantom: the fast partial-volume path matches the exhaustive reference") {
  HeadPhantomParams p = clean_head(72);
  HeadPhantom fast = make_head_phantom(p);
  p.exhaustive = true;
  HeadPhantom ref = make_head_phantom(p);
  std::size_t label_diff = 0, mixed = 0;
  double max_diff = 0, sum_diff = 0;
  for (std::size_t n = 0; n < ref.hu.data.size(); ++n) {
    label_diff += fast.labels.data[n] != ref.labels.data[n];
    double d = std::fabs(double(fast.hu.data[n]) - ref.hu.data[n]);
    max_diff = std::max(max_diff, d);
    sum_diff += d;
    mixed += d > 0;
  }
  CAPTURE(label_diff);
  CAPTURE(max_diff);
  CAPTURE(mixed);
  // Both are point samplings of nearly the same surfaces: where a surface runs almost through
  // a plane of sub-cell centres, a first-order error of a few micrometres flips a few of them,
  // each worth (1650 - 40) / 64 = 25 HU against bone. A voxel taken as uniform in error, or a
  // discontinuous interface function (a bug this test caught), shows as whole-voxel errors of
  // ~1000 HU and a much larger mean.
  CHECK(max_diff < 150);
  CHECK(sum_diff / double(ref.hu.data.size()) < 0.6);
  CHECK(label_diff <= ref.hu.data.size() / 1000);
}

TEST_CASE("head phantom: minimum skull thickness is 1.5 voxels (between 1.2 and 2), model and image agree") {
  HeadPhantomParams p = clean_head(112);
  const Grid g = head_phantom_grid(p);
  const double sx = g.spacing.x;
  // Model: the minimum over many directions is at the temporal squamae w = (+-1, 0, 0).
  TestRng rng{5};
  double tmin = 1e300;
  for (int it = 0; it < 20000; ++it) {
    Vec3 w{rng.in(-1, 1), rng.in(-1, 1), rng.in(-1, 1)};
    if (norm(w) < 0.1 || norm(w) > 1) continue;
    tmin = std::min(tmin, head_skull_thickness_mm(p, w));
  }
  const double t_lat = head_skull_thickness_mm(p, {1, 0, 0});
  CHECK(t_lat == doctest::Approx(1.5 * sx).epsilon(1e-9));
  CHECK(tmin >= t_lat - 1e-9);
  CHECK(tmin / sx >= 1.2);
  CHECK(tmin / sx <= 2.0);
  CHECK(head_skull_thickness_mm(p, {0, 0, 1}) > 3 * sx);  // the vault is much thicker
  // Image: along the x row through the head centre, the bone content (partial volume, HU
  // relative to the neighbouring soft tissue / CSF) adds up to the model thickness.
  HeadPhantom h = make_head_phantom(p);
  const std::int64_t jc = g.ny() / 2, kc = g.nz() / 2;  // centre at (n-1)/2: half a voxel off
  const double base = 0.5 * (p.hu_soft + p.hu_csf), bone = 0.5 * (p.hu_outer_table + p.hu_inner_table);
  for (int side = -1; side <= 1; side += 2) {
    CAPTURE(side);
    double sum = 0;
    int bone_voxels = 0;
    for (std::int64_t step = 0; step < g.nx() / 2; ++step) {
      std::int64_t i = side > 0 ? g.nx() / 2 + step : g.nx() / 2 - 1 - step;
      double v = h.hu(i, jc, kc);
      if (v > 300) sum += (v - base) / (bone - base);  // voxels holding bone
      std::uint8_t l = h.labels(i, jc, kc);
      bone_voxels += l == std::uint8_t(HeadLabel::cortical) || l == std::uint8_t(HeadLabel::diploe);
    }
    CAPTURE(sum);
    CHECK(sum == doctest::Approx(1.5).epsilon(0.12));
    CHECK(bone_voxels >= 1);
    CHECK(bone_voxels <= 2);
  }
}

TEST_CASE("head phantom: noise sigma measured in a flat region matches the request within 10%") {
  for (double sigma : {10.0, 20.0, 40.0}) {
    CAPTURE(sigma);
    HeadPhantomParams p;
    p.dims = {64, 64, 64};
    p.noise_sigma_hu = sigma;
    p.seed = 77;
    HeadPhantom h = make_head_phantom(p);
    // Air corner block (far from the head, flat at -1000 HU).
    double s1 = 0, s2 = 0;
    int cnt = 0;
    for (std::int64_t k = 0; k < 12; ++k)
      for (std::int64_t j = 0; j < 12; ++j)
        for (std::int64_t i = 0; i < 12; ++i) {
          REQUIRE(h.labels(i, j, k) == 0);
          double v = h.hu(i, j, k);
          s1 += v;
          s2 += v * v;
          ++cnt;
        }
    double mean = s1 / cnt, sd = std::sqrt(s2 / cnt - mean * mean);
    CHECK(sd == doctest::Approx(sigma).epsilon(0.10));
    CHECK(mean == doctest::Approx(-1000).epsilon(3 * sigma / std::sqrt(double(cnt)) / 1000));
  }
}

TEST_CASE("head phantom: deterministic for a seed, identical with 1 and 2 threads") {
  HeadPhantomParams p;
  p.dims = {48, 48, 48};
  p.seed = 9;
  omp_set_num_threads(1);
  HeadPhantom a = make_head_phantom(p);
  omp_set_num_threads(2);
  HeadPhantom b = make_head_phantom(p);
  CHECK(a.hu.data == b.hu.data);
  CHECK(a.labels.data == b.labels.data);
  p.seed = 10;
  HeadPhantom c = make_head_phantom(p);
  CHECK(a.hu.data != c.hu.data);
  CHECK(a.labels.data == c.labels.data);
}

TEST_CASE("head phantom: grid choices (default, spacing only, both, anisotropic)") {
  HeadPhantomParams p;
  Grid g = head_phantom_grid(p);
  CHECK(g.dims == std::array<std::int64_t, 3>{176, 176, 176});
  CHECK(g.spacing.x == doctest::Approx(1.22).epsilon(0.02));
  CHECK(head_phantom_scale(p) == 1.0);
  // Centred on the world origin.
  Vec3 c = g.index_to_world({87.5, 87.5, 87.5});
  CHECK(norm(c) < 1e-9);
  // Spacing only: dims chosen so the adult head fits.
  p.spacing = {1.0, 1.0, 2.5};
  g = head_phantom_grid(p);
  CHECK(head_phantom_scale(p) == 1.0);
  CHECK(g.dims[0] > 150);
  CHECK(g.dims[2] * 2.5 >= 0.9 * g.dims[0] * 1.0 * 0.8);
  // Both given and too small: the head shrinks to fit.
  p.dims = {64, 64, 32};
  CHECK(head_phantom_scale(p) < 1.0);
  // Anisotropic, shrunk head still has every label and its thin skull in voxels of x.
  p.blur_sigma_mm = 0;
  p.noise_sigma_hu = 0;
  HeadPhantom h = make_head_phantom(p);
  std::size_t total[kHeadLabelCount] = {0};
  for (std::uint8_t l : h.labels.data) ++total[l];
  for (int l = 0; l < kHeadLabelCount; ++l) CHECK(total[l] > 0);
  CHECK(head_skull_thickness_mm(p, {-1, 0, 0}) == doctest::Approx(1.5 * p.spacing.x));
  // Invalid parameters.
  HeadPhantomParams bad;
  bad.dims = {64, 0, 64};
  CHECK_THROWS_AS(head_phantom_grid(bad), Error);
  bad = HeadPhantomParams{};
  bad.spacing = {1, -1, 1};
  CHECK_THROWS_AS(head_phantom_grid(bad), Error);
  bad = HeadPhantomParams{};
  bad.min_skull_thickness_vox = 0;
  CHECK_THROWS_AS(make_head_phantom(bad), Error);
}

// ---- vseg phantom (CLI) -----------------------------------------------------------------------

using vseg::testing::run_vseg_split;
using vseg::testing::shell_quote;

TEST_CASE("vseg phantom: solids, mesh and head write the volume and <stem>_labels; bad input exits 2") {
  namespace fs = std::filesystem;
  fs::path dir = vseg::testing::temp_path("vseg_test_phantom");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string d = dir.string() + "/";
  {
    const auto r = run_vseg_split("phantom cone -o " + shell_quote(d + "cone.mha") + " --size 24x28x20 --spacing 1,1,1.5 --noise 0.05 --seed 3 --quiet");
    REQUIRE(r.code == 0);
    AnyVolume v = read_volume(d + "cone.mha");
    AnyVolume l = read_volume(d + "cone_labels.mha");
    REQUIRE(std::holds_alternative<Volume<float>>(v));
    REQUIRE(std::holds_alternative<Volume<std::uint8_t>>(l));
    const auto& vf = std::get<Volume<float>>(v);
    const auto& lm = std::get<Volume<std::uint8_t>>(l);
    CHECK(vf.dims == std::array<std::int64_t, 3>{24, 28, 20});
    CHECK(vf.spacing.z == 1.5);
    // Same as the library call with the same seed.
    Grid g = vf.grid();
    RasterOptions opt;
    opt.noise_sigma = 0.05;
    opt.seed = 3;
    Volume<float> ref = rasterize_solid(default_solid(SolidKind::cone, g), g, opt);
    CHECK(vf.data == ref.data);
    Volume<std::uint8_t> mask = threshold_mask(rasterize_solid_fraction(default_solid(SolidKind::cone, g), g, 4), 0.5f);
    CHECK(lm.data == mask.data);
  }
  {
    TriMesh m = octahedron_mesh({1, 2, 3}, 5.0, rotation({1, 1, 0}, 0.3));
    write_tri_mesh(d + "octa.off", m);
    const auto r = run_vseg_split("phantom " + shell_quote("mesh:" + d + "octa.off") + " -o " + shell_quote(d + "octa.mha") + " --size 40 --quiet");
    REQUIRE(r.code == 0);
    const auto v = std::get<Volume<float>>(read_volume(d + "octa.mha"));
    CHECK(v.dims == std::array<std::int64_t, 3>{40, 40, 40});
    CHECK(volume_of(v) == doctest::Approx(signed_volume(m)).epsilon(0.01));
    CHECK(fs::exists(d + "octa_labels.mha"));
  }
  {
    const auto r = run_vseg_split("phantom head -o " + shell_quote(d + "head.mha") + " --size 40 --noise 10 --quiet");
    REQUIRE(r.code == 0);
    AnyVolume v = read_volume(d + "head.mha");
    REQUIRE(std::holds_alternative<Volume<std::int16_t>>(v));
    const auto l = std::get<Volume<std::uint8_t>>(read_volume(d + "head_labels.mha"));
    std::uint8_t mx = *std::max_element(l.data.begin(), l.data.end());
    CHECK(mx < kHeadLabelCount);
    CHECK(l.dims == std::array<std::int64_t, 3>{40, 40, 40});
  }
  // Bad input: one line naming the problem, exit code 2, no output file.
  for (const std::string& bad : {std::string("phantom torus -o '") + d + "x.mha'",
                                 std::string("phantom sphere -o '") + d + "x.mha' --size 0",
                                 std::string("phantom sphere -o '") + d + "x.mha' --spacing 1,-1,1",
                                 std::string("phantom sphere -o '") + d + "x.mha' --supersample 0",
                                 std::string("phantom sphere -o '") + d + "x.mha' --noise -1",
                                 std::string("phantom 'mesh:") + d + "missing.off' -o '" + d + "x.mha'",
                                 std::string("phantom sphere -o '") + d + "x.unknownext'",
                                 std::string("phantom sphere -o '") + d + "no/such/dir/x.mha'",
                                 std::string("phantom head -o '") + d + "x.mha' --size 32x0x32",
                                 std::string("phantom sphere")}) {
    CAPTURE(bad);
    const auto r = run_vseg_split(bad);
    CHECK(r.code == 2);
    CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
    CHECK_FALSE(fs::exists(d + "x.mha"));
    CHECK_FALSE(fs::exists(d + "x_labels.mha"));
  }
  {  // an open mesh is refused by name
    TriMesh m = cube_mesh({0, 0, 0}, 1, Mat3::identity());
    m.tri.resize(m.tri.size() - 3);
    write_tri_mesh(d + "open.off", m);
    const auto r = run_vseg_split("phantom " + shell_quote("mesh:" + d + "open.off") + " -o " + shell_quote(d + "x.mha"));
    CHECK(r.code == 2);
    CHECK(r.err.find("not closed") != std::string::npos);
    CHECK_FALSE(fs::exists(d + "x.mha"));
  }
  fs::remove_all(dir);
}
