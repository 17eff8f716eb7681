// Edge point smoothing (volume/edge_smoothing.hpp): the quadric fit against a slow twin (the
// weighted least-squares problem solved by Eigen's QR on the weighted design matrix), exact
// on points of a quadric; and smooth_edge_points on point sets of known surfaces: a noisy
// sphere gets closer to it, an exact plane stays, two close plates with opposite normals do
// not mix, points stay in the box, one and two threads give the same points.
#include <doctest/doctest.h>
#include <omp.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <vector>

#include "volume/edge_smoothing.hpp"

using namespace vseg;

namespace {

// The same fit the slow way: a tangent frame of its own (Gram-Schmidt from a fixed direction:
// the quadrics over the tangent plane are the same in any rotated frame, so is the offset),
// the weighted design matrix, a QR solve.
double slow_quadric_offset(Vec3 p, Vec3 n, const std::vector<Vec3>& q, double radius) {
  Vec3 seed{1, 2, 3};
  if (std::fabs(dot(seed, n)) > 0.9 * norm(seed)) seed = {3, -1, 2};
  Vec3 t1 = seed - n * dot(seed, n);
  t1 = t1 / norm(t1);
  const Vec3 t2 = cross(t1, n);
  std::vector<std::array<double, 7>> rows;
  for (const Vec3& x : q) {
    const Vec3 d = x - p;
    const double w = 1 - norm2(d) / (radius * radius);
    if (!(w > 0)) continue;
    const double s = w;  // sqrt of the weight w^2
    const double u = dot(d, t1), v = dot(d, t2), h = dot(d, n);
    rows.push_back({s, s * u, s * v, s * u * u, s * u * v, s * v * v, s * h});
  }
  Eigen::MatrixXd a(rows.size(), 6);
  Eigen::VectorXd b(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (int c = 0; c < 6; ++c) a(Eigen::Index(i), c) = rows[i][std::size_t(c)];
    b(Eigen::Index(i)) = rows[i][6];
  }
  return a.colPivHouseholderQr().solve(b)(0);
}

Vec3 unit(Vec3 v) { return v / norm(v); }

CannyResult edge_set(const Grid& g) {
  CannyResult e;
  e.edges = Volume<std::uint8_t>(g);
  return e;
}
Grid cube_grid(std::int64_t n, double spacing) {
  Grid g;
  g.dims = {n, n, n};
  g.spacing = {spacing, spacing, spacing};
  return g;
}

}  // namespace

TEST_CASE("quadric_offset: the weighted least-squares quadric, against Eigen's QR; exact on points of a quadric") {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const Vec3 p{u(rng), u(rng), u(rng)};
    const Vec3 n = unit({u(rng), u(rng), u(rng)});
    const double radius = 2.5 + 0.5 * u(rng);
    std::vector<Vec3> q;
    for (int i = 0; i < 40; ++i) q.push_back(p + Vec3{u(rng), u(rng), u(rng)} * 1.2);
    const double fast = quadric_offset(p, n, q.data(), q.size(), radius);
    const double slow = slow_quadric_offset(p, n, q, radius);
    REQUIRE(std::isfinite(fast));
    CHECK(fast == doctest::Approx(slow).epsilon(1e-7).scale(1));
  }
  // Points on h = 0.3 + 0.1 u - 0.2 v + 0.05 u^2 - 0.02 uv + 0.04 v^2 over the plane z = 0
  // (n = z): the fit's offset at the origin is 0.3, its curvature included.
  std::vector<Vec3> q;
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j) {
      const double x = 0.45 * i + 0.07 * j, y = 0.45 * j - 0.05 * i;
      q.push_back({x, y, 0.3 + 0.1 * x - 0.2 * y + 0.05 * x * x - 0.02 * x * y + 0.04 * y * y});
    }
  CHECK(quadric_offset({0, 0, 0}, {0, 0, 1}, q.data(), q.size(), 3) == doctest::Approx(0.3).epsilon(1e-12));
  // Collinear points leave the quadric undetermined: NaN.
  std::vector<Vec3> line;
  for (int i = -6; i <= 6; ++i) line.push_back({0.2 * i, 0, 0.01 * i});
  CHECK(std::isnan(quadric_offset({0, 0, 0}, {0, 0, 1}, line.data(), line.size(), 3)));
}

TEST_CASE("smooth_edge_points: a noisy sphere gets closer to the sphere; an exact plane stays; opposite plates do not mix") {
  const Grid g = cube_grid(64, 1.0);
  const Vec3 c{31.5, 31.5, 31.5};
  const double R = 20;
  // Points one per voxel-sized patch of a sphere, off it by up to 0.08 mm (the size of the
  // detector's per-voxel error), the exact radial normal.
  CannyResult s = edge_set(g);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> noise(-0.08, 0.08), uni(0, 1);
  const int n = 5000;  // about the sphere's area in voxels
  for (int i = 0; i < n; ++i) {
    const double z = 2 * uni(rng) - 1, phi = 2 * 3.14159265358979 * uni(rng);
    const Vec3 d{std::sqrt(1 - z * z) * std::cos(phi), std::sqrt(1 - z * z) * std::sin(phi), z};
    s.position.push_back(c + d * (R + noise(rng)));
    s.normal.push_back(d * -1.0);  // towards brighter: the inside
  }
  const auto mean_error = [&](const Points& p) {
    double sum = 0;
    for (std::size_t i = 0; i < p.size(); ++i) sum += std::fabs(norm(p[i] - c) - R);
    return sum / double(p.size());
  };
  const Points before = s.position;
  const double e0 = mean_error(before);
  const EdgeSmoothingStats st = smooth_edge_points(s);
  const double e1 = mean_error(s.position);
  MESSAGE("sphere: mean |r - R| ", e0, " -> ", e1, " mm; ", st.moved, " of ", n, " points moved, mean shift ",
          st.mean_shift_mm);
  CHECK(st.moved + st.kept == std::size_t(n));
  CHECK(st.moved > std::size_t(0.95 * n));
  CHECK(e1 < 0.5 * e0);
  for (int i = 0; i < n; ++i) {
    const Vec3 d = s.position[std::size_t(i)] - before[std::size_t(i)];
    CHECK(norm(d) <= 0.25 + 1e-12);                                                // the cap
    CHECK(norm(cross(d, s.normal[std::size_t(i)])) <= 1e-9 * (1 + norm(d)));  // along the normal
  }

  // One and two threads: the same points, bit for bit (each fit reads the unmoved points).
  CannyResult s1 = edge_set(g), s2 = edge_set(g);
  s1.position = s2.position = before;
  s1.normal = s2.normal = s.normal;
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  smooth_edge_points(s1);
  omp_set_num_threads(2);
  smooth_edge_points(s2);
  omp_set_num_threads(threads);
  CHECK(s1.position.x == s2.position.x);
  CHECK(s1.position.y == s2.position.y);
  CHECK(s1.position.z == s2.position.z);

  // An exact plane: no point moves (beyond rounding). Two plates 1 mm apart whose normals
  // point at each other (the faces of a thin layer): each keeps to its own plane.
  CannyResult pl = edge_set(g);
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) {
      const double x = 10 + 0.8 * i + 0.1 * (j % 3), y = 10 + 0.8 * j;
      pl.position.push_back({x, y, 30.0});
      pl.normal.push_back({0, 0, 1});
      pl.position.push_back({x + 0.3, y + 0.2, 31.0});
      pl.normal.push_back({0, 0, -1});
    }
  smooth_edge_points(pl);
  for (std::size_t i = 0; i < pl.position.size(); ++i)
    CHECK(pl.position[i].z == doctest::Approx(i % 2 ? 31.0 : 30.0).epsilon(1e-12));

  // Points on the box face stay inside the box.
  CannyResult face = edge_set(g);
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) {
      const double x = 5 + i, y = 5 + j;
      face.position.push_back({x, y, (i + j) % 2 ? 0.0 : 0.1});
      face.normal.push_back({0, 0, 1});
    }
  smooth_edge_points(face);
  for (std::size_t i = 0; i < face.position.size(); ++i) CHECK(face.position[i].z >= 0.0);
}
